#include "eval/report_table.h"

#include <cmath>
#include <iomanip>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "src/core/error.h"
#include "src/core/fs.h"

namespace glamr::eval {
namespace {

std::string FormatValue(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream os;
  os << std::fixed << std::setprecision(decimals < 0 ? 0 : decimals) << v;
  return os.str();
}

std::string ColumnHeader(const MetricColumn& c) { return c.unit.empty() ? c.title : c.title + " (" + c.unit + ")"; }

// Markdown cells must not break the table.
std::string MarkdownCell(const std::string& s) {
  std::string out;
  for (char ch : s) {
    if (ch == '|') out += "\\|";
    else if (ch == '\n') out += ' ';
    else out += ch;
  }
  return out;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"') out += '"';
    out += ch;
  }
  return out + "\"";
}

std::string CsvNumber(double v) {
  if (!std::isfinite(v)) return "";
  std::ostringstream os;
  os << std::setprecision(std::numeric_limits<double>::max_digits10) << v;
  return os.str();
}

}  // namespace

MetricTable MetricTable::RowsOf(const std::string& sequence) const {
  MetricTable out = *this;
  out.rows.clear();
  for (const MetricRow& r : rows)
    if (r.sequence == sequence) out.rows.push_back(r);
  return out;
}

int MetricTable::ColumnIndex(const std::string& key) const {
  for (size_t c = 0; c < columns.size(); ++c) {
    if (columns[c].key == key) return static_cast<int>(c);
  }
  return -1;
}

const MetricRow* MetricTable::FindRow(const std::string& sequence, const std::string& method) const {
  for (const MetricRow& r : rows) {
    if (r.sequence == sequence && r.method == method) return &r;
  }
  return nullptr;
}

void ValidateTable(const MetricTable& table) {
  std::set<std::string> keys;
  for (size_t c = 0; c < table.columns.size(); ++c) {
    const std::string& key = table.columns[c].key;
    if (key.empty()) throw MakeError("metric table '", table.title, "': columns[", c, "].key is empty");
    if (!keys.insert(key).second) throw MakeError("metric table '", table.title, "': column key '", key, "' repeats");
  }
  std::set<std::pair<std::string, std::string>> ids;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const MetricRow& row = table.rows[r];
    if (row.values.size() != table.columns.size()) {
      throw MakeError("metric table '", table.title, "': rows[", r, "] (", row.sequence, ", ", row.method, ") has ",
                      row.values.size(), " values for ", table.columns.size(), " columns");
    }
    if (!ids.insert({row.sequence, row.method}).second) {
      throw MakeError("metric table '", table.title, "': rows[", r, "] repeats (sequence '", row.sequence,
                      "', method '", row.method, "')");
    }
  }
}

std::string TableToMarkdown(const MetricTable& table) {
  ValidateTable(table);
  std::vector<std::string> sequences;
  for (const MetricRow& r : table.rows) {
    bool seen = false;
    for (const std::string& s : sequences) seen = seen || s == r.sequence;
    if (!seen) sequences.push_back(r.sequence);
  }
  std::ostringstream md;
  md << "## " << MarkdownCell(table.title) << "\n";
  for (const std::string& n : table.notes) md << "\n" << MarkdownCell(n) << "\n";
  for (const std::string& seq : sequences) {
    md << "\n### " << MarkdownCell(seq) << "\n\n| Method |";
    for (const MetricColumn& c : table.columns) md << ' ' << MarkdownCell(ColumnHeader(c)) << (!c.ranked ? "" : c.lower_is_better ? " ↓" : " ↑") << " |";
    md << "\n|---|";
    for (size_t c = 0; c < table.columns.size(); ++c) md << "---:|";
    md << "\n";
    // Best value per column among this sequence's rows (compared at the printed precision).
    std::vector<double> best(table.columns.size(), std::numeric_limits<double>::quiet_NaN());
    for (const MetricRow& r : table.rows) {
      if (r.sequence != seq) continue;
      for (size_t c = 0; c < table.columns.size(); ++c) {
        const double v = r.values[c];
        if (!std::isfinite(v)) continue;
        if (!std::isfinite(best[c]) || (table.columns[c].lower_is_better ? v < best[c] : v > best[c])) best[c] = v;
      }
    }
    for (const MetricRow& r : table.rows) {
      if (r.sequence != seq) continue;
      md << "| " << MarkdownCell(r.method) << " |";
      for (size_t c = 0; c < table.columns.size(); ++c) {
        const std::string text = FormatValue(r.values[c], table.columns[c].decimals);
        const bool is_best = table.columns[c].ranked && std::isfinite(r.values[c]) &&
                             text == FormatValue(best[c], table.columns[c].decimals);
        md << ' ' << (is_best ? "**" + text + "**" : text) << " |";
      }
      md << "\n";
    }
  }
  return md.str();
}

std::string TableToCsv(const MetricTable& table) {
  ValidateTable(table);
  std::ostringstream csv;
  csv << "sequence,method";
  for (const MetricColumn& c : table.columns) csv << ',' << CsvField(c.key);
  csv << "\n";
  for (const MetricRow& r : table.rows) {
    csv << CsvField(r.sequence) << ',' << CsvField(r.method);
    for (double v : r.values) csv << ',' << CsvNumber(v);
    csv << "\n";
  }
  return csv.str();
}

std::string TableToJson(const MetricTable& table) {
  ValidateTable(table);
  nlohmann::json j;
  j["title"] = table.title;
  j["columns"] = nlohmann::json::array();
  for (const MetricColumn& c : table.columns) {
    j["columns"].push_back({{"key", c.key},
                            {"title", c.title},
                            {"unit", c.unit},
                            {"decimals", c.decimals},
                            {"lower_is_better", c.lower_is_better}});
    if (!c.ranked) j["columns"].back()["ranked"] = false;  // absent when ranked: older files read the same
  }
  j["rows"] = nlohmann::json::array();
  for (const MetricRow& r : table.rows) {
    nlohmann::json values = nlohmann::json::object();
    for (size_t c = 0; c < table.columns.size(); ++c) {
      if (std::isfinite(r.values[c])) values[table.columns[c].key] = r.values[c];
      else values[table.columns[c].key] = nullptr;
    }
    j["rows"].push_back({{"sequence", r.sequence}, {"method", r.method}, {"values", values}});
  }
  if (!table.notes.empty()) j["notes"] = table.notes;
  return j.dump(2) + "\n";
}

MetricTable TableFromJson(const std::string& json_text, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::parse_error& e) {
    throw MakeError(source, ": not valid JSON (", e.what(), ")");
  }
  auto need = [&](const nlohmann::json& obj, const std::string& key, const std::string& where) -> const nlohmann::json& {
    if (!obj.is_object() || !obj.contains(key)) throw MakeError(source, ": field ", where, key, " is missing");
    return obj.at(key);
  };
  auto as_string = [&](const nlohmann::json& v, const std::string& field) {
    if (!v.is_string()) throw MakeError(source, ": field ", field, " must be a string");
    return v.get<std::string>();
  };
  MetricTable table;
  table.title = as_string(need(j, "title", ""), "title");
  const nlohmann::json& cols = need(j, "columns", "");
  if (!cols.is_array()) throw MakeError(source, ": field columns must be an array");
  for (size_t c = 0; c < cols.size(); ++c) {
    const std::string where = "columns[" + std::to_string(c) + "].";
    MetricColumn col;
    col.key = as_string(need(cols[c], "key", where), where + "key");
    col.title = as_string(need(cols[c], "title", where), where + "title");
    col.unit = as_string(need(cols[c], "unit", where), where + "unit");
    const nlohmann::json& dec = need(cols[c], "decimals", where);
    if (!dec.is_number_integer()) throw MakeError(source, ": field ", where, "decimals must be an integer");
    col.decimals = dec.get<int>();
    const nlohmann::json& lower = need(cols[c], "lower_is_better", where);
    if (!lower.is_boolean()) throw MakeError(source, ": field ", where, "lower_is_better must be true or false");
    col.lower_is_better = lower.get<bool>();
    if (cols[c].contains("ranked")) {
      if (!cols[c]["ranked"].is_boolean()) throw MakeError(source, ": field ", where, "ranked must be true or false");
      col.ranked = cols[c]["ranked"].get<bool>();
    }
    table.columns.push_back(col);
  }
  const nlohmann::json& rows = need(j, "rows", "");
  if (!rows.is_array()) throw MakeError(source, ": field rows must be an array");
  for (size_t r = 0; r < rows.size(); ++r) {
    const std::string where = "rows[" + std::to_string(r) + "].";
    MetricRow row;
    row.sequence = as_string(need(rows[r], "sequence", where), where + "sequence");
    row.method = as_string(need(rows[r], "method", where), where + "method");
    const nlohmann::json& values = need(rows[r], "values", where);
    for (const MetricColumn& col : table.columns) {
      const nlohmann::json& v = need(values, col.key, where + "values.");
      if (v.is_null()) row.values.push_back(std::numeric_limits<double>::quiet_NaN());
      else if (v.is_number()) row.values.push_back(v.get<double>());
      else throw MakeError(source, ": field ", where, "values.", col.key, " must be a number or null");
    }
    table.rows.push_back(row);
  }
  if (j.contains("notes")) {
    const nlohmann::json& notes = j.at("notes");
    if (!notes.is_array()) throw MakeError(source, ": field notes must be an array of strings");
    for (size_t k = 0; k < notes.size(); ++k) table.notes.push_back(as_string(notes[k], "notes[" + std::to_string(k) + "]"));
  }
  try {
    ValidateTable(table);
  } catch (const Error& e) {
    throw MakeError(source, ": ", e.what());
  }
  return table;
}

MetricTable ReadTableJson(const std::string& path) { return TableFromJson(ReadFileText(path), path); }

void WriteTable(const MetricTable& table, const std::string& path_stem) {
  const std::string md = TableToMarkdown(table);  // validates before anything is written
  AtomicWriteFile(path_stem + ".md", md);
  AtomicWriteFile(path_stem + ".csv", TableToCsv(table));
  AtomicWriteFile(path_stem + ".json", TableToJson(table));
}

}  // namespace glamr::eval

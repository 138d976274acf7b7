// Metric tables (methods side by side, per sequence and overall) written as markdown, CSV and
// JSON, and read back from JSON for comparisons.
#pragma once

#include <string>
#include <vector>

namespace glamr::eval {

struct MetricColumn {
  std::string key;    // machine name, e.g. "g_mpjpe" (JSON / CSV)
  std::string title;  // human name, e.g. "G-MPJPE"
  std::string unit;   // e.g. "mm", "%", "10 m/s^3"; "" for unitless
  int decimals = 1;
  bool lower_is_better = true;
  // false: a quantity with no better direction (a speed, a count); no arrow, no best value
  // marked, never a regression in comparisons.
  bool ranked = true;
};

struct MetricRow {
  std::string sequence;        // sequence name, or "overall"
  std::string method;          // e.g. "GLAMR", "estimates + linear interp."
  std::vector<double> values;  // one per column; NaN = not available
};

struct MetricTable {
  std::string title;
  std::vector<MetricColumn> columns;
  std::vector<MetricRow> rows;
  // One-line remarks printed under the title (markdown), under the table (HTML) and kept in
  // JSON, e.g. why a value is n/a or how it was estimated.
  std::vector<std::string> notes;

  // Index of the column with this key, or -1.
  int ColumnIndex(const std::string& key) const;
  // The same table with only the rows of one sequence (e.g. "overall").
  MetricTable RowsOf(const std::string& sequence) const;
  // The row of (sequence, method), or nullptr.
  const MetricRow* FindRow(const std::string& sequence, const std::string& method) const;
};

// Markdown: a heading, the notes (one paragraph each), then one table per sequence (in first-appearance order) with a row per
// method; the best value of each column within a sequence is bold, NaN prints as "-".
std::string TableToMarkdown(const MetricTable& table);
// CSV: header "sequence,method,<key>..." then one line per row; NaN is an empty field.
std::string TableToCsv(const MetricTable& table);
// JSON: {"title", "columns": [{key,title,unit,decimals,lower_is_better}],
//        "rows": [{"sequence","method","values": {key: number or null}}], "notes": [string]}
// ("notes" is optional on reading).
std::string TableToJson(const MetricTable& table);
// Parses TableToJson's output; throws glamr::Error naming `source` and the field on bad input.
MetricTable TableFromJson(const std::string& json_text, const std::string& source = "<json>");
MetricTable ReadTableJson(const std::string& path);

// Writes <path_stem>.md, <path_stem>.csv and <path_stem>.json, each atomically.
void WriteTable(const MetricTable& table, const std::string& path_stem);

// Checks that every row has one value per column and keys are unique; throws otherwise.
void ValidateTable(const MetricTable& table);

}  // namespace glamr::eval

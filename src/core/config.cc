#include "src/core/config.h"

#include <sstream>

#include "src/core/fs.h"

namespace glamr {

YAML::Node LoadYamlString(const std::string& text, const std::string& where) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw MakeError(where, ":", e.mark.line + 1, ":", e.mark.column + 1, ": YAML syntax error: ", e.msg);
  } catch (const YAML::Exception& e) {  // e.g. nesting too deep
    throw MakeError(where, ": YAML error: ", e.msg);
  }
}

YAML::Node LoadYamlFile(const std::string& path) { return LoadYamlString(ReadFileText(path), path); }

std::string YamlWhere(const std::string& file, const YAML::Node& node, const std::string& field_path) {
  std::ostringstream os;
  os << file;
  const YAML::Mark m = node.Mark();
  if (m.line >= 0) os << ":" << m.line + 1;
  if (!field_path.empty()) os << ": field '" << field_path << "'";
  return os.str();
}

void CheckYamlKeys(const YAML::Node& node, const std::vector<std::string>& allowed, const std::string& file,
                   const std::string& field_path) {
  if (!node) return;
  if (!node.IsMap()) throw MakeError(YamlWhere(file, node, field_path), ": expected a mapping");
  for (const auto& kv : node) {
    if (!kv.first.IsScalar()) throw MakeError(YamlWhere(file, kv.first, field_path), ": a key must be a plain name");
    const std::string key = kv.first.as<std::string>();
    bool ok = false;
    for (const std::string& a : allowed) ok = ok || a == key;
    if (!ok) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw MakeError(YamlWhere(file, kv.first, field_path.empty() ? key : field_path + "." + key),
                      ": unknown field (allowed here: ", list, ")");
    }
  }
}

void WriteJsonFile(const std::string& path, const nlohmann::json& j) { AtomicWriteFile(path, j.dump(2) + "\n"); }

nlohmann::json ReadJsonFile(const std::string& path) {
  const std::string text = ReadFileText(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw MakeError(path, ": JSON error at byte ", e.byte, ": ", e.what());
  }
}

}  // namespace glamr

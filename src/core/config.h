// YAML and JSON helpers that make every error name the file, the line and the field.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <initializer_list>
#include <type_traits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "src/core/error.h"

namespace glamr {

// Parses a YAML file; a syntax error names file, line and column.
YAML::Node LoadYamlFile(const std::string& path);
YAML::Node LoadYamlString(const std::string& text, const std::string& where);

// "file:line: field a.b.c" for messages about `node` reached through `field_path`.
std::string YamlWhere(const std::string& file, const YAML::Node& node, const std::string& field_path);

// Throws when `node` (a map) has a key outside `allowed`, naming it and listing the allowed.
void CheckYamlKeys(const YAML::Node& node, const std::vector<std::string>& allowed, const std::string& file,
                   const std::string& field_path);

// node[key] converted to T, or `fallback` when the key is absent; an ill-typed value throws
// an error naming file, line, field and the expected type.
template <class T>
T YamlGet(const YAML::Node& node, const std::string& key, const T& fallback, const std::string& file,
          const std::string& field_path) {
  const YAML::Node v = node[key];
  if (!v || v.IsNull()) return fallback;
  T out;
  try {
    out = v.as<T>();
  } catch (const YAML::Exception&) {
    throw MakeError(YamlWhere(file, v, field_path.empty() ? key : field_path + "." + key), ": cannot read '",
                    YAML::Dump(v), "' as the expected type");
  }
  // Numbers from YAML must be finite (".nan", ".inf" and 1e999 are rejected here, once for all
  // readers); ranges are the caller's.
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(out))
      throw MakeError(YamlWhere(file, v, field_path.empty() ? key : field_path + "." + key), ": '", YAML::Dump(v),
                      "' is not a finite number");
  } else if constexpr (std::is_same_v<T, std::vector<double>> || std::is_same_v<T, std::vector<float>>) {
    for (size_t i = 0; i < out.size(); ++i)
      if (!std::isfinite(out[i]))
        throw MakeError(YamlWhere(file, v, field_path.empty() ? key : field_path + "." + key), ": element ", i,
                        " is not a finite number");
  }
  return out;
}

// Writes pretty JSON atomically.
void WriteJsonFile(const std::string& path, const nlohmann::json& j);
nlohmann::json ReadJsonFile(const std::string& path);

}  // namespace glamr

#include "src/core/config.h"

#include <cmath>
#include <map>
#include <sstream>
#include <yaml-cpp/eventhandler.h>

#include "src/core/fs.h"
#include "src/core/validate.h"

namespace glamr {

namespace {

// yaml-cpp keeps the first of two equal keys in a mapping and drops the second without a word
// ("frames: 40" then "frames: 50" gave 40 frames). This reads the parser's events (aliases are
// not expanded, so a "billion laughs" file stays cheap) and throws at the second key.
class DuplicateKeyCheck : public YAML::EventHandler {
 public:
  explicit DuplicateKeyCheck(std::string where) : where_(std::move(where)) {}
  void OnDocumentStart(const YAML::Mark&) override { stack_.clear(); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override { Node(nullptr, {}); }
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override { Node(nullptr, {}); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t, const std::string& value) override {
    Node(&mark, value);
  }
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    Node(nullptr, {});
    stack_.emplace_back();
  }
  void OnSequenceEnd() override { stack_.pop_back(); }
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    Node(nullptr, {});
    stack_.emplace_back();
    stack_.back().is_map = true;
  }
  void OnMapEnd() override { stack_.pop_back(); }

 private:
  struct Frame {
    bool is_map = false;
    bool at_key = true;       // a map: the next node is a key
    int index = -1;           // a sequence: the index of the current element
    std::string key;          // a map: the current key
    std::map<std::string, int> lines;  // a map: its scalar keys and their lines
  };
  // A node begins (scalar: its mark and value; a key of a map when the parent expects one).
  void Node(const YAML::Mark* mark, const std::string& value) {
    if (stack_.empty()) return;
    Frame& f = stack_.back();
    if (!f.is_map) {
      ++f.index;
      return;
    }
    if (f.at_key) {
      f.key = mark ? value : "?";
      if (mark) {
        const auto [it, fresh] = f.lines.emplace(value, mark->line + 1);
        if (!fresh)
          throw MakeError(where_, ":", mark->line + 1, ": field '", Path(), "' appears twice in one mapping (first on line ",
                          it->second, ")");
      }
    }
    f.at_key = !f.at_key;
  }
  std::string Path() const {
    std::string p;
    for (const Frame& f : stack_) {
      if (f.is_map) p += (p.empty() ? "" : ".") + f.key;
      else p += "[" + std::to_string(f.index) + "]";
    }
    return p;
  }
  std::string where_;
  std::vector<Frame> stack_;
};

}  // namespace

YAML::Node LoadYamlString(const std::string& text, const std::string& where) {
  // yaml-cpp needs about 250 bytes of memory and 10 us per byte of a long list: a 4 MB spec took
  // 47 s and 1 GB before its error. Specs and configurations are a few kilobytes.
  constexpr size_t kMaxYamlBytes = size_t(1) << 20;
  if (text.size() > kMaxYamlBytes)
    throw MakeError(where, ": ", ShortNumber(std::round(static_cast<double>(text.size()) / 1e5) / 10),
                    " MB of YAML; a spec or configuration file is at most 1 MiB");
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    DuplicateKeyCheck check(where);
    // The first document only, as YAML::Load reads: on some malformed input (",T") yaml-cpp
    // 0.7's parser reports a new document on every call without consuming anything, so a loop
    // over all documents never ends (found by the spec fuzz target).
    parser.HandleNextDocument(check);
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

#include "src/motion/library.h"

#include <algorithm>

#include <filesystem>
#include <string>
#include <nlohmann/json.hpp>

#include "src/core/config.h"
#include "src/core/error.h"
#include "src/motion/clip_io.h"

namespace glamr {
namespace {

constexpr int kIndexVersion = 1;

// 64-bit FNV-1a then a splitmix64 finaliser: stable across platforms and compilers.
uint64_t HashString(const std::string& s, uint64_t seed) {
  uint64_t h = 1469598103934665603ull ^ (seed * 0x9E3779B97F4A7C15ull);
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  h += 0x9E3779B97F4A7C15ull;
  h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ull;
  h = (h ^ (h >> 27)) * 0x94D049BB133111EBull;
  return h ^ (h >> 31);
}

std::string GetString(const nlohmann::json& e, const char* key, const std::string& where) {
  if (!e.contains(key) || !e[key].is_string()) throw MakeError(where, ": field '", key, "' is missing or not a string");
  return e[key].get<std::string>();
}

}  // namespace

std::string SplitForSource(const std::string& source, const LibrarySplitOptions& o) {
  if (o.val_fraction < 0 || o.test_fraction < 0 || o.val_fraction + o.test_fraction > 1)
    throw MakeError("library split: fractions val ", o.val_fraction, " and test ", o.test_fraction, " must be >= 0 and sum to <= 1");
  const double u = static_cast<double>(HashString(source, o.seed) >> 11) * (1.0 / 9007199254740992.0);
  if (u < o.test_fraction) return "test";
  if (u < o.test_fraction + o.val_fraction) return "val";
  return "train";
}

std::string LibraryClipFile(const std::string& clip_name) {
  std::string f;
  for (char c : clip_name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
                    c == '-' || c == '/';
    f += ok ? c : '_';
  }
  // No absolute paths and no climbing out of the library.
  while (!f.empty() && f[0] == '/') f.erase(0, 1);
  for (size_t p; (p = f.find("..")) != std::string::npos;) f.replace(p, 2, "__");
  if (f.empty()) f = "clip";
  return f + ".npz";
}

void WriteLibraryIndex(const std::string& dir, const std::vector<LibraryEntry>& entries, uint64_t seed) {
  nlohmann::json clips = nlohmann::json::array();
  for (const LibraryEntry& e : entries) {
    clips.push_back({{"file", e.file},
                     {"name", e.name},
                     {"source", e.source},
                     {"licence", e.licence},
                     {"skeleton", e.skeleton},
                     {"split", e.split},
                     {"frames", e.frames},
                     {"fps", e.fps}});
  }
  nlohmann::json j = {{"version", kIndexVersion}, {"split_seed", seed}, {"clips", clips}};
  WriteJsonFile((std::filesystem::path(dir) / "index.json").string(), j);
}

LibraryEntry WriteLibraryClip(const std::string& dir, const MotionClip& clip, const LibrarySplitOptions& options) {
  LibraryEntry e;
  e.file = LibraryClipFile(clip.name);
  e.name = clip.name;
  e.source = clip.source;
  e.licence = clip.licence;
  e.skeleton = clip.skeleton;
  e.split = SplitForSource(clip.source.empty() ? clip.name : clip.source, options);
  e.frames = clip.num_frames();
  e.fps = clip.fps;
  WriteClipNpz(clip, (std::filesystem::path(dir) / e.file).string());
  return e;
}

std::vector<LibraryEntry> ReadLibraryIndex(const std::string& dir) {
  const std::string path = (std::filesystem::path(dir) / "index.json").string();
  if (!std::filesystem::exists(path)) throw MakeError(dir, ": not a motion library (no index.json)");
  const nlohmann::json j = ReadJsonFile(path);
  if (!j.is_object() || !j.contains("clips") || !j["clips"].is_array())
    throw MakeError(path, ": field 'clips' is missing or not an array");
  std::vector<LibraryEntry> out;
  int i = 0;
  for (const nlohmann::json& c : j["clips"]) {
    const std::string where = path + ": clips[" + std::to_string(i++) + "]";
    if (!c.is_object()) throw MakeError(where, ": not an object");
    LibraryEntry e;
    e.file = GetString(c, "file", where);
    e.name = GetString(c, "name", where);
    e.source = GetString(c, "source", where);
    e.licence = GetString(c, "licence", where);
    e.skeleton = GetString(c, "skeleton", where);
    e.split = GetString(c, "split", where);
    if (e.split != "train" && e.split != "val" && e.split != "test")
      throw MakeError(where, ": field 'split' is '", e.split, "', expected train, val or test");
    if (!c.contains("frames") || !c["frames"].is_number_integer() || c["frames"].get<int>() < 0)
      throw MakeError(where, ": field 'frames' is missing or not a non-negative integer");
    e.frames = c["frames"].get<int>();
    if (!c.contains("fps") || !c["fps"].is_number() || !(c["fps"].get<double>() > 0))
      throw MakeError(where, ": field 'fps' is missing or not a positive number");
    e.fps = c["fps"].get<double>();
    if (e.file.empty() || e.file[0] == '/' || e.file.find("..") != std::string::npos)
      throw MakeError(where, ": field 'file' ('", e.file, "') must be a path inside the library");
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<std::string> LibrarySplitSet(const std::string& selector) {
  if (selector == "all") return {"train", "val", "test"};
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t plus = selector.find('+', start);
    const std::string name = selector.substr(start, plus == std::string::npos ? std::string::npos : plus - start);
    if (name != "train" && name != "val" && name != "test")
      throw MakeError("unknown split '", selector, "' (train, val, test, a '+'-joined list of them such as train+val, or all)");
    if (std::find(out.begin(), out.end(), name) != out.end()) throw MakeError("split '", selector, "' names ", name, " twice");
    out.push_back(name);
    if (plus == std::string::npos) break;
    start = plus + 1;
  }
  return out;
}

bool LibrarySplitsOverlap(const std::string& a, const std::string& b) {
  const std::vector<std::string> sa = LibrarySplitSet(a), sb = LibrarySplitSet(b);
  for (const std::string& s : sa)
    if (std::find(sb.begin(), sb.end(), s) != sb.end()) return true;
  return false;
}

std::vector<std::string> LibrarySourceKeys(const std::string& source) {
  std::vector<std::string> keys;
  size_t start = 0;
  while (start <= source.size()) {
    size_t end = source.find(" + ", start);
    if (end == std::string::npos) end = source.size();
    std::string part = source.substr(start, end - start);
    const size_t first = part.find_first_not_of(" \t");
    part = first == std::string::npos ? "" : part.substr(first);
    part = part.substr(0, part.find_first_of(" \t"));  // the path, not the notes after it
    if (part.rfind("mocap/", 0) == 0) part.erase(0, 6);
    // Drop the extensions of the capture formats (and their compression), in any order.
    for (bool cut = true; cut;) {
      cut = false;
      for (const char* ext : {".gz", ".bvh", ".amc", ".asf", ".npz", ".c3d", ".fbx"}) {
        const size_t n = std::char_traits<char>::length(ext);
        if (part.size() > n && part.compare(part.size() - n, n, ext) == 0) {
          part.resize(part.size() - n);
          cut = true;
        }
      }
    }
    if (!part.empty() && std::find(keys.begin(), keys.end(), part) == keys.end()) keys.push_back(part);
    start = end + 3;
  }
  return keys;
}

std::vector<MotionClip> LoadLibrarySplit(const std::string& dir, const std::string& split) {
  std::vector<std::string> wanted;
  try {
    wanted = LibrarySplitSet(split);
  } catch (const Error& e) {
    throw MakeError("motion library ", dir, ": ", e.what());
  }
  std::vector<MotionClip> clips;
  for (const LibraryEntry& e : ReadLibraryIndex(dir)) {
    if (std::find(wanted.begin(), wanted.end(), e.split) == wanted.end()) continue;
    MotionClip c = ReadClipNpz((std::filesystem::path(dir) / e.file).string());
    if (c.num_frames() != e.frames)
      throw MakeError(dir, "/", e.file, ": has ", c.num_frames(), " frames but index.json says ", e.frames);
    if (c.name.empty()) c.name = e.name;
    if (c.source.empty()) c.source = e.source;
    if (c.licence.empty()) c.licence = e.licence;
    if (c.skeleton.empty()) c.skeleton = e.skeleton;
    clips.push_back(std::move(c));
  }
  return clips;
}

}  // namespace glamr

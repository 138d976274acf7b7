#include "src/core/cache_dir.h"

#include <cstdint>
#include <cstdio>
#include <cstdlib>

namespace glamr {
namespace {
std::string Env(const char* name) {
  const char* v = std::getenv(name);
  return v ? std::string(v) : std::string();
}
}  // namespace

std::string UserCacheDir() {
  const std::string off = Env("GLAMR_CACHE");
  if (off == "0" || off == "off" || off == "no" || off == "false") return "";
  if (const std::string d = Env("GLAMR_CACHE_DIR"); !d.empty()) return d;
  if (const std::string x = Env("XDG_CACHE_HOME"); !x.empty() && x[0] == '/') return x + "/glamr";
  if (const std::string h = Env("HOME"); !h.empty()) return h + "/.cache/glamr";
  return "";
}

std::string Fnv1aHex(const std::string& text) {
  uint64_t h = 14695981039346656037ull;  // the FNV-1a 64 offset basis
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace glamr

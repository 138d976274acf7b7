#include "fuzz/fuzz_util.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>

#include "src/core/error.h"

namespace glamr::fuzz {

const std::string& TempDir() {
  static const std::string dir = [] {
    std::string t = (std::filesystem::temp_directory_path() / "glamr-fuzz-XXXXXX").string();
    if (!mkdtemp(t.data())) std::abort();
    // The exit handler runs after this static is destroyed: it keeps its own copy (found by
    // fuzz_npy under ASan: a use after free at exit).
    static char path[4096];
    std::snprintf(path, sizeof(path), "%s", t.c_str());
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    });
    return t;
  }();
  return dir;
}

std::string WriteTemp(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = TempDir() + "/" + name;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

void Expect(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const glamr::Error&) {
    // The expected answer to bad input.
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: an exception other than glamr::Error: %s\n", e.what());
    std::abort();
  }
}

}  // namespace glamr::fuzz

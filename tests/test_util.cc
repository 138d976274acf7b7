#include "tests/test_util.h"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "src/core/error.h"

namespace glamr::test {
namespace fs = std::filesystem;

std::string SharedDir() {
  const char* env = std::getenv("GLAMR_SHARED_DIR");
  const std::string dir = env && *env ? env : GLAMR_SHARED_DIR;
  return fs::is_directory(dir) ? fs::canonical(dir).string() : std::string();
}

std::string SharedPath(const std::string& sub) {
  const std::string d = SharedDir();
  if (d.empty()) return {};
  const fs::path p = fs::path(d) / sub;
  return fs::exists(p) ? p.string() : std::string();
}

bool SharedRequired() {
  const char* env = std::getenv("GLAMR_REQUIRE_SHARED");
  return env && std::string(env) == "1";
}

std::string GlamrBinary() { return std::string(GLAMR_BINARY_DIR) + "/glamr"; }

std::string TempDir(const std::string& tag) {
  static int counter = 0;
  const fs::path p = fs::temp_directory_path() /
                     ("glamr-test-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

int RunCommand(const std::string& cmd, std::string* output) {
  const std::string full = cmd + " 2>&1";
  FILE* pipe = ::popen(full.c_str(), "r");
  if (!pipe) return -1;
  std::array<char, 4096> buf;
  std::string out;
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int status = ::pclose(pipe);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string ErrorOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::string PythonWithNumpy() {
  for (const char* py : {"/usr/bin/python3", "python3"}) {
    if (RunCommand(std::string(py) + " -c 'import numpy'", nullptr) == 0) return py;
  }
  return {};
}

}  // namespace glamr::test

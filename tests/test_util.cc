#include "tests/test_util.h"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <vector>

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


std::string FindProgram(const char* env_var, const std::vector<std::string>& names) {
  const char* env = env_var ? std::getenv(env_var) : nullptr;
  if (env && *env) return env;
  for (const std::string& n : names) {
    std::string out;
    if (RunCommand("command -v " + n, &out) == 0 && !out.empty()) {
      while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
      return out;
    }
  }
  return {};
}

std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Runs chromium headless on `url` with `args`; stdout goes to `stdout_path`. Tries
// --headless=new first, then the old --headless for builds that do not know "new".
ChromiumRun RunHeadlessChromium(const std::string& chromium, const std::string& args, const std::string& url,
                        const std::string& stdout_path, const std::string& profile) {
  ChromiumRun run;
  for (const std::string flag : {"--headless=new", "--headless"}) {
    const std::string cmd = "{ timeout -k 10 60 " + ShellQuote(chromium) + " " + flag +
                            " --no-sandbox --disable-gpu --no-first-run --no-default-browser-check"
                            " --disable-extensions --user-data-dir=" +
                            ShellQuote(profile) + " " + args + " " + ShellQuote(url) + " > " + ShellQuote(stdout_path) + "; }";
    const auto t0 = std::chrono::steady_clock::now();
    run.rc = RunCommand(cmd, &run.log);
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    run.headless_flag = flag;
    if (run.rc == 0) break;
  }
  return run;
}

}  // namespace glamr::test

// Helpers shared by the test binaries: where the shared material and the glamr binary are.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

namespace glamr::test {

// ../shared beside the checkout (or $GLAMR_SHARED_DIR); empty when absent.
std::string SharedDir();
// Skips the current test with a visible reason when ../shared/<sub> is absent (fails instead
// when GLAMR_REQUIRE_SHARED=1, as in CI); sets out_path to its path.
#define GLAMR_REQUIRE_SHARED(sub, out_path)                                                              \
  do {                                                                                                    \
    out_path = ::glamr::test::SharedPath(sub);                                                            \
    if (out_path.empty()) {                                                                               \
      if (::glamr::test::SharedRequired()) FAIL() << "shared material '" << sub << "' is absent but GLAMR_REQUIRE_SHARED=1"; \
      GTEST_SKIP() << "shared material '" << sub << "' is absent (../shared not checked out beside the repo)"; \
    }                                                                                                     \
  } while (0)
bool SharedRequired();
std::string SharedPath(const std::string& sub);

// The built glamr binary and a fresh temporary directory per call.
std::string GlamrBinary();
std::string TempDir(const std::string& tag);

// Runs a shell command; returns its exit status and captures stdout+stderr into *output.
int RunCommand(const std::string& cmd, std::string* output);

// The message of the glamr::Error that `fn` throws, or "" when it throws none.
std::string ErrorOf(const std::function<void()>& fn);

// Debian's python3 with numpy (the setup installs python3-numpy), or empty when absent.
std::string PythonWithNumpy();


// A program: $env_var when set, else the first of `names` on PATH; empty when none is found.
std::string FindProgram(const char* env_var, const std::vector<std::string>& names);
// `s` in single quotes for /bin/sh.
std::string ShellQuote(const std::string& s);

struct ChromiumRun {
  int rc = -1;
  double seconds = 0;
  std::string log;
  std::string headless_flag;
};

// Runs chromium headless (--headless=new, then the old --headless) on `url` with `args`, with a
// 60 s timeout and a private profile folder; its stdout goes to stdout_path.
ChromiumRun RunHeadlessChromium(const std::string& chromium, const std::string& args, const std::string& url,
                                const std::string& stdout_path, const std::string& profile);

// Skips (or, with GLAMR_REQUIRE_SHARED=1, fails) the test when `tool` is empty.
#define GLAMR_REQUIRE_TOOL(tool, name)                                                                   \
  do {                                                                                                   \
    if ((tool).empty()) {                                                                                \
      if (::glamr::test::SharedRequired()) FAIL() << name << " is not installed but GLAMR_REQUIRE_SHARED=1"; \
      GTEST_SKIP() << name << " is not installed (apt-get install " << name << "; see scripts/packages.txt)"; \
    }                                                                                                    \
  } while (0)

}  // namespace glamr::test

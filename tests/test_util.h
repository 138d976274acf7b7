// Helpers shared by the test binaries: where the shared material and the glamr binary are.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <string>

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

}  // namespace glamr::test

// The launcher (build/glamr) and its helpers (build/libexec/glamr/): the cheap commands run
// without LibTorch, OpenCV, Ceres, Embree or GL loaded; everything else, every --help
// included, still works through it; a missing helper is a clear error; range errors are short.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <sstream>

#include "tests/help_text.h"
#include "tests/test_util.h"

namespace glamr {
namespace {
namespace fs = std::filesystem;

TEST(CliLauncher, LinksNoHeavyLibrary) {
  std::string out;
  ASSERT_EQ(test::RunCommand("ldd " + test::GlamrBinary(), &out), 0) << out;
  for (const char* lib : {"libtorch", "libc10", "libopencv", "libceres", "libembree", "libOSMesa", "libEGL", "libGL", "libgdal"})
    EXPECT_EQ(out.find(lib), std::string::npos) << "build/glamr links " << lib << ":\n" << out;
  // The helpers link what their commands use, no more (their direct dependencies: Debian's
  // LibTorch itself pulls in OpenCV).
  const std::string libexec = std::string(GLAMR_BINARY_DIR) + "/libexec/glamr/";
  // glamr run: Ceres (static) and the torch-free networks (src/nn's glamr_nn_infer), no LibTorch
  // (its ~290 libraries cost about 0.6 s a process). Of OpenCV only core and imgproc, for the
  // background tracker (src/video; they load in no measurable time): its image and video I/O
  // (imgcodecs, videoio and what they pull in, 0.14 s a process) stays out.
  ASSERT_EQ(test::RunCommand("readelf -d " + libexec + "glamr-run", &out), 0) << out;
  EXPECT_NE(out.find("libzip"), std::string::npos) << out;
  for (const char* lib : {"libtorch", "libc10", "libopencv_imgcodecs", "libopencv_videoio", "libopencv_highgui", "libembree",
                          "libtinygltf", "libOSMesa", "libEGL"})
    EXPECT_EQ(out.find(lib), std::string::npos) << "glamr-run links " << lib << ":\n" << out;
  ASSERT_EQ(test::RunCommand("ldd " + libexec + "glamr-run", &out), 0) << out;
  for (const char* lib : {"libtorch", "libc10", "libopencv_imgcodecs", "libopencv_videoio", "libgdal", "libavcodec"})
    EXPECT_EQ(out.find(lib), std::string::npos) << "glamr-run loads " << lib << ":\n" << out;
  ASSERT_EQ(test::RunCommand("readelf -d " + libexec + "glamr-render", &out), 0) << out;
  EXPECT_NE(out.find("libopencv_core"), std::string::npos) << out;
  for (const char* lib : {"libembree", "libtorch", "libceres"})
    EXPECT_EQ(out.find(lib), std::string::npos) << "glamr-render links " << lib << ":\n" << out;
}

TEST(CliLauncher, VersionAndCheapCommandsRunInProcess) {
  std::string out;
  ASSERT_EQ(test::RunCommand(test::GlamrBinary() + " --version", &out), 0) << out;
  EXPECT_EQ(out, std::string("glamr ") + GLAMR_VERSION + "\n");
  // LD_DEBUG=files lists every object the loader opens: no helper is exec'd, nothing heavy.
  ASSERT_EQ(test::RunCommand("LD_DEBUG=files " + test::GlamrBinary() + " motion stats --help", &out), 0) << out;
  EXPECT_NE(out.find("PATH"), std::string::npos) << out;
  EXPECT_EQ(out.find("glamr-full"), std::string::npos) << out;
  EXPECT_EQ(out.find("libtorch"), std::string::npos) << out;
}

TEST(CliLauncher, EveryHelpWorksThroughTheLauncher) {
  const std::string bin = test::GlamrBinary();
  std::string top;
  ASSERT_EQ(test::RunCommand(bin + " --help", &top), 0) << top;
  const std::vector<std::string> commands = test::HelpSubcommands(top);
  const std::set<std::string> names(commands.begin(), commands.end());
  for (const char* c : {"body", "motion", "synth", "run", "train", "eval", "render", "bench"})
    EXPECT_TRUE(names.count(c)) << "glamr --help does not list " << c << ":\n" << top;
  int checked = 0;
  for (const std::string& c : commands) {
    std::string help;
    ASSERT_EQ(test::RunCommand(bin + " " + c + " --help", &help), 0) << c << ":\n" << help;
    EXPECT_NE(help.find("Usage:"), std::string::npos) << c << ":\n" << help;
    ++checked;
    for (const std::string& s : test::HelpSubcommands(help)) {
      std::string sub;
      EXPECT_EQ(test::RunCommand(bin + " " + c + " " + s + " --help", &sub), 0) << c << " " << s << ":\n" << sub;
      EXPECT_NE(sub.find("Usage:"), std::string::npos) << c << " " << s << ":\n" << sub;
      ++checked;
    }
  }
  EXPECT_GE(checked, 20);
  // A group's listing is the full one (motion preview lives in another helper than stats).
  std::string motion;
  ASSERT_EQ(test::RunCommand(bin + " motion --help", &motion), 0) << motion;
  const std::vector<std::string> m = test::HelpSubcommands(motion);
  for (const char* s : {"import", "stats", "preview", "stitch", "index", "procedural"})
    EXPECT_NE(std::find(m.begin(), m.end(), s), m.end()) << s << " missing from:\n" << motion;
}

TEST(CliLauncher, ErrorsAreTheFullBinarys) {
  std::string out;
  // The full binary's answer: the helper parses the command line unchanged and names the
  // unknown command.
  EXPECT_NE(test::RunCommand(test::GlamrBinary() + " nosuchcommand", &out), 0);
  EXPECT_NE(out.find("unknown command 'nosuchcommand'"), std::string::npos) << out;
  EXPECT_NE(test::RunCommand(test::GlamrBinary(), &out), 0);
  EXPECT_NE(out.find("subcommand"), std::string::npos) << out;
}

TEST(CliLauncher, MissingHelperIsNamed) {
  const std::string dir = test::TempDir("cli-launcher");
  fs::copy_file(test::GlamrBinary(), dir + "/glamr");
  fs::permissions(dir + "/glamr", fs::perms::owner_all);
  std::string out;
  EXPECT_EQ(test::RunCommand(dir + "/glamr --version", &out), 0) << out;
  EXPECT_EQ(test::RunCommand(dir + "/glamr run --help", &out), 127) << out;
  EXPECT_NE(out.find(dir + "/libexec/glamr/glamr-run"), std::string::npos) << out;
}

TEST(CliLauncher, RangeErrorsAreShort) {
  std::string out;
  EXPECT_NE(test::RunCommand(test::GlamrBinary() + " run some/seq --out x --samples 0", &out), 0);
  EXPECT_NE(out.find("--samples: must be in [1, 1000], got 0"), std::string::npos) << out;
  EXPECT_LT(out.size(), 200u) << out;
  EXPECT_EQ(test::RunCommand(test::GlamrBinary() + " eval fid-reference --help", &out), 0);
  EXPECT_NE(out.find("[3, 100000]"), std::string::npos) << out;
  EXPECT_EQ(out.find("1.79769"), std::string::npos) << out;
}

}  // namespace
}  // namespace glamr

// The binary's answers to bad options and stale or unwritable outputs: non-zero exit and a
// message naming the option, file or command.
#include <gtest/gtest.h>

#include <filesystem>

#include "src/core/fs.h"
#include "src/core/npy.h"
#include "tests/test_util.h"

namespace glamr {
namespace {
namespace fs = std::filesystem;

std::string Glamr(const std::string& args, int* rc) {
  std::string out;
  *rc = test::RunCommand(test::GlamrBinary() + " " + args, &out);
  return out;
}

TEST(CliValidate, UnknownCommandsAreNamed) {
  int rc = 0;
  std::string out = Glamr("frobnicate", &rc);
  EXPECT_NE(rc, 0);
  EXPECT_NE(out.find("glamr: unknown command 'frobnicate' (commands: "), std::string::npos) << out;
  EXPECT_NE(out.find("synth"), std::string::npos) << out;
  out = Glamr("motion frob", &rc);
  EXPECT_NE(rc, 0);
  EXPECT_NE(out.find("glamr motion: unknown command 'frob' (commands: import"), std::string::npos) << out;
}

// Each option error is reported as such (not as a failed file), with a short number.
TEST(CliValidate, OptionRangesAreChecked) {
  const std::string dir = test::TempDir("cli-validate-opt");
  const std::string spec = std::string(GLAMR_SOURCE_DIR) + "/scenes/dynamic-h36m.yaml";
  struct Case {
    std::string args, want;
  };
  const std::vector<Case> cases = {
      {"motion import " + dir + " --out " + dir + "/lib --val 1.5", "--val: must be in [0, 1], got 1.5"},
      {"motion import " + dir + " --out " + dir + "/lib --test -0.1", "--test: must be in [0, 1], got -0.1"},
      {"synth " + spec + " --out " + dir + "/b --sequences 0", "--sequences: must be at least 1, got 0"},
      {"synth " + spec + " --out " + dir + "/b --sequences -2", "--sequences: must be at least 1, got -2"},
      {"eval infiller --motions " + dir + " --window 0", "--window: must be at least 2, got 0"},
      {"eval infiller --motions " + dir + " --window -10", "--window: must be at least 2, got -10"},
      {"eval infiller --motions " + dir + " --threads 0", "--threads: must be at least 1, got 0"},
      {"eval infiller --motions " + dir + " --temperature -1", "--temperature: must be >= 0, got -1"},
      {"run " + dir + " --out " + dir + "/r --threads 0", "--threads: must be at least 1, got 0"},
      {"run " + dir + " --out " + dir + "/r --samples 5000", "--samples: must be in [1, 1000], got 5000"},
      {"motion import " + dir + "/empty-src --out " + dir + "/lib2", "no motion files (.bvh, .amc, AMASS .npz) under '" + dir + "/empty-src'"},
      {"synth " + spec + " --out " + dir + "/afile --sequences 1", dir + "/afile: Not a directory (a file stands where a folder is needed)"},
      {"eval " + dir + " --gt " + dir + " --window-s 0", "--window-s: must be positive, got 0"},
      {"eval " + dir + " --gt " + dir + " --window-s nan", "--window-s: 'nan' is not a finite number"},
      {"motion procedural --out ''", "glamr: error: an empty path (an option or argument given as \"\"): nothing can be written there"},
      {"motion procedural --duration 1e9 --out " + dir + "/p.npz", "--duration: must be in [0.001, 3600], got 1e9"},
      {"motion procedural --speed-scale 0 --out " + dir + "/p.npz", "--speed-scale: must be positive, got 0"},
  };
  std::filesystem::create_directories(dir + "/empty-src");
  AtomicWriteFile(dir + "/afile", std::string("not a folder\n"));
  for (const Case& c : cases) {
    int code = 0;
    const std::string out = Glamr(c.args, &code);
    EXPECT_NE(code, 0) << c.args;
    EXPECT_NE(out.find(c.want), std::string::npos) << c.args << "\n" << out;
    EXPECT_EQ(out.find("FAILED"), std::string::npos) << out;
    EXPECT_EQ(out.find("79769313486231"), std::string::npos) << out;  // no 300-digit doubles
  }
  int rc = 0;
  Glamr("synth " + spec + " --out " + dir + "/b --sequences 0", &rc);
  EXPECT_NE(rc, 0);
  EXPECT_FALSE(fs::exists(dir + "/b"));
}

TEST(CliValidate, BodyExportRefusesNonFiniteShapeAndPose) {
  const std::string dir = test::TempDir("cli-validate-body");
  int rc = 0;
  std::string out = Glamr("body export --obj " + dir + "/b.obj --beta 1,nan", &rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("--beta: 'nan': nan is not a finite number"), std::string::npos) << out;
  out = Glamr("body export --obj " + dir + "/p.obj --pose L_knee:nan,0,0", &rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("--pose L_knee: 'nan'"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir + "/b.obj"));
  EXPECT_FALSE(fs::exists(dir + "/p.obj"));
}

TEST(CliValidate, RenderingWhereNothingCanBeWrittenSaysSo) {
  const std::string dir = test::TempDir("cli-validate-render");
  int rc = 0;
  // /proc refuses new files even to root.
  std::string out = Glamr("render motion --procedural 1 --duration 0.2 --width 64 --height 48 --quiet --out /proc/glamr-x.mp4", &rc);
  EXPECT_NE(rc, 0) << out;
  EXPECT_NE(out.find("/proc/glamr-x.mp4: cannot write into the folder '/proc'"), std::string::npos) << out;
  EXPECT_EQ(out.find("ffmpeg stopped reading frames"), std::string::npos) << out;
}

TEST(CliValidate, EvalInfillerFindsTheCommittedWeightsFromAnyFolder) {
  const std::string dir = test::TempDir("cli-validate-evinf");
  const std::string lib = std::string(GLAMR_SOURCE_DIR) + "/scenes/motion";
  std::string out;
  const int rc = test::RunCommand("cd " + dir + " && " + test::GlamrBinary() + " eval infiller --motions " + lib +
                                      " --split all --max-windows 1 --out " + dir + "/inf",
                                  &out);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_EQ(out.find("cannot open"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(dir + "/inf.md")) << out;
}

TEST(CliValidate, ModelChecksumOfTheCommittedWeights) {
  int rc = 0;
  const std::string models = std::string(GLAMR_SOURCE_DIR) + "/models/";
  const std::string out = Glamr("model checksum " + models + "infiller.pt " + models + "trajpred_pipeline.pt", &rc);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("infiller.pt: glamr-infiller-v1, checksum "), std::string::npos) << out;
  EXPECT_NE(out.find("trajpred_pipeline.pt: glamr-trajpred-v1, checksum "), std::string::npos) << out;
}

}  // namespace
}  // namespace glamr

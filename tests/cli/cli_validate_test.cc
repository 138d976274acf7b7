// The binary's answers to bad options and stale or unwritable outputs: non-zero exit and a
// message naming the option, file or command.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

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
      {"run " + dir + " --out " + dir + "/r --config " + dir + "/match.yaml",
       "infill_match.motions '" + dir + "/nolib' is not a motion library (no index.json"},
      {"run " + dir + " --out " + dir + "/r --samples 1 --config " + dir + "/match3.yaml",
       "infill_match.samples 3 is more than the 1 Stage II samples"},
      {"run " + dir + " --out " + dir + "/r --config " + dir + "/tmatch.yaml",
       "trajectory_match.motions '" + dir + "/nolib' is not a motion library (no index.json"},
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
  AtomicWriteFile(dir + "/match.yaml", "infill_match:\n  motions: " + dir + "/nolib\n  samples: 1\n");
  AtomicWriteFile(dir + "/tmatch.yaml", "trajectory_match:\n  motions: " + dir + "/nolib\n");
  AtomicWriteFile(dir + "/match3.yaml", "samples: 5\ninfill_match:\n  motions: " + dir + "/nolib\n  samples: 3\n");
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

TEST(CliValidate, EvalInfillerWithMotionMatching) {
  const std::string dir = test::TempDir("cli-validate-match");
  const std::string lib = std::string(GLAMR_SOURCE_DIR) + "/scenes/motion";
  // A copy of the embedded library whose clips form a train split to match against.
  fs::copy(lib, dir + "/train", fs::copy_options::recursive);
  {
    std::ifstream in(dir + "/train/index.json");
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    for (size_t p = text.find("\"test\""); p != std::string::npos; p = text.find("\"test\"", p)) text.replace(p, 6, "\"train\"");
    std::ofstream(dir + "/train/index.json") << text;
  }
  const std::string base = "eval infiller --motions " + lib + " --split test --convae none --max-windows 2 --out " + dir + "/inf";
  for (const auto& [args, expect] : std::vector<std::pair<std::string, std::string>>{
           {" --match-samples 2", "--match-samples needs --match-motions DIR"},
           {" --match-motions " + dir + "/train --match-samples 6", "--match-samples 6 is more than --samples 5"},
           {" --match-motions " + lib + " --match-split test --match-samples 5", "holds the clips of --split test"},
           {" --match-motions " + lib + " --match-split all --match-samples 5", "holds the clips of --split test"},
           {" --match-motions " + dir + "/none --match-samples 5", "not a motion library"}}) {
    int rc = 0;
    const std::string out = Glamr(base + args, &rc);
    EXPECT_NE(rc, 0) << args << out;
    EXPECT_NE(out.find(expect), std::string::npos) << args << out;
  }
  int rc = 0;
  const std::string out = Glamr(base + " --match-motions " + dir + "/train --match-samples 5", &rc);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("motion matching (best of 5)"), std::string::npos) << out;
  EXPECT_NE(out.find("train split, with mirrors"), std::string::npos) << out;
  std::ifstream md(dir + "/inf.md");
  std::stringstream ss;
  ss << md.rdbuf();
  EXPECT_NE(ss.str().find("motion matching (best of 5)"), std::string::npos);
  EXPECT_NE(ss.str().find("PA-MPJPE of each sample"), std::string::npos);
}

TEST(CliValidate, RunRefusesToMatchASequenceAgainstItsOwnMotion) {
  const std::string dir = test::TempDir("cli-validate-ownclip");
  const std::string lib = std::string(GLAMR_SOURCE_DIR) + "/scenes/motion";  // one split: test
  // A benchmark sequence made from a take that the embedded library's stitched clips hold; the
  // check comes before the observations are read, so obs.npz need not be a real one.
  fs::create_directories(dir + "/seq");
  AtomicWriteFile(dir + "/seq/obs.npz", "not read");
  AtomicWriteFile(dir + "/seq/meta.json", R"({"people": [{"motion": "x", "source": "mocap/other/a.bvh"},
                                             {"motion": "mocap/cmu/bvh/06/06_02", "source": "mocap/cmu/bvh/06/06_02.bvh.gz"}]})");
  for (const auto& [block, expect] : std::vector<std::pair<std::string, std::string>>{
           {"trajectory_match:\n  motions: " + lib + "\n  split: test\n",
            "person 1 was made from cmu/bvh/06/06_02, which the test split of the motion library " + lib +
                " holds (clip embedded/cmu-start-walk-turns-b); trajectory_match.split 'test' would match the sequence against its own motion"},
           {"infill_match:\n  motions: " + lib + "\n  split: val+test\n  samples: 1\n", "infill_match.split 'val+test' would match"}}) {
    AtomicWriteFile(dir + "/c.yaml", block);
    int rc = 0;
    const std::string out = Glamr("run " + dir + "/seq --out " + dir + "/out --config " + dir + "/c.yaml", &rc);
    EXPECT_NE(rc, 0) << out;
    EXPECT_NE(out.find(expect), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(dir + "/out/result.npz"));
  }
  // The same through the command line's library, with the shipped matched config.
  const std::string matched = std::string(GLAMR_SOURCE_DIR) + "/scenes/glamr-run-matched.yaml";
  for (const auto& [args, expect] : std::vector<std::pair<std::string, std::string>>{
           {" --config " + matched + " --match-motions " + lib + " --match-split test", "infill_match.split 'test' would match"},
           {" --config " + matched + " --match-motions " + lib + " --match-split tset", "--match-split: unknown split 'tset'"},
           {" --config " + matched + " --match-motions " + dir + "/nolib", "infill_match.motions '" + dir + "/nolib' is not a motion library"},
           {" --match-motions " + lib, "--match-motions / --match-split: the config (the built-in defaults) matches nothing"}}) {
    int rc = 0;
    const std::string out = Glamr("run " + dir + "/seq --out " + dir + "/out" + args, &rc);
    EXPECT_NE(rc, 0) << args << out;
    EXPECT_NE(out.find(expect), std::string::npos) << args << out;
  }
  // Another split passes the check (and then fails on the fake observations, not on it).
  AtomicWriteFile(dir + "/c.yaml", "trajectory_match:\n  motions: " + lib + "\n  split: train\n");
  int rc = 0;
  const std::string out = Glamr("run " + dir + "/seq --out " + dir + "/out --config " + dir + "/c.yaml", &rc);
  EXPECT_NE(rc, 0) << out;
  EXPECT_EQ(out.find("would match the sequence"), std::string::npos) << out;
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

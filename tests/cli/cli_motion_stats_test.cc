// `glamr motion stats` gait numbers of clips, libraries and benchmarks; `glamr motion stitch`
// and `index`, as the embedded default library was made.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "tests/test_util.h"

namespace glamr {
namespace {
namespace fs = std::filesystem;

// The numbers of the row whose first column is `name`.
std::vector<double> Row(const std::string& out, const std::string& name) {
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string first;
    ls >> first;
    if (first != name) continue;
    std::vector<double> v;
    double x;
    while (ls >> x) v.push_back(x);
    return v;
  }
  return {};
}

TEST(CliMotion, StatsStitchAndIndex) {
  const std::string dir = test::TempDir("cli-motion"), bin = test::GlamrBinary();
  std::string out;
  ASSERT_EQ(test::RunCommand(bin + " motion procedural --seed 1 --duration 6 --out " + dir + "/a.npz", &out), 0) << out;
  ASSERT_EQ(test::RunCommand(bin + " motion procedural --seed 2 --duration 5 --out " + dir + "/b.npz", &out), 0) << out;
  ASSERT_EQ(test::RunCommand(bin + " motion stats " + dir + "/a.npz " + dir + "/b.npz", &out), 0) << out;
  // frames, speed, ankle, turn, turn p99, heading, steps, step
  const std::vector<double> a = Row(out, "procedural/walk-1");
  ASSERT_EQ(a.size(), 8u) << out;
  EXPECT_EQ(a[0], 180);
  EXPECT_GT(a[1], 0.5);
  EXPECT_LT(a[2], 0.05);  // planted feet
  EXPECT_GT(a[6], 4);     // steps
  EXPECT_EQ(Row(out, "procedural/walk-2").size(), 8u) << out;

  // Two clips joined with a left turn: longer than either, a library of it indexed.
  fs::create_directories(dir + "/lib");
  ASSERT_EQ(test::RunCommand(bin + " motion stitch " + dir + "/a.npz " + dir + "/b.npz --turns 45 --name joined --licence CC0 --out " +
                                 dir + "/lib/ab.npz",
                             &out),
            0)
      << out;
  ASSERT_EQ(test::RunCommand(bin + " motion index " + dir + "/lib --split test", &out), 0) << out;
  ASSERT_EQ(test::RunCommand(bin + " motion stats " + dir + "/lib --gait", &out), 0) << out;
  const std::vector<double> j = Row(out, "joined");
  ASSERT_EQ(j.size(), 8u) << out;
  EXPECT_GT(j[0], 180);
  EXPECT_LT(j[0], 180 + 150);
  EXPECT_NE(out.find("split test"), std::string::npos) << out;

  // Errors name what is wrong.
  EXPECT_NE(test::RunCommand(bin + " motion stitch " + dir + "/a.npz " + dir + "/b.npz --turns x --out " + dir + "/c.npz", &out), 0);
  EXPECT_NE(out.find("'x' is not a number"), std::string::npos) << out;
  EXPECT_NE(test::RunCommand(bin + " motion stitch " + dir + "/a.npz " + dir + "/b.npz --turns 1,2 --out " + dir + "/c.npz", &out), 0);
  EXPECT_NE(out.find("2 turns for 2 clips"), std::string::npos) << out;
  EXPECT_NE(test::RunCommand(bin + " motion stats " + dir + "/nothing", &out), 0);
  EXPECT_NE(out.find("nothing"), std::string::npos) << out;
  fs::remove_all(dir);
}

TEST(CliMotion, StatsOfABenchmarkAndTheEmbeddedLibrary) {
  const std::string dir = test::TempDir("cli-motion-bench"), bin = test::GlamrBinary();
  std::string out;
  ASSERT_EQ(test::RunCommand(bin + " synth " + GLAMR_SOURCE_DIR + "/scenes/dynamic-h36m.yaml --out " + dir + "/bench --sequences 1 --quiet",
                             &out),
            0)
      << out;
  ASSERT_EQ(test::RunCommand(bin + " motion stats " + dir + "/bench", &out), 0) << out;
  const std::vector<double> s = Row(out, "seq_0000");
  ASSERT_EQ(s.size(), 8u) << out;
  EXPECT_EQ(s[0], 300);
  EXPECT_GT(s[1], 0.3);  // the committed clips walk
  EXPECT_GT(s[6], 5);
  ASSERT_EQ(test::RunCommand(bin + " motion stats " + std::string(GLAMR_SOURCE_DIR) + "/scenes/motion --gait", &out), 0) << out;
  EXPECT_NE(out.find("embedded/cmu-walk-turns-a"), std::string::npos) << out;
  EXPECT_NE(out.find("CMU"), std::string::npos) << out;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace glamr

// `glamr body import-makehuman` on the shared CC0 MakeHuman material, `glamr body info` on its
// output, and `glamr bench --body` with it end to end (synth, run, eval, report) on one short
// sequence: the benchmark's people are the MakeHuman body.
#include <gtest/gtest.h>

#include <filesystem>

#include "src/core/config.h"
#include "src/core/fs.h"
#include "tests/test_util.h"

namespace glamr {
namespace {
namespace fs = std::filesystem;

std::string Glamr(const std::string& args, int* rc) {
  std::string out;
  *rc = test::RunCommand(test::GlamrBinary() + " " + args + " 2>&1", &out);
  return out;
}

TEST(CliMakeHuman, ImportInfoAndBenchEndToEnd) {
  std::string mh;
  GLAMR_REQUIRE_SHARED("body/makehuman", mh);
  const std::string dir = test::TempDir("cli-makehuman");
  int rc = 0;
  std::string out = Glamr("body import-makehuman " + mh + " --out " + dir + "/makehuman.npz --obj " + dir + "/rest.obj", &rc);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("13380 of 19158 vertices"), std::string::npos) << out;
  EXPECT_NE(out.find("10 shape directions"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(dir + "/rest.obj"));
  out = Glamr("body info " + dir + "/makehuman.npz", &rc);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("closed mesh      yes"), std::string::npos) << out;
  EXPECT_NE(out.find("max influences   4 per vertex"), std::string::npos) << out;
  EXPECT_NE(out.find("consistency      ok"), std::string::npos) << out;

  out = Glamr("bench --body " + dir + "/makehuman.npz --out " + dir + "/bench --sequences 1 --frames 60 --no-render --quiet", &rc);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("G-MPJPE"), std::string::npos) << out;
  const nlohmann::json meta = ReadJsonFile(dir + "/bench/bench/seq_0000/meta.json");
  EXPECT_EQ(meta["people"][0]["body"].get<std::string>(), fs::absolute(dir + "/makehuman.npz").string());
  for (const char* f : {"report.html", "eval/table1.json", "results/glamr/seq_0000/result.npz"})
    EXPECT_TRUE(fs::exists(dir + "/bench/" + f)) << f;

  out = Glamr("body import-makehuman " + dir + " --out " + dir + "/bad.npz", &rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("base.obj: file not found"), std::string::npos) << out;
}

}  // namespace
}  // namespace glamr

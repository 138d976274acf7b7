// `glamr bench` end to end on the embedded default (the committed real clips of scenes/motion, committed weights), the
// report opened in headless Chromium, and --compare failing on a degraded result.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/test_util.h"

namespace glamr {
namespace {
namespace fs = std::filesystem;

size_t Count(const std::string& s, const std::string& needle) {
  size_t n = 0;
  for (size_t p = s.find(needle); p != std::string::npos; p = s.find(needle, p + 1)) ++n;
  return n;
}

std::string ReadText(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(CliBench, ReportInChromiumAndCompareFailsOnADegradedResult) {
  const std::string dir = test::TempDir("cli-bench");
  const std::string out = dir + "/run", bin = test::GlamrBinary();
  const std::string small = " --sequences 2 --frames 90 --quiet";
  std::string log;
  ASSERT_EQ(test::RunCommand(bin + " bench --out " + out + small, &log), 0) << log;
  for (const char* f : {"report.html", "eval/table1.json", "eval/world.json", "eval/per_frame.json", "bench/seq_0001/gt.npz",
                        "results/glamr/seq_0000/result.npz", "videos/seq_0000/overlay.mp4", "videos/seq_0001/poster.png"})
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  EXPECT_NE(log.find("G-MPJPE"), std::string::npos) << log;

  // The report in a browser: tables, per-frame plots and the videos are in the page.
  const std::string chromium = test::FindProgram("GLAMR_CHROMIUM", {"chromium", "chromium-browser", "google-chrome"});
  GLAMR_REQUIRE_TOOL(chromium, "chromium");
  const std::string dom_path = dir + "/dom.html";
  const test::ChromiumRun run = test::RunHeadlessChromium(chromium, "--dump-dom", "file://" + fs::absolute(out + "/report.html").string(),
                                                          dom_path, dir + "/profile");
  ASSERT_EQ(run.rc, 0) << run.log;
  const std::string dom = ReadText(dom_path);
  // Overall, then per sequence: the Table-1 and world-grounded tables each.
  EXPECT_EQ(Count(dom, "<table class=\"metrics\""), 2u + 2u * 2u) << dom.substr(0, 2000);
  EXPECT_NE(dom.find("GLAMR protocol (paper Table 1)"), std::string::npos);
  EXPECT_NE(dom.find("World-grounded protocol"), std::string::npos);
  EXPECT_NE(dom.find("GLAMR w/o trajectory predictor"), std::string::npos);
  EXPECT_NE(dom.find("GLAMR w/o opt. ego trajectory"), std::string::npos);
  EXPECT_EQ(Count(dom, "<figure class=\"plot\""), 4u);
  EXPECT_EQ(Count(dom, "<video"), 2u);
  EXPECT_NE(dom.find("src=\"videos/seq_0000/overlay.mp4\""), std::string::npos);

  // Comparing with an identical earlier run passes; with a better earlier run it fails.
  const std::string old = dir + "/old";
  fs::create_directories(old);
  fs::copy(out + "/eval", old + "/eval", fs::copy_options::recursive);
  ASSERT_EQ(test::RunCommand(bin + " bench --out " + out + small + " --no-render --compare " + old, &log), 0) << log;
  EXPECT_NE(log.find("0 of "), std::string::npos) << log;
  nlohmann::json t1 = nlohmann::json::parse(ReadText(old + "/eval/table1.json"));
  for (auto& row : t1["rows"])
    if (row["sequence"] == "overall" && row["method"] == "GLAMR")
      row["values"]["g_mpjpe"] = row["values"]["g_mpjpe"].get<double>() * 0.5;
  std::ofstream(old + "/eval/table1.json") << t1.dump();
  EXPECT_NE(test::RunCommand(bin + " bench --out " + out + small + " --no-render --compare " + old, &log), 0) << log;
  EXPECT_NE(log.find("regression"), std::string::npos) << log;
  EXPECT_NE(ReadText(out + "/compare.md").find("**worse**"), std::string::npos);
  // A --compare folder without an evaluation fails before any work, naming the file.
  EXPECT_NE(test::RunCommand(bin + " bench --out " + out + small + " --compare " + dir + "/nothing", &log), 0);
  EXPECT_NE(log.find("nothing/eval/table1.json"), std::string::npos) << log;
  fs::remove_all(dir);
}

TEST(CliEval, BaselinesOnlyAndClearErrors) {
  const std::string dir = test::TempDir("cli-eval");
  const std::string bin = test::GlamrBinary();
  std::string log;
  ASSERT_EQ(test::RunCommand(bin + " synth " + GLAMR_SOURCE_DIR + "/scenes/dynamic-h36m.yaml --out " + dir +
                                 "/bench --sequences 1 --quiet",
                             &log),
            0)
      << log;
  // Without results: the baselines alone; with a missing result folder: an error naming it.
  ASSERT_EQ(test::RunCommand(bin + " eval --gt " + dir + "/bench --out " + dir + "/eval --baselines linear,last-pose --quiet", &log), 0)
      << log;
  EXPECT_NE(log.find("estimates + last pose + static camera"), std::string::npos) << log;
  EXPECT_TRUE(fs::exists(dir + "/eval/world.csv"));
  EXPECT_NE(test::RunCommand(bin + " eval " + dir + "/missing --gt " + dir + "/bench --baselines none", &log), 0);
  EXPECT_NE(log.find("missing"), std::string::npos) << log;
  EXPECT_NE(test::RunCommand(bin + " eval --gt " + dir + "/bench --baselines linear,magic", &log), 0);
  EXPECT_NE(log.find("unknown baseline 'magic'"), std::string::npos) << log;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace glamr

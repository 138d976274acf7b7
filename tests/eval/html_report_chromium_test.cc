// Opens the HTML report in headless Chromium (Debian's `chromium`, scripts/packages.txt): the
// dumped DOM must hold the tables, plots and video, and a screenshot must show something. Skips
// with a reason when chromium or ffmpeg is absent, fails instead when GLAMR_REQUIRE_SHARED=1 (CI).
// GLAMR_CHROMIUM names another browser binary; GLAMR_KEEP_TEST_OUTPUT=1 keeps the temporary
// folder (report, video, screenshot) and prints its path.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <string>

#include "eval/html_report.h"
#include "src/core/fs.h"
#include "tests/test_util.h"

namespace glamr::eval {
namespace {
namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

size_t Count(const std::string& haystack, const std::string& needle) {
  size_t n = 0;
  for (size_t p = haystack.find(needle); p != std::string::npos; p = haystack.find(needle, p + needle.size())) ++n;
  return n;
}

std::string PercentDecode(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size()) {
      out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

MetricTable Table(const std::string& title, const std::vector<std::string>& sequences) {
  MetricTable t;
  t.title = title;
  t.columns = {{"g_mpjpe", "G-MPJPE", "mm", 1, true}, {"pa_mpjpe", "PA-MPJPE", "mm", 1, true},
               {"accel", "Accel", "mm/frame^2", 2, true}};
  double v = 100;
  for (const std::string& seq : sequences) {
    t.rows.push_back({seq, "GLAMR", {v, 0.4 * v, 0.05 * v}});
    t.rows.push_back({seq, "estimates + linear interp.", {1.7 * v, kNaN, 0.09 * v}});
    t.rows.push_back({seq, "estimates + last pose", {2.1 * v, 0.45 * v, 0.03 * v}});
    v += 37;
  }
  return t;
}

ReportPlot Plot(const std::string& seq, int frames, double phase) {
  ReportPlot p;
  p.title = seq + ": G-MPJPE per frame";
  p.y_label = "G-MPJPE (mm)";
  ReportSeries glamr{"GLAMR", {}}, interp{"estimates + linear interp.", {}};
  for (int i = 0; i < frames; ++i) {
    glamr.values.push_back(120 + 60 * std::sin(0.08 * i + phase));
    interp.values.push_back(i >= 30 && i < 45 ? kNaN : 260 + 90 * std::cos(0.05 * i + phase));
  }
  p.series = {glamr, interp};
  p.shaded = {{30, 45}, {70, 80}};
  return p;
}

// A report with 2 tables, 2 plots and 1 video (a real MP4 made by ffmpeg, a PNG poster) in
// `dir`; returns the report's path.
std::string WriteSampleReport(const std::string& dir, const std::string& ffmpeg) {
  fs::create_directories(dir + "/videos");
  std::string log;
  const std::string mp4 = dir + "/videos/seq_0000.mp4";
  const int rc = test::RunCommand(test::ShellQuote(ffmpeg) +
                                      " -nostdin -loglevel error -y -f lavfi -i testsrc=duration=1:size=160x120:rate=10"
                                      " -pix_fmt yuv420p " +
                                      test::ShellQuote(mp4),
                                  &log);
  EXPECT_EQ(rc, 0) << log;
  cv::Mat poster(120, 160, CV_8UC3, cv::Scalar(40, 160, 230));
  cv::rectangle(poster, cv::Rect(20, 20, 60, 80), cv::Scalar(200, 60, 20), cv::FILLED);
  EXPECT_TRUE(cv::imwrite(dir + "/videos/seq_0000.png", poster));

  HtmlReport r;
  r.title = "GLAMR-Bench report <chromium test>";
  r.facts = {{"spec", "specs/test.yaml"}, {"seed", "1"}, {"git commit", "0000000"}, {"run time", "12.3 s"}};
  ReportSection overall;
  overall.heading = "Overall";
  overall.text_markdownish = "Errors of **every method**, averaged over `2` sequences.";
  overall.tables = {Table("Overall metrics", {"overall"}), Table("Per-sequence metrics", {"seq_0000", "seq_0001"})};
  ReportSection per_seq;
  per_seq.heading = "Per-frame errors";
  per_seq.plots = {Plot("seq_0000", 90, 0), Plot("seq_0001", 90, 1.3)};
  per_seq.videos = {{"seq_0000: input and GLAMR's result", "videos/seq_0000.mp4", "videos/seq_0000.png"}};
  r.sections = {overall, per_seq};
  const std::string path = dir + "/report.html";
  WriteHtmlReport(r, path);
  return path;
}

class HtmlReportChromium : public ::testing::Test {
 protected:
  void SetUp() override {
    chromium_ = test::FindProgram("GLAMR_CHROMIUM", {"chromium", "chromium-browser", "google-chrome"});
    ffmpeg_ = test::FindProgram("GLAMR_FFMPEG", {"ffmpeg"});
    dir_ = test::TempDir("html-report-chromium");
  }
  void TearDown() override {
    const char* keep = std::getenv("GLAMR_KEEP_TEST_OUTPUT");
    if (keep && std::string(keep) == "1") {
      std::cout << "[ output   ] kept " << dir_ << "\n";
    } else {
      fs::remove_all(dir_);
    }
  }
  std::string chromium_, ffmpeg_, dir_;
};

TEST_F(HtmlReportChromium, DumpedDomHasTablesPlotsAndVideo) {
  GLAMR_REQUIRE_TOOL(chromium_, "chromium");
  GLAMR_REQUIRE_TOOL(ffmpeg_, "ffmpeg");
  const std::string report = WriteSampleReport(dir_, ffmpeg_);
  const std::string dom_path = dir_ + "/dom.html";
  const test::ChromiumRun run = test::RunHeadlessChromium(chromium_, "--dump-dom", "file://" + report, dom_path, dir_ + "/profile");
  std::cout << "[ chromium ] " << run.headless_flag << " --dump-dom took " << run.seconds << " s\n";
  RecordProperty("chromium_dump_dom_seconds", std::to_string(run.seconds));
  ASSERT_EQ(run.rc, 0) << run.log;
  const std::string dom = ReadFileText(dom_path);
  ASSERT_NE(dom.find("id=\"report-title\""), std::string::npos) << "chromium printed no page:\n" << dom << run.log;

  // Tables: two, with their captions and one metric row per (sequence, method).
  EXPECT_EQ(Count(dom, "<table class=\"metrics\""), 2u);
  EXPECT_NE(dom.find("<caption>Overall metrics</caption>"), std::string::npos);
  EXPECT_NE(dom.find("<caption>Per-sequence metrics</caption>"), std::string::npos);
  const size_t t0 = dom.find("id=\"table-0\""), t1 = dom.find("id=\"table-1\"");
  ASSERT_NE(t0, std::string::npos);
  ASSERT_NE(t1, std::string::npos);
  const std::string table0 = dom.substr(t0, dom.find("</table>", t0) - t0);
  const std::string table1 = dom.substr(t1, dom.find("</table>", t1) - t1);
  EXPECT_EQ(Count(table0, "<tr class=\"metric-row\">"), 3u);
  EXPECT_EQ(Count(table1, "<tr class=\"metric-row\">"), 6u);
  EXPECT_EQ(Count(table1, "<tbody class=\"sequence-group\""), 2u);
  EXPECT_NE(table0.find("<td class=\"na\">-</td>"), std::string::npos);
  EXPECT_NE(dom.find("&lt;chromium test&gt;"), std::string::npos);  // escaped text stays text

  // Plots: two SVGs inside figure.plot, two series each.
  EXPECT_EQ(Count(dom, "<figure class=\"plot\""), 2u);
  EXPECT_EQ(Count(dom, "<svg class=\"plot-svg\""), 2u);
  EXPECT_EQ(Count(dom, "<path class=\"series\""), 4u);
  EXPECT_NE(dom.find("<figcaption>seq_0001: G-MPJPE per frame</figcaption>"), std::string::npos);

  // The video: one element whose src and poster exist relative to the report.
  EXPECT_EQ(Count(dom, "<video"), 1u);
  std::smatch m;
  const std::regex video_re("<video[^>]*\\ssrc=\"([^\"]+)\"[^>]*>");
  ASSERT_TRUE(std::regex_search(dom, m, video_re)) << dom;
  const std::string video_tag = m[0];
  EXPECT_EQ(std::string(m[1]), "videos/seq_0000.mp4");
  EXPECT_NE(video_tag.find("controls"), std::string::npos);
  EXPECT_NE(video_tag.find("muted"), std::string::npos);
  EXPECT_NE(video_tag.find("preload=\"metadata\""), std::string::npos);
  const fs::path video_file = fs::path(report).parent_path() / PercentDecode(m[1]);
  ASSERT_TRUE(fs::exists(video_file)) << video_file;
  const std::vector<uint8_t> mp4 = ReadFileBytes(video_file.string());
  ASSERT_GT(mp4.size(), 8u);
  EXPECT_EQ(std::string(mp4.begin() + 4, mp4.begin() + 8), "ftyp");  // an MP4 (ISO BMFF) file
  std::smatch pm;
  ASSERT_TRUE(std::regex_search(video_tag, pm, std::regex("poster=\"([^\"]+)\"")));
  EXPECT_TRUE(fs::exists(fs::path(report).parent_path() / PercentDecode(pm[1])));
  EXPECT_NE(dom.find("<a class=\"download\" href=\"videos/seq_0000.mp4\" download=\"\">"), std::string::npos);
}

TEST_F(HtmlReportChromium, ScreenshotIsNotBlank) {
  GLAMR_REQUIRE_TOOL(chromium_, "chromium");
  GLAMR_REQUIRE_TOOL(ffmpeg_, "ffmpeg");
  const std::string report = WriteSampleReport(dir_, ffmpeg_);
  const std::string png = dir_ + "/screenshot.png";
  const test::ChromiumRun run = test::RunHeadlessChromium(chromium_, "--hide-scrollbars --window-size=1200,2000 --screenshot=" + test::ShellQuote(png),
                                      "file://" + report, dir_ + "/screenshot.stdout", dir_ + "/profile");
  std::cout << "[ chromium ] " << run.headless_flag << " --screenshot took " << run.seconds << " s\n";
  RecordProperty("chromium_screenshot_seconds", std::to_string(run.seconds));
  ASSERT_EQ(run.rc, 0) << run.log;
  const cv::Mat img = cv::imread(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << "no readable PNG at " << png << "\n" << run.log;
  EXPECT_EQ(img.cols, 1200);
  EXPECT_EQ(img.rows, 2000);
  // Not all one colour: a spread of values, and a real share of non-background pixels.
  double lo = 0, hi = 0;
  cv::Mat gray;
  cv::cvtColor(img, gray, cv::COLOR_BGR2GRAY);
  cv::minMaxLoc(gray, &lo, &hi);
  EXPECT_GT(hi - lo, 100) << "the screenshot is (nearly) one colour";
  const cv::Vec3b background = img.at<cv::Vec3b>(img.rows - 1, img.cols - 1);
  cv::Mat differs;
  cv::inRange(img, cv::Scalar(background[0], background[1], background[2]),
              cv::Scalar(background[0], background[1], background[2]), differs);
  const double non_background = 1.0 - cv::countNonZero(differs) / static_cast<double>(img.total());
  EXPECT_GT(non_background, 0.02) << "only " << non_background * 100 << "% of the pixels differ from the background";
  // The plots were drawn: pixels near the first series' colour #1f77b4 (BGR 180,119,31).
  cv::Mat blue;
  cv::inRange(img, cv::Scalar(150, 90, 0), cv::Scalar(210, 150, 70), blue);
  EXPECT_GT(cv::countNonZero(blue), 200) << "no plot line of the first series in the screenshot";
}

}  // namespace
}  // namespace glamr::eval

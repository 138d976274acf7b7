#include "eval/html_report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include "src/core/fs.h"
#include "tests/test_util.h"

namespace glamr::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

size_t Count(const std::string& haystack, const std::string& needle) {
  size_t n = 0;
  for (size_t p = haystack.find(needle); p != std::string::npos; p = haystack.find(needle, p + needle.size())) ++n;
  return n;
}

// The text between the first occurrence of `open` and the next `close` after it.
std::string Between(const std::string& s, const std::string& open, const std::string& close) {
  const size_t b = s.find(open);
  if (b == std::string::npos) return {};
  const size_t e = s.find(close, b);
  return s.substr(b, e == std::string::npos ? std::string::npos : e - b);
}

MetricTable SampleTable() {
  MetricTable t;
  t.title = "Dynamic benchmark";
  t.columns = {{"g_mpjpe", "G-MPJPE", "mm", 1, true}, {"pa", "PA-MPJPE", "mm", 1, true}, {"score", "Score", "", 2, false}};
  t.rows = {{"overall", "GLAMR", {806.24, 52.0, 0.5}},
            {"overall", "estimates + linear interp.", {1735.2, kNaN, 0.75}},
            {"seq_01", "GLAMR", {700.0, 40.04, 0.1}},
            {"seq_01", "estimates + last pose", {1318.1, 39.96, 0.2}}};
  return t;
}

HtmlReport SampleReport() {
  HtmlReport r;
  r.title = "GLAMR-Bench <dynamic> & \"friends\"";
  r.facts = {{"spec", "specs/dynamic.yaml"}, {"seed", "7"}, {"git commit", "abc1234"}};
  ReportSection s;
  s.heading = "Results";
  s.text_markdownish = "Every method on **all** sequences of `dynamic`.\n\n- first <item>\n- second";
  s.tables = {SampleTable()};
  ReportPlot p;
  p.title = "seq_0000: G-MPJPE per frame";
  p.y_label = "G-MPJPE (mm)";
  p.series = {{"GLAMR", {10, 20, 30, 40, 50, 60}}, {"estimates", {15, kNaN, 25, 35, kNaN, 45}}};
  p.shaded = {{1, 3}};
  s.plots = {p};
  s.videos = {{"seq_0000 overlay", "videos/seq_0000.mp4", "videos/seq_0000.png"}};
  r.sections = {s};
  return r;
}

TEST(HtmlReport, EscapesAllText) {
  EXPECT_EQ(HtmlEscape("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&#39;");
  HtmlReport r = SampleReport();
  r.facts.push_back({"note <x>", "a & b"});
  r.sections[0].tables[0].rows[0].method = "GLAMR <no traj>";
  r.sections[0].plots[0].series[0].label = "A&B";
  const std::string html = RenderHtmlReport(r);
  EXPECT_NE(html.find("<title>GLAMR-Bench &lt;dynamic&gt; &amp; &quot;friends&quot;</title>"), std::string::npos);
  EXPECT_NE(html.find("<h1 id=\"report-title\">GLAMR-Bench &lt;dynamic&gt; &amp; &quot;friends&quot;</h1>"),
            std::string::npos);
  EXPECT_EQ(html.find("<dynamic>"), std::string::npos);
  EXPECT_NE(html.find("<dt>note &lt;x&gt;</dt><dd>a &amp; b</dd>"), std::string::npos);
  EXPECT_NE(html.find(">GLAMR &lt;no traj&gt;</th>"), std::string::npos);
  EXPECT_NE(html.find(">A&amp;B</text>"), std::string::npos);
  // The markdown subset: bold, code and a list, with the list item's "<item>" escaped.
  EXPECT_NE(html.find("<p>Every method on <strong>all</strong> sequences of <code>dynamic</code>.</p>"),
            std::string::npos);
  EXPECT_NE(html.find("<li>first &lt;item&gt;</li>"), std::string::npos);
}

TEST(HtmlReport, TableHasCaptionGroupsUnitsNaNAndBestInBold) {
  const std::string html = RenderHtmlReport(SampleReport());
  const std::string table = Between(html, "<table class=\"metrics\" id=\"table-0\">", "</table>");
  ASSERT_FALSE(table.empty()) << html;
  EXPECT_NE(table.find("<caption>Dynamic benchmark</caption>"), std::string::npos);
  EXPECT_NE(table.find("G-MPJPE <span class=\"unit\">(mm)</span>"), std::string::npos);
  EXPECT_EQ(Count(table, "<tbody class=\"sequence-group\""), 2u);
  EXPECT_EQ(Count(table, "<tr class=\"metric-row\">"), 4u);
  EXPECT_LT(table.find("data-sequence=\"overall\""), table.find("data-sequence=\"seq_01\""));
  EXPECT_NE(table.find("<th scope=\"row\">GLAMR</th><td class=\"best\"><b>806.2</b></td><td class=\"best\"><b>52.0</b>"
                       "</td><td>0.50</td></tr>"),
            std::string::npos)
      << table;
  // NaN prints as "-" and is never the best; higher-is-better picks the largest.
  EXPECT_NE(table.find("<th scope=\"row\">estimates + linear interp.</th><td>1735.2</td><td class=\"na\">-</td>"
                       "<td class=\"best\"><b>0.75</b></td></tr>"),
            std::string::npos)
      << table;
  // A tie at the printed precision (40.04 and 39.96 both print 40.0): both bold.
  EXPECT_EQ(Count(table, "<b>40.0</b>"), 2u);
  EXPECT_EQ(table.find("nan"), std::string::npos);
}

TEST(HtmlReport, TableNotesFollowTheTableEscaped) {
  HtmlReport r = SampleReport();
  r.sections[0].tables[0].notes = {"FID <n/a>: 4 segments"};
  const std::string html = RenderHtmlReport(r);
  const size_t table_end = html.find("</table>");
  const size_t note = html.find("<p class=\"table-note\">FID &lt;n/a&gt;: 4 segments</p>");
  ASSERT_NE(note, std::string::npos) << html;
  EXPECT_GT(note, table_end);
  EXPECT_EQ(RenderHtmlReport(SampleReport()).find("table-note\">"), std::string::npos);
}

TEST(HtmlReport, MalformedTableThrows) {
  HtmlReport r = SampleReport();
  r.sections[0].tables[0].rows[1].values.pop_back();
  EXPECT_NE(test::ErrorOf([&] { RenderHtmlReport(r); }).find("values for 3 columns"), std::string::npos);
}

TEST(HtmlReport, HugeValuesPrintInFull) {
  HtmlReport r = SampleReport();
  r.sections[0].tables[0].rows[1].values[0] = 1e300;  // a diverged method
  r.sections[0].plots[0].series[1].values[0] = 1e300;
  const std::string html = RenderHtmlReport(r);
  const std::string cell = Between(html, "<td>1000000000000000052", "</td>");  // 1e300 as a double
  EXPECT_EQ(cell.size(), 4 + 301 + 2u) << cell;                             // "<td>", 301 digits, ".0"
  EXPECT_EQ(cell.substr(cell.size() - 2), ".0");
}

TEST(HtmlReport, PlotHasOnePathPerSeriesBrokenAtNaN) {
  const std::string html = RenderHtmlReport(SampleReport());
  const std::string fig = Between(html, "<figure class=\"plot\" id=\"plot-0\">", "</figure>");
  ASSERT_FALSE(fig.empty());
  EXPECT_EQ(Count(fig, "<svg"), 1u);
  EXPECT_NE(fig.find("<figcaption>seq_0000: G-MPJPE per frame</figcaption>"), std::string::npos);
  EXPECT_EQ(Count(fig, "<path class=\"series\""), 2u);
  // Series 0 is one unbroken run: one moveto and 5 linetos.
  const std::string d0 = Between(fig, "data-series=\"0\" d=\"", "\" fill");
  EXPECT_EQ(Count(d0, "M"), 1u) << d0;
  EXPECT_EQ(Count(d0, "L"), 5u) << d0;
  // Series 1 = {15, NaN, 25, 35, NaN, 45}: runs {0}, {2,3}, {5}; isolated points are dots (h0).
  const std::string d1 = Between(fig, "data-series=\"1\" d=\"", "\" fill");
  EXPECT_EQ(Count(d1, "M"), 3u) << d1;
  EXPECT_EQ(Count(d1, "L"), 1u) << d1;
  EXPECT_EQ(Count(d1, "h0"), 2u) << d1;
  EXPECT_EQ(d1.find("nan"), std::string::npos);
  // Legend (both series and the shading), axes with tick labels, one shaded rectangle.
  const std::string legend = Between(fig, "<g class=\"legend\"", "</g>");
  EXPECT_NE(legend.find(">GLAMR</text>"), std::string::npos);
  EXPECT_NE(legend.find(">estimates</text>"), std::string::npos);
  EXPECT_NE(legend.find(">occluded</text>"), std::string::npos);
  EXPECT_EQ(Count(fig, "<rect class=\"shade\" data-begin=\"1\" data-end=\"3\""), 1u);
  EXPECT_NE(Between(fig, "<g class=\"axis y-axis\"", "</g>").find(">60</text>"), std::string::npos);
  EXPECT_NE(Between(fig, "<g class=\"axis x-axis\"", "</g>").find(">5</text>"), std::string::npos);
  EXPECT_NE(fig.find(">G-MPJPE (mm)</text>"), std::string::npos);
  EXPECT_NE(fig.find(">frame</text>"), std::string::npos);
}

TEST(HtmlReport, PlotWithoutDataStillRenders) {
  HtmlReport r = SampleReport();
  r.sections[0].plots[0].series = {{"all missing", {kNaN, kNaN}}};
  r.sections[0].plots[0].shaded.clear();
  const std::string html = RenderHtmlReport(r);
  EXPECT_NE(html.find(">no data</text>"), std::string::npos);
  EXPECT_NE(html.find("data-series=\"0\" d=\"\""), std::string::npos);
}

TEST(HtmlReport, VideoHasControlsPosterAndDownloadLink) {
  HtmlReport r = SampleReport();
  r.sections[0].videos.push_back({"second", "videos/seq 1#a.mp4", ""});
  const std::string html = RenderHtmlReport(r);
  EXPECT_NE(html.find("<figure class=\"video\" id=\"video-0\">\n<video controls muted preload=\"metadata\" "
                      "src=\"videos/seq_0000.mp4\" poster=\"videos/seq_0000.png\">"),
            std::string::npos)
      << html;
  EXPECT_NE(html.find("<a class=\"download\" href=\"videos/seq_0000.mp4\" download>"), std::string::npos);
  // Paths are percent-encoded; no poster attribute without a poster.
  const std::string v1 = Between(html, "<figure class=\"video\" id=\"video-1\">", "</figure>");
  EXPECT_NE(v1.find("src=\"videos/seq%201%23a.mp4\">"), std::string::npos) << v1;
  EXPECT_EQ(v1.find("poster="), std::string::npos);
}

TEST(HtmlReport, IsSelfContained) {
  const std::string html = RenderHtmlReport(SampleReport());
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("<meta charset=\"utf-8\">"), std::string::npos);
  EXPECT_NE(html.find("<style>"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("http://"), html.find("http://www.w3.org/2000/svg"));  // only the SVG namespace
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_EQ(html.find("url("), std::string::npos);
}

TEST(HtmlReport, OutputIsDeterministic) {
  const std::string a = RenderHtmlReport(SampleReport());
  const std::string b = RenderHtmlReport(SampleReport());
  EXPECT_EQ(a, b);
  HtmlReport changed = SampleReport();
  changed.sections[0].plots[0].series[0].values[2] = 31;
  EXPECT_NE(RenderHtmlReport(changed), a);
}

TEST(HtmlReport, WriteIsAtomicAndCreatesFolders) {
  namespace fs = std::filesystem;
  const std::string dir = test::TempDir("html-report");
  const std::string path = dir + "/nested/out/report.html";
  WriteHtmlReport(SampleReport(), path);
  ASSERT_TRUE(fs::exists(path));
  EXPECT_EQ(ReadFileText(path), RenderHtmlReport(SampleReport()));
  // Overwriting leaves exactly the one file (no temporary behind).
  WriteHtmlReport(SampleReport(), path);
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir + "/nested/out")) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace glamr::eval

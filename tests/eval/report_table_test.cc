#include "eval/report_table.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "eval/compare.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "tests/test_util.h"

namespace glamr::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

MetricTable Sample() {
  MetricTable t;
  t.title = "Dynamic benchmark";
  t.columns = {{"g_mpjpe", "G-MPJPE", "mm", 1, true},
               {"pa_mpjpe_all", "PA-MPJPE all", "mm", 1, true},
               {"score", "Score, \"x\"", "", 2, false}};
  t.rows = {{"overall", "GLAMR", {806.24, 52.0, 0.5}},
            {"overall", "estimates + linear interp.", {1735.2, kNaN, 0.75}},
            {"seq_01", "GLAMR", {700.0, 40.04, 0.1}},
            {"seq_01", "estimates + last pose", {1318.1, 39.96, 0.2}}};
  return t;
}

TEST(ReportTable, RowsOfKeepsOneSequenceAndTheColumns) {
  const MetricTable t = Sample().RowsOf("seq_01");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[1].method, "estimates + last pose");
  EXPECT_EQ(t.columns.size(), 3u);
  EXPECT_EQ(t.title, "Dynamic benchmark");
  EXPECT_TRUE(Sample().RowsOf("nothing").rows.empty());
}

TEST(ReportTable, MarkdownHasOneTablePerSequenceWithTheBestInBold) {
  const std::string md = TableToMarkdown(Sample());
  EXPECT_NE(md.find("## Dynamic benchmark"), std::string::npos);
  EXPECT_NE(md.find("### overall"), std::string::npos);
  EXPECT_NE(md.find("### seq_01"), std::string::npos);
  EXPECT_LT(md.find("### overall"), md.find("### seq_01"));
  EXPECT_NE(md.find("| Method | G-MPJPE (mm) ↓ | PA-MPJPE all (mm) ↓ | Score, \"x\" ↑ |"), std::string::npos);
  EXPECT_NE(md.find("| GLAMR | **806.2** | **52.0** | 0.50 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| estimates + linear interp. | 1735.2 | - | **0.75** |"), std::string::npos) << md;
  // 40.04 and 39.96 both print as 40.0: a tie at the printed precision, both bold.
  EXPECT_NE(md.find("| GLAMR | **700.0** | **40.0** | 0.10 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| estimates + last pose | 1318.1 | **40.0** | **0.20** |"), std::string::npos) << md;
}

// A column without a better direction: no arrow, nothing bold, kept through JSON, and a change
// of it is never a regression.
TEST(ReportTable, UnrankedColumnsAreNeitherBoldNorRegressions) {
  MetricTable t;
  t.title = "Diagnostics";
  t.columns = {{"err", "error", "mm", 1, true}, {"speed", "speed", "m/s", 2, false, false}};
  t.rows = {{"overall", "A", {10.0, 0.5}}, {"overall", "B", {20.0, 0.9}}};
  const std::string md = TableToMarkdown(t);
  EXPECT_NE(md.find("**10.0**"), std::string::npos) << md;
  EXPECT_EQ(md.find("**0.90**"), std::string::npos) << md;
  EXPECT_EQ(md.find("**0.50**"), std::string::npos) << md;
  EXPECT_NE(md.find("speed (m/s) |"), std::string::npos) << md;  // no arrow after the header
  const MetricTable back = TableFromJson(TableToJson(t));
  EXPECT_TRUE(back.columns[0].ranked);
  EXPECT_FALSE(back.columns[1].ranked);
  MetricTable worse = t;
  worse.rows[0].values = {30.0, 0.1};
  bool err_regressed = false, speed_regressed = false;
  for (const MetricDelta& d : CompareTables(t, worse)) {
    if (d.key == "err" && d.method == "A") err_regressed = d.regression;
    if (d.key == "speed") speed_regressed = speed_regressed || d.regression;
  }
  EXPECT_TRUE(err_regressed);
  EXPECT_FALSE(speed_regressed);
}

TEST(ReportTable, CsvQuotesAndLeavesNaNEmpty) {
  const std::string csv = TableToCsv(Sample());
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "sequence,method,g_mpjpe,pa_mpjpe_all,score");
  EXPECT_NE(csv.find("\noverall,estimates + linear interp.,1735.2,,0.75\n"), std::string::npos) << csv;
  MetricTable t = Sample();
  t.rows[0].method = "GLAMR, \"no traj\"";
  EXPECT_NE(TableToCsv(t).find("\"GLAMR, \"\"no traj\"\"\""), std::string::npos);
}

TEST(ReportTable, JsonRoundTripsIncludingMissingValues) {
  const MetricTable t = Sample();
  const MetricTable back = TableFromJson(TableToJson(t));
  EXPECT_EQ(back.title, t.title);
  ASSERT_EQ(back.columns.size(), 3u);
  EXPECT_EQ(back.columns[2].title, "Score, \"x\"");
  EXPECT_FALSE(back.columns[2].lower_is_better);
  EXPECT_EQ(back.columns[2].decimals, 2);
  ASSERT_EQ(back.rows.size(), 4u);
  for (size_t r = 0; r < t.rows.size(); ++r) {
    EXPECT_EQ(back.rows[r].sequence, t.rows[r].sequence);
    EXPECT_EQ(back.rows[r].method, t.rows[r].method);
    for (size_t c = 0; c < t.columns.size(); ++c) {
      if (std::isnan(t.rows[r].values[c])) EXPECT_TRUE(std::isnan(back.rows[r].values[c]));
      else EXPECT_EQ(back.rows[r].values[c], t.rows[r].values[c]);  // full precision
    }
  }
  EXPECT_EQ(back.ColumnIndex("pa_mpjpe_all"), 1);
  EXPECT_EQ(back.ColumnIndex("nope"), -1);
  ASSERT_NE(back.FindRow("seq_01", "estimates + last pose"), nullptr);
  EXPECT_EQ(back.FindRow("seq_01", "estimates + last pose")->values[0], 1318.1);
  EXPECT_EQ(back.FindRow("seq_02", "GLAMR"), nullptr);
}

TEST(ReportTable, NotesAppearInMarkdownAndRoundTripThroughJson) {
  MetricTable t = Sample();
  t.notes = {"FID n/a: 4 segments (predicted 4, true 4), at least 10 are needed", "a | b"};
  const std::string md = TableToMarkdown(t);
  EXPECT_LT(md.find("FID n/a: 4 segments"), md.find("### overall")) << md;
  EXPECT_NE(md.find("a \\| b"), std::string::npos) << md;
  const MetricTable back = TableFromJson(TableToJson(t));
  EXPECT_EQ(back.notes, t.notes);
  EXPECT_TRUE(TableFromJson(TableToJson(Sample())).notes.empty());  // optional
  EXPECT_EQ(TableToJson(Sample()).find("notes"), std::string::npos);
  EXPECT_NE(test::ErrorOf([] { TableFromJson(R"({"title": "t", "columns": [], "rows": [], "notes": [3]})", "n.json"); })
                .find("n.json: field notes[0] must be a string"),
            std::string::npos);
}

TEST(ReportTable, BadInputNamesTheField) {
  try {
    TableFromJson(R"({"title": "t", "columns": [{"key": "a", "title": "A", "unit": "mm", "decimals": 1,
                      "lower_is_better": true}], "rows": [{"sequence": "s", "method": "m", "values": {"a": "x"}}]})",
                  "old/table.json");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("old/table.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("rows[0].values.a"), std::string::npos) << e.what();
  }
  EXPECT_THROW(TableFromJson("{", "x.json"), Error);
  EXPECT_THROW(TableFromJson(R"({"title": "t", "rows": []})", "x.json"), Error);
  MetricTable t = Sample();
  t.rows[1].values.pop_back();
  EXPECT_THROW(TableToMarkdown(t), Error);
  t = Sample();
  t.rows.push_back(t.rows[0]);
  EXPECT_THROW(TableToCsv(t), Error);
}

TEST(ReportTable, WriteTableWritesAllThreeFiles) {
  const std::string dir = test::TempDir("report-table");
  const std::string stem = dir + "/sub/table1";
  WriteTable(Sample(), stem);
  EXPECT_EQ(ReadFileText(stem + ".md"), TableToMarkdown(Sample()));
  EXPECT_EQ(ReadFileText(stem + ".csv"), TableToCsv(Sample()));
  EXPECT_EQ(ReadTableJson(stem + ".json").rows[2].values[1], 40.04);
  // Nothing but the three outputs is left behind (no temporary files).
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir + "/sub")) files += e.is_regular_file();
  EXPECT_EQ(files, 3);
  // An invalid table writes nothing.
  MetricTable bad = Sample();
  bad.columns.push_back(bad.columns[0]);
  for (auto& r : bad.rows) r.values.push_back(1.0);
  EXPECT_THROW(WriteTable(bad, dir + "/bad"), Error);
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad.md"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace glamr::eval

// The SfM baselines end to end: `glamr synth` renders a short orbit with instance masks,
// `glamr eval --baselines sfm-linear` runs COLMAP on it and reports the recovered camera path
// against the truth (eval/sfm.h); a second eval reads the cache.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/test_util.h"

namespace glamr {
namespace {
namespace fs = std::filesystem;

TEST(CliSfm, ColmapRecoversAnOrbitCameraPath) {
  const std::string colmap = test::FindProgram("GLAMR_COLMAP", {"colmap"});
  GLAMR_REQUIRE_TOOL(colmap, "colmap");
  const std::string dir = test::TempDir("cli-sfm"), bin = test::GlamrBinary();
  std::ofstream(dir + "/orbit.yaml") << R"(frames: 40
seed: 3
sequences: 1
people:
  - motion: procedural
    start: [0, 0]
    area_radius_m: 1.5
camera:
  type: orbit
  width: 480
  height: 360
  focal_px: 420
  position: [0, -6, 1.6]
  look_at: [0, 0, 0.9]
  orbit_deg_s: 24
crop:
  enabled: false
ground: checker
output:
  masks: true
  video: false
)";
  std::string log;
  ASSERT_EQ(test::RunCommand(bin + " synth " + dir + "/orbit.yaml --out " + dir + "/bench --quiet", &log), 0) << log;
  ASSERT_TRUE(fs::exists(dir + "/bench/seq_0000/masks/000039.png"));
  // COLMAP's models differ from run to run (docs/evaluation.md: beside other tests about one run
  // in four or six turns the wrong way with every check passed), so up to three runs, each with
  // its own cache, must recover the orbit once; the assertions below read the last run.
  std::string eval;
  nlohmann::json j, r;
  for (int attempt = 0; attempt < 3; ++attempt) {
    const std::string tag = std::to_string(attempt);
    eval = bin + " eval --gt " + dir + "/bench --baselines sfm-linear --quiet --colmap " + test::ShellQuote(colmap) +
           " --sfm-cache " + dir + "/sfm" + tag + " --out " + dir + "/eval";
    ASSERT_EQ(test::RunCommand(eval, &log), 0) << log;
    j = nlohmann::json::parse(std::ifstream(dir + "/eval/sfm.json"));
    ASSERT_EQ(j.size(), 1u);
    r = j[0];
    const nlohmann::json& c = r["camera_errors"]["SfM (COLMAP)"];
    if (r["ok"].get<bool>() && c["rot_median_deg"].get<double>() < 0.5 && c["centre_median_m"].get<double>() < 0.05 &&
        std::abs(c["scale"].get<double>() - 1.0) < 0.2)
      break;
    std::printf("COLMAP run %d did not recover the orbit: %s\n", attempt + 1, r.dump().c_str());
  }
  ASSERT_TRUE(r["ok"].get<bool>()) << r.dump(1);
  EXPECT_GE(r["registered_fraction"].get<double>(), 0.9) << r.dump(1);
  EXPECT_LT(r["reprojection_error_px"].get<double>(), 2.0);
  const nlohmann::json e = r["camera_errors"]["SfM (COLMAP)"];
  EXPECT_LT(e["rot_median_deg"].get<double>(), 0.5) << r.dump(1);
  EXPECT_LT(e["centre_median_m"].get<double>(), 0.05) << r.dump(1);
  // The orbit turned 32 degrees: the static camera is far off, SfM close.
  EXPECT_GT(r["camera_errors"]["level static camera"]["rot_median_deg"].get<double>(), 5.0);
  // The cameras are in metres: the aligning similarity's scale is near 1.
  EXPECT_NEAR(e["scale"].get<double>(), 1.0, 0.2) << r.dump(1);
  std::stringstream table;
  table << std::ifstream(dir + "/eval/table1.md").rdbuf();
  EXPECT_NE(table.str().find("estimates + linear interp. + SfM cameras"), std::string::npos);
  // A second eval reads the cache instead of running COLMAP.
  ASSERT_EQ(test::RunCommand(eval, &log), 0) << log;
  j = nlohmann::json::parse(std::ifstream(dir + "/eval/sfm.json"));
  EXPECT_TRUE(j[0]["cached"].get<bool>());
  EXPECT_EQ(j[0]["camera_errors"]["SfM (COLMAP)"], e);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace glamr

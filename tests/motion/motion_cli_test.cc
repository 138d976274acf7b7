// `glamr motion import`, `stats`, `preview` end to end on a few real files.
#include <gtest/gtest.h>

#include <filesystem>

#include "src/core/fs.h"
#include "src/motion/library.h"
#include "tests/test_util.h"

namespace glamr {
namespace {
namespace fs = std::filesystem;

TEST(MotionCli, ImportStatsPreview) {
  std::string bvh, bandai;
  GLAMR_REQUIRE_SHARED("mocap/cmu/bvh/07/07_12.bvh", bvh);
  GLAMR_REQUIRE_SHARED("mocap/bandai/dataset-2/dataset-2_walk_normal_001.bvh.gz", bandai);
  const std::string dir = test::TempDir("motion-cli");
  fs::create_directories(dir + "/src/cmu/bvh/07");
  fs::create_directories(dir + "/src/bandai");
  fs::create_symlink(bvh, dir + "/src/cmu/bvh/07/07_12.bvh");
  fs::create_symlink(bandai, dir + "/src/bandai/walk.bvh.gz");
  std::string out;
  ASSERT_EQ(test::RunCommand(test::GlamrBinary() + " motion import " + dir + "/src --out " + dir + "/lib --seed 4", &out), 0) << out;
  EXPECT_NE(out.find("cmu/bvh"), std::string::npos) << out;
  EXPECT_NE(out.find("total: 2 clips (0 failed)"), std::string::npos) << out;
  const std::vector<LibraryEntry> idx = ReadLibraryIndex(dir + "/lib");
  ASSERT_EQ(idx.size(), 2u);
  EXPECT_EQ(idx[0].licence, "CC-BY-NC-4.0");
  EXPECT_EQ(idx[1].licence, "CMU");
  EXPECT_EQ(idx[1].skeleton, "cmu-mb-bvh");
  EXPECT_TRUE(fs::exists(dir + "/lib/quality.tsv"));
  ASSERT_EQ(test::RunCommand(test::GlamrBinary() + " motion stats " + dir + "/lib", &out), 0) << out;
  EXPECT_NE(out.find("CC-BY-NC-4.0"), std::string::npos) << out;
  EXPECT_NE(out.find("total"), std::string::npos) << out;
  ASSERT_EQ(test::RunCommand(test::GlamrBinary() + " motion preview " + bvh + " --out " + dir + "/strip.png --frames 4", &out), 0) << out;
  const std::vector<uint8_t> png = ReadFileBytes(dir + "/strip.png");
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png[1], 'P');
  // A malformed file fails loudly: exit 1, named in the output, the rest still imported.
  AtomicWriteFile(dir + "/src/bad.bvh", std::string("HIERARCHY\nROOT A\n{\n  OFFSET 0 0 zero\n"));
  EXPECT_EQ(test::RunCommand(test::GlamrBinary() + " motion import " + dir + "/src --out " + dir + "/lib2", &out), 1) << out;
  EXPECT_NE(out.find("bad.bvh:4: 'zero' is not a number"), std::string::npos) << out;
  EXPECT_EQ(ReadLibraryIndex(dir + "/lib2").size(), 2u);
}

// A deliberately wrong mapping (spine1 on the left hip's joint: two SMPL joints on one source
// joint) is imported but flagged, on stdout and in quality.tsv; the built-in mapping is not.
TEST(MotionCli, ImportFlagsAWrongMapping) {
  std::string bvh;
  GLAMR_REQUIRE_SHARED("mocap/cmu/bvh/07/07_12.bvh", bvh);
  const std::string dir = test::TempDir("motion-cli-flag");
  AtomicWriteFile(dir + "/wrong.yaml", std::string(R"(skeleton: wrong-rig
up_axis: y
drop_first_frame: true
joints:
  L_hip: LeftUpLeg
  R_hip: RightUpLeg
  spine1: LeftUpLeg
  L_knee: LeftLeg
  R_knee: RightLeg
  spine2: {joint: Spine, toward: Spine1, t: 0.5}
  L_ankle: LeftFoot
  R_ankle: RightFoot
  spine3: Spine1
  L_foot: LeftToeBase
  R_foot: RightToeBase
  neck: Neck1
  head: Head
  L_shoulder: LeftArm
  R_shoulder: RightArm
  L_elbow: LeftForeArm
  R_elbow: RightForeArm
  L_wrist: LeftHand
  R_wrist: RightHand
)"));
  std::string out;
  ASSERT_EQ(test::RunCommand(test::GlamrBinary() + " motion import " + bvh + " --out " + dir + "/good", &out), 0) << out;
  EXPECT_NE(out.find("total: 1 clips (0 failed), 0 flagged"), std::string::npos) << out;
  ASSERT_EQ(test::RunCommand(test::GlamrBinary() + " motion import " + bvh + " --mapping " + dir + "/wrong.yaml --out " + dir + "/bad", &out), 0)
      << out;
  EXPECT_NE(out.find("total: 1 clips (0 failed), 1 flagged"), std::string::npos) << out;
  EXPECT_NE(out.find("FLAGGED 07_12: worst-bone p95"), std::string::npos) << out;
  const std::string tsv = ReadFileText(dir + "/bad/quality.tsv");
  EXPECT_NE(tsv.find("\tworst_bone_p95_deg\t"), std::string::npos) << tsv;
  EXPECT_NE(tsv.find("worst-bone p95"), std::string::npos) << tsv;
}

}  // namespace
}  // namespace glamr

#include "src/motion/bvh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/rotation.h"
#include "tests/motion/tiny_bvh.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

const char* const kTiny = test::kTinyBvh;

std::string ErrorOf(const std::string& text) {
  try {
    ParseBvh(text, "t.bvh");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Bvh, ParsesHierarchyChannelsAndFrames) {
  const SourceMotion m = ParseBvh(kTiny, "t.bvh");
  ASSERT_EQ(m.num_joints(), 3);
  EXPECT_EQ(m.joints[2].name, "Leg_end");
  EXPECT_TRUE(m.joints[2].end_site);
  EXPECT_EQ(m.fps, 120);
  ASSERT_EQ(m.num_frames(), 2);
  const Eigen::MatrixXd w = SourceWorldPositions(m);
  EXPECT_TRUE((w.block<1, 3>(0, 0).isApprox(Eigen::RowVector3d(1, 2, 3))));
  EXPECT_TRUE((w.block<1, 3>(0, 6).isApprox(Eigen::RowVector3d(1, -13, 3))));
  // Frame 1: root rotated 90 deg about y (its first rotation channel), leg 90 deg about x.
  // Leg end in the root frame: Rx(90) (0,-5,0) = (0,0,-5), plus (0,-10,0); then Ry(90).
  const Eigen::Vector3d local(0, -10, -5);
  const Eigen::Vector3d expect = rot::AxisAngleToMatrix<double>(Vec3(0, M_PI / 2, 0)) * local + Eigen::Vector3d(0, 90, 0);
  EXPECT_TRUE((w.block<1, 3>(1, 6).transpose().isApprox(expect, 1e-9))) << w.row(1);
}

TEST(Bvh, ChannelOrderMatters) {
  // Rotations compose in the listed order: the same angles about x and z listed X Z or Z X
  // give different leg directions.
  std::string two = std::string(kTiny);
  two.replace(two.find("0 90 0 90 0 0 90 0 0"), 20, "0 0 0 0 0 0 90 90 0");
  std::string two_zx = two;
  two_zx.replace(two_zx.find("Xrotation Zrotation Yrotation"), 29, "Zrotation Xrotation Yrotation");
  const Eigen::MatrixXd p = SourceWorldPositions(ParseBvh(two, "p")), q = SourceWorldPositions(ParseBvh(two_zx, "q"));
  EXPECT_GT((p.block<1, 3>(1, 6) - q.block<1, 3>(1, 6)).norm(), 1.0);
}

TEST(Bvh, MalformedInputsNameFileAndLine) {
  std::string t = kTiny;
  // Fewer or more complete frames than declared: read with a warning (validate_motion_test.cc).
  EXPECT_EQ(ErrorOf(t.substr(0, t.rfind("0 90 0 90"))), "");
  std::string bad = t;
  bad.replace(bad.find("0 90 0 90"), 4, "0 x9");
  const std::string e1 = ErrorOf(bad);
  EXPECT_NE(e1.find("t.bvh:20: 'x9' is not a number"), std::string::npos) << e1;
  std::string fewer = t;
  fewer.replace(fewer.find("1 2 3 0 0 0 0 0 0"), 17, "1 2 3 0 0 0 0 0");
  EXPECT_NE(ErrorOf(fewer).find("t.bvh:19: frame 0 has 8 values, expected 9"), std::string::npos) << ErrorOf(fewer);
  std::string chans = t;
  chans.replace(chans.find("CHANNELS 3"), 10, "CHANNELS 4");
  EXPECT_NE(ErrorOf(chans).find("t.bvh:9: joint 'Leg' has 4 channels"), std::string::npos) << ErrorOf(chans);
  std::string unknown = t;
  unknown.replace(unknown.find("Zrotation Yrotation\n"), 9, "Wrotation");
  EXPECT_NE(ErrorOf(unknown).find("unknown channel 'Wrotation'"), std::string::npos) << ErrorOf(unknown);
  EXPECT_NE(ErrorOf("HIERARCHY\nROOT A\n{\n OFFSET 0 0\n").find("t.bvh:5"), std::string::npos) << ErrorOf("HIERARCHY\nROOT A\n{\n OFFSET 0 0\n");
  EXPECT_NE(ErrorOf(t + "1 2 3 4 5 6 7 8 9 10\n").find("t.bvh:21: frame 2 has more than 9 values"), std::string::npos)
      << ErrorOf(t + "1 2 3 4 5 6 7 8 9 10\n");
}

TEST(Bvh, GzippedEqualsPlain) {
  const std::string dir = test::TempDir("bvh");
  AtomicWriteFile(dir + "/a.bvh", std::string(kTiny));
  if (test::RunCommand("gzip -c " + dir + "/a.bvh > " + dir + "/a.bvh.gz", nullptr) != 0) GTEST_SKIP() << "no gzip command";
  ASSERT_NE(ReadFileBytes(dir + "/a.bvh.gz"), ReadFileBytes(dir + "/a.bvh"));
  const SourceMotion a = ReadBvh(dir + "/a.bvh"), b = ReadBvh(dir + "/a.bvh.gz");
  EXPECT_EQ(a.local_quat, b.local_quat);
  EXPECT_EQ(a.local_trans, b.local_trans);
}

}  // namespace
}  // namespace glamr

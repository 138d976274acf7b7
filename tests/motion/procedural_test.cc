#include "src/motion/procedural.h"

#include <gtest/gtest.h>

#include <cmath>

#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/rotation.h"
#include "src/motion/clip_io.h"
#include "src/motion/foot_ground.h"
#include "src/core/fs.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

TEST(Procedural, DeterministicBySeed) {
  ProceduralMotionOptions o;
  o.seed = 11;
  o.duration_s = 4;
  o.gait = "mixed";
  const MotionClip a = ProceduralMotion(o), b = ProceduralMotion(o);
  EXPECT_EQ(a.trans, b.trans);
  EXPECT_EQ(a.pose_body, b.pose_body);
  const std::string dir = test::TempDir("proc");
  WriteClipNpz(a, dir + "/a.npz");
  WriteClipNpz(b, dir + "/b.npz");
  EXPECT_EQ(ReadFileBytes(dir + "/a.npz"), ReadFileBytes(dir + "/b.npz"));
  o.seed = 12;
  EXPECT_FALSE(ProceduralMotion(o).trans.isApprox(a.trans));
}

TEST(Procedural, WalksOnTheGroundUprightAndTurns) {
  ProceduralMotionOptions o;
  o.seed = 5;
  o.duration_s = 20;
  o.straight_probability = 0;  // every segment turns
  const MotionClip c = ProceduralMotion(o);
  EXPECT_EQ(c.num_frames(), 600);
  EXPECT_EQ(c.fps, 30);
  EXPECT_EQ(c.licence, "CC0");
  EXPECT_EQ(c.source, "procedural");
  const FootGround feet(DefaultBodyModel());
  const Eigen::VectorXd z = feet.LowestZ(c);
  EXPECT_LT(z.cwiseAbs().maxCoeff(), 1e-9);  // walking: a foot is always on the ground
  // Walking speed 0.8..1.8 m/s, pelvis at about standing height.
  const double dist = [&] {
    double d = 0;
    for (int t = 1; t < c.num_frames(); ++t) d += (c.trans.row(t).head(2) - c.trans.row(t - 1).head(2)).norm();
    return d;
  }();
  EXPECT_GT(dist / c.duration_s(), 0.8);
  EXPECT_LT(dist / c.duration_s(), 1.8);
  EXPECT_GT(c.trans.col(2).minCoeff(), 0.8);
  EXPECT_LT(c.trans.col(2).maxCoeff(), 1.0);
  // Upright: the model's y axis stays within 15 degrees of world z; heading changes.
  double turned = 0;
  for (int t = 0; t < c.num_frames(); ++t) {
    const Mat3 R = rot::AxisAngleToMatrix<double>(c.root_orient.row(t).transpose());
    EXPECT_GT(R.col(1).z(), std::cos(15 * M_PI / 180));
    if (t > 0) {
      const Mat3 P = rot::AxisAngleToMatrix<double>(c.root_orient.row(t - 1).transpose());
      turned += std::abs(rot::WrapAngle(std::atan2(R(1, 2), R(0, 2)) - std::atan2(P(1, 2), P(0, 2))));
    }
  }
  EXPECT_GT(turned, 1.0);
  // Frame 0 facing +x: the model's forward (+z) is world +x to within the pelvis yaw.
  const Mat3 R0 = rot::AxisAngleToMatrix<double>(c.root_orient.row(0).transpose());
  EXPECT_GT(R0.col(2).x(), std::cos(10 * M_PI / 180));
}

TEST(Procedural, JogIsFasterWithFlight) {
  ProceduralMotionOptions o;
  o.seed = 2;
  o.duration_s = 6;
  o.gait = "jog";
  const MotionClip c = ProceduralMotion(o);
  double dist = 0;
  for (int t = 1; t < c.num_frames(); ++t) dist += (c.trans.row(t).head(2) - c.trans.row(t - 1).head(2)).norm();
  EXPECT_GT(dist / c.duration_s(), 1.8);
  const FootGround feet(DefaultBodyModel());
  const Eigen::VectorXd z = feet.LowestZ(c);
  EXPECT_GT(z.maxCoeff(), 0.02);   // both feet leave the ground
  EXPECT_GT(z.minCoeff(), -1e-9);  // never below it
  o.gait = "swim";
  EXPECT_THROW(ProceduralMotion(o), Error);
}

}  // namespace
}  // namespace glamr

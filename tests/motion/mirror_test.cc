#include "src/motion/mirror.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "src/body/body_model.h"
#include "src/body/default_body.h"
#include "src/core/error.h"

namespace glamr {
namespace {

// A clip with random rotations everywhere (not a plausible motion, so nothing cancels).
MotionClip RandomClip(int T, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 0.6);
  MotionClip c;
  c.name = "random";
  c.trans.resize(T, 3);
  c.root_orient.resize(T, 3);
  c.pose_body.resize(T, 69);
  for (int t = 0; t < T; ++t) {
    for (int k = 0; k < 3; ++k) c.trans(t, k) = 2 * n(rng), c.root_orient(t, k) = 2 * n(rng);
    for (int k = 0; k < 69; ++k) c.pose_body(t, k) = n(rng);
  }
  c.betas = Eigen::VectorXd::Zero(10);
  return c;
}

// Forward kinematics of the mirrored clip puts joint MirrorJoint(j) where the world reflection
// y -> -y puts joint j of the original, on a left-right symmetric skeleton.
TEST(Mirror, ClipIsTheWorldReflectionOfTheJoints) {
  JointMat rest = RestJoints(DefaultBodyModel(), Eigen::VectorXd::Zero(10));
  const Eigen::RowVector3d sagittal(-1, 1, 1);
  JointMat sym;
  for (int j = 0; j < kNumJoints; ++j)
    sym.row(j) = 0.5 * (rest.row(j) + rest.row(MirrorJoint(j)).cwiseProduct(sagittal));
  sym.row(0).setZero();  // default body: rest pelvis at the origin, so trans is the pelvis position
  // The default body is left-right symmetric about its x = 0 plane to within 1 cm, so `sym` is
  // that body (and x, not another axis, is its left-right axis).
  EXPECT_LT((sym - rest).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_GT(std::abs(rest(1, 0)), 0.03);  // the hips are apart along x
  const MotionClip clip = RandomClip(12, 3);
  const MotionClip m = MirrorClip(clip);
  EXPECT_EQ(m.name, "random#mirror");
  const Eigen::RowVector3d world(1, -1, 1);
  for (int t = 0; t < clip.num_frames(); ++t) {
    JointMat pa, pb;
    pa.row(0) = clip.root_orient.row(t);
    pb.row(0) = m.root_orient.row(t);
    for (int j = 1; j < kNumJoints; ++j) {
      pa.row(j) = clip.pose_body.block<1, 3>(t, 3 * (j - 1));
      pb.row(j) = m.pose_body.block<1, 3>(t, 3 * (j - 1));
    }
    const JointMat a = ForwardKinematics(sym, kSmplParents, pa, clip.trans.row(t).transpose());
    const JointMat b = ForwardKinematics(sym, kSmplParents, pb, m.trans.row(t).transpose());
    for (int j = 0; j < kNumJoints; ++j)
      EXPECT_LT((b.row(MirrorJoint(j)) - a.row(j).cwiseProduct(world)).norm(), 1e-9) << "frame " << t << " joint " << j;
  }
}

TEST(Mirror, TwiceIsTheIdentityAndTurnsReverse) {
  MotionClip clip = RandomClip(5, 9);
  const MotionClip twice = MirrorClip(MirrorClip(clip));
  EXPECT_LT((twice.trans - clip.trans).norm(), 1e-12);
  EXPECT_LT((twice.pose_body - clip.pose_body).norm(), 1e-12);
  for (int t = 0; t < clip.num_frames(); ++t) {
    const Eigen::Vector3d a = twice.root_orient.row(t).transpose(), b = clip.root_orient.row(t).transpose();
    EXPECT_LT((Eigen::AngleAxisd(a.norm(), a.normalized()).toRotationMatrix() -
               Eigen::AngleAxisd(b.norm(), b.normalized()).toRotationMatrix()).norm(), 1e-9);
  }
  // A pure turn about the vertical axis (world z) of +0.7 rad, composed with the base
  // orientation, becomes a turn of -0.7 rad.
  clip.root_orient.setZero();
  clip.root_orient(1, 2) = 0.7;
  const MotionClip m = MirrorClip(clip);
  const Eigen::Vector3d v0 = m.root_orient.row(0).transpose(), v1 = m.root_orient.row(1).transpose();
  const Eigen::Matrix3d R0 = Eigen::AngleAxisd(v0.norm(), v0.normalized()).toRotationMatrix();
  const Eigen::Matrix3d R1 = Eigen::AngleAxisd(v1.norm(), v1.normalized()).toRotationMatrix();
  const Eigen::Matrix3d rel = R1 * R0.transpose();
  EXPECT_NEAR(std::atan2(rel(1, 0), rel(0, 0)), -0.7, 1e-9);
}

TEST(Mirror, WrongShapesAreErrors) {
  MotionClip c = RandomClip(4, 1);
  c.pose_body.resize(4, 66);
  EXPECT_THROW(MirrorClip(c), Error);
  EXPECT_THROW(MirrorPoseBody(Eigen::MatrixXd::Zero(3, 72)), Error);
  EXPECT_THROW(MirrorJoint(24), Error);
}

}  // namespace
}  // namespace glamr

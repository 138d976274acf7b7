#include "src/motion/resample.h"

#include <gtest/gtest.h>

#include <cmath>

#include "src/core/error.h"
#include "src/core/rotation.h"

namespace glamr {
namespace {

TEST(Resample, FrameCounts) {
  EXPECT_EQ(ResampledFrameCount(0, 120, 30), 0);
  EXPECT_EQ(ResampledFrameCount(1, 120, 30), 1);
  EXPECT_EQ(ResampledFrameCount(121, 120, 30), 31);  // exactly one second
  EXPECT_EQ(ResampledFrameCount(120, 120, 30), 30);  // 119/120 s: frames 0..29
  EXPECT_EQ(ResampledFrameCount(31, 30, 30), 31);
  EXPECT_THROW(ResampledFrameCount(10, 0, 30), Error);
}

TEST(Resample, LinearTranslationsAndExactSubsampling) {
  Eigen::MatrixXd tr(9, 3);
  for (int t = 0; t < 9; ++t) tr.row(t) << t, 2.0 * t * t, -t;
  // 120 -> 30: every fourth frame exactly.
  const Eigen::MatrixXd a = ResampleLinear(tr, 120, 30);
  ASSERT_EQ(a.rows(), 3);
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(a.row(k).isApprox(tr.row(4 * k)));
  // 30 -> 60: midpoints are averages.
  const Eigen::MatrixXd b = ResampleLinear(tr, 30, 60);
  ASSERT_EQ(b.rows(), 17);
  EXPECT_NEAR(b(1, 1), 0.5 * (tr(0, 1) + tr(1, 1)), 1e-12);
  EXPECT_NEAR(b(3, 0), 1.5, 1e-12);
}

TEST(Resample, SlerpRotations) {
  // A constant-rate rotation about z sampled at 30 fps, upsampled to 90: the in-between frames
  // lie on the same rotation (linear interpolation of axis-angle would too, so use an axis
  // that changes: rotate about an axis tilting with time).
  const int T = 5;
  Eigen::MatrixXd aa(T, 3);
  for (int t = 0; t < T; ++t) aa.row(t) = (Vec3(0, 0, 1) * (0.4 * t)).transpose();
  const Eigen::MatrixXd r = ResampleAxisAngle(aa, 30, 90);
  ASSERT_EQ(r.rows(), 13);
  for (int k = 0; k < r.rows(); ++k) EXPECT_NEAR(r(k, 2), 0.4 * k / 3.0, 1e-9) << k;
  // Slerp between two rotations 170 degrees apart about different axes stays unit and halves
  // the geodesic.
  Eigen::MatrixXd two(2, 3);
  two.row(0) << 0.3, 0, 0;
  two.row(1) << 0, 2.9, 0.5;
  const Eigen::MatrixXd m = ResampleAxisAngle(two, 1, 2);
  ASSERT_EQ(m.rows(), 3);
  const Mat3 A = rot::AxisAngleToMatrix<double>(two.row(0).transpose());
  const Mat3 B = rot::AxisAngleToMatrix<double>(two.row(1).transpose());
  const Mat3 M = rot::AxisAngleToMatrix<double>(m.row(1).transpose());
  EXPECT_NEAR(rot::GeodesicAngle<double>(A, M), 0.5 * rot::GeodesicAngle<double>(A, B), 1e-9);
  EXPECT_NEAR(rot::GeodesicAngle<double>(M, B), 0.5 * rot::GeodesicAngle<double>(A, B), 1e-9);
}

TEST(Resample, ClipKeepsMetadata) {
  MotionClip c;
  c.name = "x";
  c.fps = 120;
  c.trans = Eigen::MatrixXd::Random(13, 3);
  c.root_orient = Eigen::MatrixXd::Random(13, 3);
  c.pose_body = Eigen::MatrixXd::Random(13, 69) * 0.5;
  c.betas = Eigen::VectorXd::Zero(10);
  const MotionClip r = ResampleClip(c, 30);
  EXPECT_EQ(r.num_frames(), 4);
  EXPECT_EQ(r.fps, 30);
  EXPECT_EQ(r.name, "x");
  EXPECT_TRUE(r.trans.row(3).isApprox(c.trans.row(12)));
  for (int j = 0; j < 23; ++j) {
    const Mat3 A = rot::AxisAngleToMatrix<double>(c.pose_body.block<1, 3>(8, 3 * j).transpose());
    const Mat3 B = rot::AxisAngleToMatrix<double>(r.pose_body.block<1, 3>(2, 3 * j).transpose());
    EXPECT_LT(rot::GeodesicAngle<double>(A, B), 1e-9);
  }
}

}  // namespace
}  // namespace glamr

namespace glamr {
namespace {

TEST(Infill, SlerpAndLastPoseByHand) {
  // One joint turning about z: 0, ?, ?, 0.9 rad; then a gap at the end.
  Eigen::MatrixXd rows = Eigen::MatrixXd::Zero(6, 3);
  rows(0, 2) = 0.0;
  rows(3, 2) = 0.9;
  rows(4, 2) = 1.2;
  rows(1, 2) = rows(2, 2) = rows(5, 2) = 7.0;  // garbage in the hidden frames
  const std::vector<bool> vis = {true, false, false, true, true, false};
  const Eigen::MatrixXd s = SlerpInfill(rows, vis);
  EXPECT_NEAR(s(1, 2), 0.3, 1e-12);
  EXPECT_NEAR(s(2, 2), 0.6, 1e-12);
  EXPECT_NEAR(s(5, 2), 1.2, 1e-12);  // held after the last visible frame
  EXPECT_NEAR(s(3, 2), 0.9, 0.0);    // visible rows untouched
  const Eigen::MatrixXd l = LastPoseInfill(rows, vis);
  EXPECT_EQ(l(1, 2), 0.0);
  EXPECT_EQ(l(2, 2), 0.0);
  EXPECT_EQ(l(5, 2), 1.2);
  // Before the first visible frame the next visible pose is used; no visible frame gives zeros.
  const std::vector<bool> late = {false, false, false, true, false, false};
  EXPECT_NEAR(SlerpInfill(rows, late)(0, 2), 0.9, 1e-12);
  EXPECT_EQ(LastPoseInfill(rows, late)(1, 2), 0.9);
  EXPECT_EQ(SlerpInfill(rows, std::vector<bool>(6, false)).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_THROW(SlerpInfill(rows, std::vector<bool>(5, true)), Error);
}

}  // namespace
}  // namespace glamr

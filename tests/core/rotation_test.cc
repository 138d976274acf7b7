#include "src/core/rotation.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

namespace glamr {
namespace {

using rot::AxisAngleToMatrix;
using rot::AxisAngleToQuat;
using rot::MatrixToAxisAngle;
using rot::MatrixToQuat;
using rot::QuatToAxisAngle;
using rot::QuatToMatrix;

// Random rotation axis-angles: uniform axis, angle in [0, pi], plus the edge cases.
std::vector<Vec3> TestRotations(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(0, M_PI);
  std::vector<Vec3> out;
  for (int i = 0; i < n; ++i) {
    Vec3 axis(g(rng), g(rng), g(rng));
    out.push_back(axis.normalized() * u(rng));
  }
  for (double a : {0.0, 1e-12, 1e-9, 1e-6, 1e-3, M_PI - 1e-3, M_PI - 1e-6, M_PI - 1e-9, M_PI}) {
    out.push_back(Vec3(1, 0, 0) * a);
    out.push_back(Vec3(0, 0, 1) * a);
    out.push_back(Vec3(1, -2, 3).normalized() * a);
  }
  return out;
}

double MatDiff(const Mat3& a, const Mat3& b) { return (a - b).cwiseAbs().maxCoeff(); }

TEST(Rotation, MatrixIsOrthonormal) {
  for (const Vec3& aa : TestRotations(2000, 1)) {
    const Mat3 R = AxisAngleToMatrix(aa);
    EXPECT_LT(MatDiff(R.transpose() * R, Mat3::Identity()), 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    // R rotates the axis onto itself and has the right angle.
    if (aa.norm() > 1e-6) {
      EXPECT_LT((R * aa - aa).norm(), 1e-12);
      EXPECT_NEAR(std::acos(std::clamp((R.trace() - 1) / 2, -1.0, 1.0)), aa.norm(), 1e-6);
    }
  }
}

TEST(Rotation, RoundTripsInDouble) {
  for (const Vec3& aa : TestRotations(5000, 2)) {
    const Mat3 R = AxisAngleToMatrix(aa);
    const Quat q = AxisAngleToQuat(aa);
    // Every path back to a matrix agrees within 1e-9.
    EXPECT_LT(MatDiff(QuatToMatrix(q), R), 1e-9);
    EXPECT_LT(MatDiff(AxisAngleToMatrix(MatrixToAxisAngle(R)), R), 1e-9) << aa.transpose();
    EXPECT_LT(MatDiff(QuatToMatrix(MatrixToQuat(R)), R), 1e-9);
    EXPECT_LT(MatDiff(AxisAngleToMatrix(QuatToAxisAngle(q)), R), 1e-9);
    EXPECT_LT(MatDiff(rot::SixDToMatrix(rot::MatrixTo6D(R)), R), 1e-9);
    // Axis-angle itself comes back exactly where the angle is below pi (unique there).
    if (aa.norm() < M_PI - 1e-6) {
      EXPECT_LT((MatrixToAxisAngle(R) - aa).norm(), 1e-9) << aa.transpose();
      EXPECT_LT((QuatToAxisAngle(q) - aa).norm(), 1e-9);
    }
    EXPECT_LE(MatrixToAxisAngle(R).norm(), M_PI + 1e-12);
  }
}

TEST(Rotation, FloatRoundTrips) {
  for (const Vec3& aa : TestRotations(2000, 3)) {
    const Eigen::Vector3f af = aa.cast<float>();
    const Eigen::Matrix3f R = AxisAngleToMatrix<float>(af);
    EXPECT_LT((AxisAngleToMatrix<float>(MatrixToAxisAngle<float>(R)) - R).cwiseAbs().maxCoeff(), 2e-5f);
    EXPECT_LT((QuatToMatrix<float>(MatrixToQuat<float>(R)) - R).cwiseAbs().maxCoeff(), 2e-5f);
  }
}

TEST(Rotation, NonNormalisedQuaternionsAreNormalised) {
  const Quat q = AxisAngleToQuat(Vec3(0.3, -0.2, 0.9));
  for (double s : {1e-3, 0.5, 3.0, 1e4}) {
    EXPECT_LT(MatDiff(QuatToMatrix<double>(s * q), QuatToMatrix<double>(q)), 1e-12);
    EXPECT_LT((QuatToAxisAngle<double>(s * q) - Vec3(0.3, -0.2, 0.9)).norm(), 1e-12);
    EXPECT_LT((QuatToAxisAngle<double>(-s * q) - Vec3(0.3, -0.2, 0.9)).norm(), 1e-12);  // q and -q agree
  }
}

TEST(Rotation, NearlyOrthonormalMatrixIsProjected) {
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0, 1e-3);
  for (const Vec3& aa : TestRotations(200, 5)) {
    const Mat3 R = AxisAngleToMatrix(aa);
    Mat3 noisy = R;
    for (int i = 0; i < 9; ++i) noisy.data()[i] += g(rng);
    const Mat3 P = rot::ProjectToRotation(noisy);
    EXPECT_LT(MatDiff(P.transpose() * P, Mat3::Identity()), 1e-12);
    EXPECT_NEAR(P.determinant(), 1.0, 1e-12);
    EXPECT_LT(rot::GeodesicAngle(P, R), 1e-2);
  }
}

TEST(Rotation, SixDIsGramSchmidt) {
  Vec6 d;
  d << 2, 0, 0, 1, 3, 0;  // columns not unit, not orthogonal
  const Mat3 R = rot::SixDToMatrix(d);
  EXPECT_LT(MatDiff(R, Mat3::Identity()), 1e-12);
}

TEST(Rotation, QuatMulComposesLikeMatrices) {
  const auto rs = TestRotations(500, 6);
  for (size_t i = 0; i + 1 < rs.size(); ++i) {
    const Quat a = AxisAngleToQuat(rs[i]), b = AxisAngleToQuat(rs[i + 1]);
    EXPECT_LT(MatDiff(QuatToMatrix(rot::QuatMul(a, b)), AxisAngleToMatrix(rs[i]) * AxisAngleToMatrix(rs[i + 1])), 1e-12);
    const Vec3 v(0.3, -1.2, 2.0);
    EXPECT_LT((rot::QuatRotate(a, v) - AxisAngleToMatrix(rs[i]) * v).norm(), 1e-12);
  }
}

TEST(Rotation, SlerpEndpointsAndMidpoint) {
  const Quat a = AxisAngleToQuat(Vec3(0, 0, 0.2));
  const Quat b = AxisAngleToQuat(Vec3(0, 0, 1.4));
  EXPECT_LT(rot::GeodesicAngle(rot::Slerp(a, b, 0.0), a), 1e-12);
  EXPECT_LT(rot::GeodesicAngle(rot::Slerp(a, b, 1.0), b), 1e-7);
  EXPECT_LT(rot::GeodesicAngle(rot::Slerp(a, b, 0.25), AxisAngleToQuat(Vec3(0, 0, 0.5))), 1e-12);
  // Shorter arc: -b is the same rotation.
  EXPECT_LT(rot::GeodesicAngle(rot::Slerp<double>(a, -b, 0.5), AxisAngleToQuat(Vec3(0, 0, 0.8))), 1e-12);
  // Constant angular speed for a general pair.
  const Quat c = AxisAngleToQuat(Vec3(1.0, 0.5, -2.0));
  const double total = rot::GeodesicAngle(a, c);
  for (double u : {0.1, 0.3, 0.7}) EXPECT_NEAR(rot::GeodesicAngle(a, rot::Slerp(a, c, u)), u * total, 1e-9);
}

TEST(Rotation, GeodesicAngle) {
  EXPECT_NEAR(rot::GeodesicAngle(Mat3(Mat3::Identity()), AxisAngleToMatrix(Vec3(0, 0.7, 0))), 0.7, 1e-12);
  EXPECT_NEAR(rot::GeodesicAngle(AxisAngleToQuat(Vec3(0, 0, 0)), AxisAngleToQuat(Vec3(M_PI, 0, 0))), M_PI, 1e-9);
  EXPECT_NEAR(rot::GeodesicAngle(Mat3(Mat3::Identity()), AxisAngleToMatrix(Vec3(0, 1e-8, 0))), 1e-8, 1e-15);
}

TEST(Rotation, HeadingAndDeheading) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-M_PI + 1e-6, M_PI - 1e-6), t(-1.2, 1.2);
  for (int i = 0; i < 2000; ++i) {
    const double phi = u(rng);
    // A tilt about a horizontal axis followed by a heading rotation about z.
    const Quat tilt = AxisAngleToQuat(Vec3(t(rng), t(rng), 0));
    const Quat q = rot::QuatMul(rot::QuatFromHeading(phi), tilt);
    const Quat rest = rot::RemoveHeading(q);
    EXPECT_NEAR(rot::HeadingAngle(rest), 0.0, 1e-9);
    // Heading then de-headed part recomposes q.
    EXPECT_LT(rot::GeodesicAngle(rot::QuatMul(rot::HeadingQuat(q), rest), q), 1e-9);
    // Pure z rotations: the heading is the angle itself.
    EXPECT_NEAR(rot::WrapAngle(rot::HeadingAngle(rot::QuatFromHeading(phi)) - phi), 0.0, 1e-9);
  }
  EXPECT_NEAR(rot::HeadingAngle(rot::QuatFromHeading(3.0 * M_PI / 2)), -M_PI / 2, 1e-12);
  // Undefined twist (180 degrees about a horizontal axis) is defined as 0.
  EXPECT_EQ(rot::HeadingAngle(AxisAngleToQuat(Vec3(M_PI, 0, 0))), 0.0);
}

TEST(Rotation, WrapAngle) {
  EXPECT_NEAR(rot::WrapAngle(3 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(rot::WrapAngle(-M_PI), M_PI, 1e-12);
  EXPECT_NEAR(rot::WrapAngle(0.5 + 4 * M_PI), 0.5, 1e-12);
  EXPECT_NEAR(rot::WrapAngle(-0.5 - 6 * M_PI), -0.5, 1e-12);
}

}  // namespace
}  // namespace glamr

#include "eval/kinetic.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "src/core/error.h"
#include "src/core/rotation.h"

namespace glamr::eval {
namespace {

// Two joints: the root (joint 0) stays at `root(t)`, joint 1 is at root(t) + rel(t).
template <class Root, class Rel>
std::vector<Eigen::MatrixX3d> TwoJoints(int frames, Root root, Rel rel) {
  std::vector<Eigen::MatrixX3d> seq;
  for (int t = 0; t < frames; ++t) {
    Eigen::MatrixX3d f(2, 3);
    f.row(0) = root(t);
    f.row(1) = root(t) + rel(t);
    seq.push_back(f);
  }
  return seq;
}

TEST(Kinetic, StaticPoseHasZeroFeatures) {
  const auto seq = TwoJoints(10, [](int) { return Eigen::RowVector3d(1, 2, 3); },
                             [](int) { return Eigen::RowVector3d(0.1, 0.2, 0.3); });
  const Eigen::VectorXd f = KineticFeatures(seq);
  ASSERT_EQ(f.size(), 6);
  EXPECT_LT(f.norm(), 1e-12);
}

TEST(Kinetic, ConstantVelocityGivesSquaredSpeedsAndNoAcceleration) {
  // Joint 1 moves at (0.3, 0.4, 0.2) m/s relative to a static root, z-up: horizontal speed^2
  // 0.25, vertical 0.04; the windowed mean of equal displacements is exact.
  const double fps = 30.0;
  const Eigen::RowVector3d v(0.3, 0.4, 0.2);
  const auto seq = TwoJoints(20, [](int) { return Eigen::RowVector3d(0, 0, 0); },
                             [&](int t) { return Eigen::RowVector3d(v * (t / fps)); });
  const Eigen::VectorXd f = KineticFeatures(seq);
  EXPECT_NEAR(f[3], 0.25, 1e-10);
  EXPECT_NEAR(f[4], 0.04, 1e-10);
  EXPECT_NEAR(f[5], 0.0, 1e-9);
  EXPECT_LT(f.head<3>().norm(), 1e-12);  // the root itself, root-relative, never moves

  // y-up (fairmotion's axes): horizontal = x, z; vertical = y.
  KineticOptions yup;
  yup.up_axis = 1;
  const Eigen::VectorXd g = KineticFeatures(seq, yup);
  EXPECT_NEAR(g[3], 0.09 + 0.04, 1e-10);
  EXPECT_NEAR(g[4], 0.16, 1e-10);
}

TEST(Kinetic, RootRelativeRemovesTheBodyTranslation) {
  const auto seq = TwoJoints(15, [](int t) { return Eigen::RowVector3d(0.05 * t, 0, 0.01 * t * t); },
                             [](int) { return Eigen::RowVector3d(0, 0.2, 0.5); });
  EXPECT_LT(KineticFeatures(seq).norm(), 1e-10);
  KineticOptions world;
  world.root_relative = false;
  const Eigen::VectorXd f = KineticFeatures(seq, world);
  EXPECT_GT(f[0], 1.0);  // 1.5 m/s horizontally: 2.25 m^2/s^2
  EXPECT_NEAR(f[0], 2.25, 1e-9);
}

TEST(Kinetic, UniformAccelerationIsExact) {
  // rel(t) = a s^2 / 2 with s = t / fps: every window sees the acceleration a exactly.
  const double fps = 30.0;
  const Eigen::RowVector3d a(1.0, -2.0, 2.0);  // |a| = 3 m/s^2
  const auto seq = TwoJoints(25, [](int) { return Eigen::RowVector3d(0, 0, 0); }, [&](int t) {
    const double s = t / fps;
    return Eigen::RowVector3d(0.5 * s * s * a);
  });
  EXPECT_NEAR(KineticFeatures(seq)[5], 3.0, 1e-8);
}

TEST(Kinetic, PrecedenceSlipReproducesFairmotion) {
  // For rel(t) = t d (d per frame), the slipped backward velocity p[k] - p[k-1] / dt makes
  // the acceleration at window term k equal to k d (1/dt - 1) / dt; its windowed mean at frame i
  // is d (1/dt - 1)/dt times the mean of the valid k in [max(1, i-2), min(T-2, i+2)].
  const int T = 9;
  const double fps = 30.0, dt = 1.0 / fps;
  const Eigen::RowVector3d d(0.003, 0.004, 0.0);  // |d| = 5 mm/frame
  const auto seq = TwoJoints(T, [](int) { return Eigen::RowVector3d(0, 0, 0); },
                             [&](int t) { return Eigen::RowVector3d(t * d); });
  KineticOptions slip;
  slip.fairmotion_precedence_slip = true;
  double expected = 0.0;
  for (int i = 1; i < T; ++i) {
    double sum_k = 0.0;
    int n = 0;
    for (int k = std::max(1, i - 2); k <= std::min(T - 2, i + 2); ++k) sum_k += k, ++n;
    expected += d.norm() * (1.0 / dt - 1.0) / dt * (sum_k / n);
  }
  expected /= (T - 1);
  EXPECT_NEAR(KineticFeatures(seq, slip)[5], expected, 1e-9 * expected);
  EXPECT_NEAR(KineticFeatures(seq)[5], 0.0, 1e-9);  // the correct one: no acceleration
  // The velocity features do not depend on the switch.
  EXPECT_NEAR(KineticFeatures(seq, slip)[3], KineticFeatures(seq)[3], 1e-12);
}

TEST(Kinetic, WindowAtTheEdgesUsesTheValidTerms) {
  // A single jump of 6 cm between frames 0 and 1, static afterwards. With window 2 the mean
  // displacement at frame i averages the valid terms k in [max(1, i-2), min(T-1, i+2)]:
  // frame 1: k = 1..3 -> 2 cm/frame; frame 2: k = 1..4 -> 1.5; frame 3: k = 1..5 -> 1.2;
  // frame 4 onwards: 0 (k >= 2). T = 8, so the mean of speed^2 is over 7 frames.
  const double fps = 30.0;
  const auto seq = TwoJoints(8, [](int) { return Eigen::RowVector3d(0, 0, 0); },
                             [](int t) { return Eigen::RowVector3d(t >= 1 ? 0.06 : 0.0, 0, 0); });
  const double s1 = 0.02 * fps, s2 = 0.015 * fps, s3 = 0.012 * fps;
  EXPECT_NEAR(KineticFeatures(seq)[3], (s1 * s1 + s2 * s2 + s3 * s3) / 7.0, 1e-10);
}

TEST(Kinetic, RejectsBadInput) {
  const auto two = TwoJoints(2, [](int) { return Eigen::RowVector3d(0, 0, 0); },
                             [](int) { return Eigen::RowVector3d(0, 0, 0); });
  EXPECT_THROW(KineticFeatures(two), Error);
  auto bad = TwoJoints(5, [](int) { return Eigen::RowVector3d(0, 0, 0); }, [](int) { return Eigen::RowVector3d(0, 0, 0); });
  bad[3] = Eigen::MatrixX3d::Zero(3, 3);
  EXPECT_THROW(KineticFeatures(bad), Error);
}

Eigen::MatrixXd Gaussian(int n, const Eigen::VectorXd& mean, const Eigen::VectorXd& sd, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd x(n, mean.size());
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < mean.size(); ++c) x(i, c) = mean[c] + sd[c] * g(rng);
  return x;
}

// The Frechet distance of the Gaussians fitted to two sets (sample covariance, n - 1), raw units;
// the FID protocol around it (reference normalisation, small sets) is tested in fid_test.cc.
double Frechet(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  auto cov = [](const Eigen::MatrixXd& x) {
    const Eigen::MatrixXd c = x.rowwise() - x.colwise().mean();
    return Eigen::MatrixXd(c.transpose() * c / static_cast<double>(x.rows() - 1));
  };
  return FrechetDistance(a.colwise().mean().transpose(), cov(a), b.colwise().mean().transpose(), cov(b));
}

TEST(Fid, IdenticalSetsGiveZero) {
  const Eigen::MatrixXd x = Gaussian(60, Eigen::Vector3d(1, -2, 5), Eigen::Vector3d(0.5, 2.0, 1.0), 1);
  EXPECT_NEAR(Frechet(x, x), 0.0, 1e-8);
}

TEST(Fid, AShiftedCopyGivesTheSquaredShift) {
  const Eigen::MatrixXd gt = Gaussian(80, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1.0, 2.0, 0.5), 2);
  const Eigen::RowVector3d d(0.5, 1.0, -0.25);
  EXPECT_NEAR(Frechet(gt.rowwise() + d, gt), d.squaredNorm(), 1e-8);
}

TEST(Fid, ShiftedGaussiansGiveAboutTheSquaredShift) {
  // Unit Gaussians 1.5 apart in each of 2 dimensions: FID ~ 4.5 (sampling error ~ 0.05).
  const Eigen::MatrixXd gt = Gaussian(20000, Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 1), 3);
  const Eigen::MatrixXd pred = Gaussian(20000, Eigen::Vector2d(1.5, -1.5), Eigen::Vector2d(1, 1), 4);
  EXPECT_NEAR(Frechet(pred, gt), 4.5, 0.15);
}

TEST(Fid, ScaledCopyGivesTheCovarianceTerm) {
  // pred = 2 gt (centred data): Tr(4S + S - 2 sqrt(4 S^2)) = Tr S.
  Eigen::MatrixXd gt = Gaussian(40, Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 3), 5);
  gt = gt.rowwise() - gt.colwise().mean();
  const Eigen::MatrixXd c = gt.transpose() * gt / (gt.rows() - 1.0);
  EXPECT_NEAR(Frechet(2.0 * gt, gt), c.trace(), 1e-8);
}

TEST(Fid, FrechetDistanceOfNonCommutingCovariances) {
  // Tr sqrt(S1 S2) = Tr sqrt(S1^1/2 S2 S1^1/2), computed here from symmetric eigensolvers.
  const Mat3 R = rot::AxisAngleToMatrix<double>(Vec3(0.4, -0.9, 0.3));
  const Eigen::MatrixXd s1 = R * Eigen::Vector3d(1.0, 4.0, 0.25).asDiagonal() * R.transpose();
  const Eigen::MatrixXd s2 = Eigen::Vector3d(9.0, 1.0, 2.0).asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> e1(s1);
  const Eigen::MatrixXd root1 = e1.operatorSqrt();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> e2(root1 * s2 * root1);
  const double tr_sqrt = e2.eigenvalues().cwiseSqrt().sum();
  const Eigen::VectorXd mu1 = Eigen::Vector3d(1, 2, 3), mu2 = Eigen::Vector3d(0, 2, 5);
  const double expected = 5.0 + s1.trace() + s2.trace() - 2.0 * tr_sqrt;
  EXPECT_NEAR(FrechetDistance(mu1, s1, mu2, s2), expected, 1e-9);
  // Diagonal case by hand: diag(1,4) vs diag(9,1): Tr sqrt = 3 + 2 = 5, FID = 5 + 10 - 10.
  EXPECT_NEAR(FrechetDistance(Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 4).asDiagonal().toDenseMatrix(),
                              Eigen::Vector2d(0, 0), Eigen::Vector2d(9, 1).asDiagonal().toDenseMatrix()),
              5.0, 1e-10);
}

TEST(Fid, SingularCovariancesTakeTheOffsetRetry) {
  // Zero covariances: depending on the square-root routine sqrt(0) is either 0 (FID = |mu|^2
  // = 1) or has 0/0 entries, in which case the retry with 1e-5 on the diagonals runs and the
  // trace term becomes -2 * Tr(1e-5 I) = -2e-5 d. Either way the value is finite and ~1.
  const int dim = 4;
  const Eigen::VectorXd mu1 = Eigen::VectorXd::Zero(dim), mu2 = Eigen::VectorXd::Constant(dim, 0.5);
  const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(dim, dim);
  const double f = FrechetDistance(mu1, zero, mu2, zero);
  EXPECT_TRUE(std::isfinite(f));
  EXPECT_TRUE(std::abs(f - 1.0) < 1e-12 || std::abs(f - (1.0 - 2e-5 * dim)) < 1e-12) << f;
}

TEST(Fid, RejectsBadInput) {
  EXPECT_THROW(FrechetDistance(Eigen::VectorXd::Zero(3), Eigen::MatrixXd::Zero(3, 3), Eigen::VectorXd::Zero(4),
                               Eigen::MatrixXd::Zero(4, 4)),
               Error);
  EXPECT_THROW(StackFeatures({Eigen::VectorXd::Zero(3), Eigen::VectorXd::Zero(4)}), Error);
  EXPECT_EQ(StackFeatures({Eigen::VectorXd::Ones(3), Eigen::VectorXd::Zero(3)}).rows(), 2);
}

}  // namespace
}  // namespace glamr::eval

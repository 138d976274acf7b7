#include "eval/procrustes.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "src/core/error.h"

namespace glamr::eval {
namespace {

Eigen::MatrixX3d RandomPoints(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixX3d p(n, 3);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) p(i, c) = g(rng);
  return p;
}

double SumSquared(const Similarity& s, const Eigen::MatrixX3d& src, const Eigen::MatrixX3d& tgt) {
  return (s.Apply(src) - tgt).squaredNorm();
}

TEST(Procrustes, ApplyIsScaleRotationThenTranslation) {
  Similarity s;
  s.scale = 2.0;
  s.rotation = rot::AxisAngleToMatrix<double>(Vec3(0, 0, M_PI / 2));  // x -> y
  s.translation = Vec3(1, 2, 3);
  Eigen::MatrixX3d p(1, 3);
  p << 1, 0, 0;
  const Eigen::MatrixX3d q = s.Apply(p);
  EXPECT_NEAR(q(0, 0), 1.0, 1e-12);
  EXPECT_NEAR(q(0, 1), 4.0, 1e-12);
  EXPECT_NEAR(q(0, 2), 3.0, 1e-12);
}

TEST(Procrustes, RecoversAKnownSimilarity) {
  const Eigen::MatrixX3d src = RandomPoints(24, 7);
  Similarity truth;
  truth.scale = 1.7;
  truth.rotation = rot::AxisAngleToMatrix<double>(Vec3(0.3, -0.5, 0.8));
  truth.translation = Vec3(-2.0, 0.5, 4.0);
  const Eigen::MatrixX3d tgt = truth.Apply(src);
  const Similarity fit = FitSimilarity(src, tgt, /*with_scale=*/true);
  EXPECT_NEAR(fit.scale, 1.7, 1e-10);
  EXPECT_LT((fit.rotation - truth.rotation).norm(), 1e-10);
  EXPECT_LT((fit.translation - truth.translation).norm(), 1e-10);
  EXPECT_LT((fit.Apply(src) - tgt).norm(), 1e-9);
}

TEST(Procrustes, WithoutScaleKeepsScaleOneAndFindsTheRotation) {
  const Eigen::MatrixX3d src = RandomPoints(30, 8);
  const Mat3 R = rot::AxisAngleToMatrix<double>(Vec3(-1.0, 0.2, 0.4));
  Eigen::MatrixX3d tgt = (2.0 * src) * R.transpose();
  tgt.rowwise() += Eigen::RowVector3d(0.3, 0.1, -0.7);
  const Similarity rigid = FitSimilarity(src, tgt, /*with_scale=*/false);
  EXPECT_EQ(rigid.scale, 1.0);
  EXPECT_LT((rigid.rotation - R).norm(), 1e-10);
  // The rigid fit maps the centroid onto the centroid.
  const Vec3 mean_src = src.colwise().mean().transpose(), mean_tgt = tgt.colwise().mean().transpose();
  EXPECT_LT((rigid.rotation * mean_src + rigid.translation - mean_tgt).norm(), 1e-10);
  // The scaled fit is exact, the rigid one is not.
  EXPECT_GT(SumSquared(rigid, src, tgt), 1.0);
  EXPECT_LT(SumSquared(FitSimilarity(src, tgt, true), src, tgt), 1e-18);
}

TEST(Procrustes, NeverReturnsAReflection) {
  const Eigen::MatrixX3d src = RandomPoints(10, 9);
  Eigen::MatrixX3d mirrored = src;
  mirrored.col(2) *= -1.0;
  const Similarity fit = FitSimilarity(src, mirrored, true);
  EXPECT_NEAR(fit.rotation.determinant(), 1.0, 1e-10);
  EXPECT_LT((fit.rotation * fit.rotation.transpose() - Mat3::Identity()).norm(), 1e-10);
}

TEST(Procrustes, IsALeastSquaresMinimum) {
  // Noisy correspondences: no perturbation of the fitted transform lowers the squared error.
  const Eigen::MatrixX3d src = RandomPoints(15, 10);
  Eigen::MatrixX3d tgt = RandomPoints(15, 11) * 0.2 + src * rot::AxisAngleToMatrix<double>(Vec3(0.4, 0.1, 0)).transpose();
  for (bool with_scale : {true, false}) {
    const Similarity fit = FitSimilarity(src, tgt, with_scale);
    const double best = SumSquared(fit, src, tgt);
    for (int k = 0; k < 7; ++k) {
      Similarity p = fit;
      const double e = 1e-3;
      if (k < 3) p.rotation = rot::AxisAngleToMatrix<double>(Vec3::Unit(k) * e) * fit.rotation;
      else if (k < 6) p.translation += Vec3::Unit(k - 3) * e;
      else if (with_scale) p.scale *= 1.0 + e;
      else continue;
      EXPECT_GT(SumSquared(p, src, tgt), best) << "perturbation " << k << " with_scale " << with_scale;
    }
  }
}

TEST(Procrustes, DegenerateSourceGivesTheCentroidShift) {
  Eigen::MatrixX3d src(3, 3), tgt(3, 3);
  src << 1, 1, 1, 1, 1, 1, 1, 1, 1;
  tgt << 0, 0, 0, 2, 0, 0, 1, 3, 0;
  const Similarity fit = FitSimilarity(src, tgt, true);
  EXPECT_EQ(fit.scale, 1.0);
  EXPECT_TRUE(fit.rotation.isIdentity());
  EXPECT_LT((fit.translation - Vec3(0, 0, -1)).norm(), 1e-12);
}

TEST(Procrustes, RejectsBadInput) {
  EXPECT_THROW(FitSimilarity(RandomPoints(3, 1), RandomPoints(4, 1), true), Error);
  EXPECT_THROW(FitSimilarity(Eigen::MatrixX3d(0, 3), Eigen::MatrixX3d(0, 3), true), Error);
  std::vector<Eigen::MatrixX3d> frames = {RandomPoints(2, 1), RandomPoints(3, 2)};
  EXPECT_EQ(StackFrames(frames, 0, 2).rows(), 5);
  EXPECT_EQ(StackFrames(frames, 1, 2).row(0), frames[1].row(0));
  EXPECT_THROW(StackFrames(frames, 1, 3), Error);
}

}  // namespace
}  // namespace glamr::eval

#include "eval/trajpred_eval.h"

#include <gtest/gtest.h>

#include <cmath>

#include "eval/metrics.h"
#include "src/core/error.h"
#include "src/core/rotation.h"

namespace glamr::eval {
namespace {

// A straight walk along +x at 1 m/s, facing +x, in the rest pose.
MotionClip Walk(int T) {
  MotionClip c;
  c.name = "walk";
  c.fps = 30;
  c.trans = Eigen::MatrixXd::Zero(T, 3);
  c.root_orient.resize(T, 3);
  c.pose_body = Eigen::MatrixXd::Zero(T, 69);
  c.betas = Eigen::VectorXd::Zero(10);
  const Vec3 aa = rot::QuatToAxisAngle<double>(rot::QuatMul<double>(rot::AxisAngleToQuat<double>(Vec3(0, 0, -M_PI / 2)), BaseOrientation()));
  for (int t = 0; t < T; ++t) {
    c.trans.row(t) << t / 30.0, 0.0, 0.9;
    c.root_orient.row(t) = aa.transpose();
  }
  return c;
}

// Predicts the truth raised by `dz` (one value per sample; the prior mean by `dz_mean`).
TrajectoryPredictFn Raised(std::vector<double> dz, double dz_mean) {
  return [dz, dz_mean](const MotionClip& w, int n, bool prior_mean, uint64_t) {
    std::vector<RootPrediction> out;
    for (int k = 0; k < (prior_mean ? 1 : n); ++k) {
      RootPrediction p{w.trans, w.root_orient};
      p.trans.col(2).array() += prior_mean ? dz_mean : dz.at(k);
      out.push_back(p);
    }
    return out;
  };
}

TEST(TrajpredEval, WindowsOfTenSecondsAndShortRemaindersDropped) {
  TrajEvalOptions o;
  EXPECT_EQ(CutTrajEvalWindows({Walk(700)}, o).size(), 3u);  // 300 + 300 + 100 (>= 1 s kept)
  EXPECT_EQ(CutTrajEvalWindows({Walk(620)}, o).size(), 2u);  // a 20-frame remainder is dropped
  EXPECT_EQ(CutTrajEvalWindows({Walk(700)}, o)[2].num_frames(), 100);
  MotionClip slow = Walk(100);
  slow.fps = 60;
  EXPECT_THROW(CutTrajEvalWindows({slow}, o), Error);
}

TEST(TrajpredEval, BestOfNPriorMeanAndConstantVelocityByHand) {
  TrajEvalOptions o;
  o.num_samples = 3;
  o.vertices = false;
  o.quiet = true;
  const std::vector<MotionClip> windows = CutTrajEvalWindows({Walk(600)}, o);
  const TrajEvalReport r = EvaluateTrajectoryMethods(
      windows, {{"raised", Raised({0.3, 0.1, 0.2}, 0.05), true}, {"constant velocity", ConstantVelocityBaseline(30), false}}, o);
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.windows, 2);
  EXPECT_EQ(r.frames, 600);
  // A height error of dz is dz everywhere (G-MPJPE keeps z): best sample 0.1 m, prior mean 0.05 m.
  EXPECT_NEAR(r.rows[0].gmpjpe_best, 100.0, 1e-6);
  EXPECT_NEAR(r.rows[0].gmpjpe_mean, 50.0, 1e-6);
  EXPECT_NEAR(r.rows[0].accel_mean, 0.0, 1e-6);
  EXPECT_TRUE(std::isnan(r.rows[0].gpve_best));
  // A constant-velocity walk is what the constant-velocity baseline predicts.
  EXPECT_NEAR(r.rows[1].gmpjpe_best, 0.0, 1e-6);
  EXPECT_NEAR(r.rows[1].gmpjpe_mean, 0.0, 1e-6);
  const MetricTable t = TrajEvalTable(r, "t");
  EXPECT_EQ(t.rows.size(), 2u);
}

TEST(TrajpredEval, WrongPredictionCountIsAnError) {
  TrajEvalOptions o;
  o.vertices = false;
  o.quiet = true;
  const std::vector<MotionClip> windows = CutTrajEvalWindows({Walk(300)}, o);
  TrajectoryPredictFn bad = [](const MotionClip& w, int, bool, uint64_t) {
    return std::vector<RootPrediction>{{w.trans, w.root_orient}};  // always one
  };
  EXPECT_THROW(EvaluateTrajectoryMethods(windows, {{"bad", bad, true}}, o), Error);
}

}  // namespace
}  // namespace glamr::eval

// The infiller's pace and diversity training terms (src/nn/infiller_net.h): their values on
// hand-made motion, their masks, and the direction of their gradients.
#include <gtest/gtest.h>

#include <cmath>

#include "src/nn/infiller_net.h"

namespace glamr::nn {
namespace {

// (W, N, 138) pose whose first joint's first 6D number moves by `step` a frame; the rest is still.
torch::Tensor Ramp(int64_t W, int64_t N, double step) {
  torch::Tensor y = torch::zeros({W, N, 138});
  for (int64_t t = 0; t < W; ++t) y.index_put_({t, torch::indexing::Slice(), 0}, static_cast<float>(step * t));
  return y;
}

TEST(InfillerLoss, SpeedIsTheSquaredLogRatioOfPaces) {
  const int64_t W = 12, N = 2;
  torch::Tensor occ = torch::zeros({W, N});
  occ.slice(0, 4, 9).fill_(1.0);  // frames 4-8 occluded: 4 steps between occluded frames
  const torch::Tensor truth = Ramp(W, N, 0.05);
  EXPECT_NEAR(InfillerSpeedLoss(truth, truth, occ).item<double>(), 0.0, 1e-9);
  // Half the pace: (log((0.025 + 1e-3) / (0.05 + 1e-3)))^2, whatever the direction of motion.
  const double want = std::pow(std::log(0.026 / 0.051), 2);
  EXPECT_NEAR(InfillerSpeedLoss(Ramp(W, N, 0.025), truth, occ).item<double>(), want, 1e-5);
  EXPECT_NEAR(InfillerSpeedLoss(Ramp(W, N, -0.025), truth, occ).item<double>(), want, 1e-5);
  // Motion only on visible frames does not count: a sample that moves there and stands still
  // in the gap has pace 0.
  torch::Tensor still_in_gap = truth.clone();
  still_in_gap.slice(0, 4, 12).index_put_({torch::indexing::Slice(), torch::indexing::Slice(), 0}, 0.2f);
  EXPECT_NEAR(InfillerSpeedLoss(still_in_gap, truth, occ).item<double>(), std::pow(std::log(1e-3 / 0.051), 2), 5e-3);
  // No window with two consecutive occluded frames: 0.
  torch::Tensor lone = torch::zeros({W, N});
  lone.index_put_({5}, 1.0);
  EXPECT_EQ(InfillerSpeedLoss(Ramp(W, N, 0.0), truth, lone).item<double>(), 0.0);
  // The gradient speeds a slow sample up: stepping against it raises the pace.
  torch::Tensor slow = Ramp(W, N, 0.025).requires_grad_(true);
  InfillerSpeedLoss(slow, truth, occ).backward();
  const torch::Tensor faster = (slow - 1e-4 * slow.grad()).detach();
  const double before = InfillerSpeedLoss(slow.detach(), truth, occ).item<double>();
  EXPECT_LT(InfillerSpeedLoss(faster, truth, occ).item<double>(), before);
}

TEST(InfillerLoss, DiversityFallsAsSamplesSpreadInTheGap) {
  const int64_t W = 10, K = 3, B = 2;
  torch::Tensor occ = torch::zeros({W, B});
  occ.slice(0, 3, 7).fill_(1.0);
  torch::Tensor same = torch::zeros({W, K, B, 138});
  EXPECT_NEAR(InfillerDiversityLoss(same, occ, 1.0).item<double>(), 1.0, 1e-6);
  // Sample k offset by k in one number on the occluded frames: pair distances 1, 4, 1.
  torch::Tensor spread = same.clone();
  for (int64_t k = 0; k < K; ++k) spread.slice(0, 3, 7).index_put_({torch::indexing::Slice(), k, torch::indexing::Slice(), 0}, static_cast<float>(k));
  const double want = (2 * std::exp(-1.0 / 2.0) + std::exp(-4.0 / 2.0)) / 3.0;
  EXPECT_NEAR(InfillerDiversityLoss(spread, occ, 2.0).item<double>(), want, 1e-6);
  // Differences on visible frames do not count.
  torch::Tensor visible_only = same.clone();
  visible_only.slice(0, 0, 3).index_put_({torch::indexing::Slice(), 1}, 5.0f);
  EXPECT_NEAR(InfillerDiversityLoss(visible_only, occ, 1.0).item<double>(), 1.0, 1e-6);
  // Windows without occluded frames are left out rather than counted as agreeing.
  torch::Tensor half = occ.clone();
  half.select(1, 1).zero_();
  EXPECT_NEAR(InfillerDiversityLoss(spread, half, 2.0).item<double>(), want, 1e-6);
}

}  // namespace
}  // namespace glamr::nn

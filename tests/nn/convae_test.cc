#include "src/nn/convae.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "src/core/error.h"
#include "src/nn/convae_train.h"
#include "src/nn/infiller.h"
#include "tests/test_util.h"

namespace glamr::nn {
namespace {

// Smooth synthetic body motion: every pose number a slow sinusoid, phase set by `seed`.
MotionClip Wave(int frames, int seed) {
  MotionClip c;
  c.name = "wave_" + std::to_string(seed);
  c.trans = Eigen::MatrixXd::Zero(frames, 3);
  c.root_orient = Eigen::MatrixXd::Zero(frames, 3);
  c.pose_body.resize(frames, 69);
  for (int t = 0; t < frames; ++t)
    for (int k = 0; k < 69; ++k) c.pose_body(t, k) = 0.4 * std::sin(0.06 * (1 + k % 4) * t + 0.7 * k + seed);
  return c;
}

// Mean squared axis-angle error over the frames where `visible` is false.
double GapError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const std::vector<bool>& visible) {
  double e = 0;
  int n = 0;
  for (int t = 0; t < a.rows(); ++t)
    if (!visible[t]) e += (a.row(t) - b.row(t)).squaredNorm(), ++n;
  return e / std::max(1, n);
}

ConvAeConfig Tiny() {
  ConvAeConfig c;
  c.channels = 48;
  return c;
}

TEST(ConvAe, ShapesKeptFramesSaveLoadAndBadInput) {
  const ConvAe m(Tiny(), 2);
  EXPECT_GT(m.num_parameters(), 10000);
  const MotionClip clip = Wave(130, 1);
  std::vector<bool> vis(130, true);
  for (int t = 40; t < 95; ++t) vis[t] = false;  // longer than one window's infill span
  const Eigen::MatrixXd out = InfillConvAe(m, clip.pose_body, vis);
  ASSERT_EQ(out.rows(), 130);
  ASSERT_EQ(out.cols(), 69);
  EXPECT_TRUE(out.allFinite());
  EXPECT_EQ(out.row(10), clip.pose_body.row(10));
  EXPECT_EQ(out.row(120), clip.pose_body.row(120));
  // What the occluded input rows hold changes nothing.
  Eigen::MatrixXd garbage = clip.pose_body;
  for (int t = 40; t < 95; ++t) garbage.row(t).setConstant(2.0);
  EXPECT_LT((InfillConvAe(m, garbage, vis) - out).cwiseAbs().maxCoeff(), 1e-9);
  // Save and load give the same network.
  const std::string dir = test::TempDir("convae");
  m.Save(dir + "/m.pt", "note");
  const ConvAe back = ConvAe::Load(dir + "/m.pt");
  EXPECT_EQ(back.metadata(), "note");
  EXPECT_LT((InfillConvAe(back, clip.pose_body, vis) - out).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_THROW(InfillConvAe(m, clip.pose_body.leftCols(66), vis), Error);
  EXPECT_THROW(InfillConvAe(m, clip.pose_body, std::vector<bool>(12, true)), Error);
  EXPECT_THROW(ConvAe::Load(dir + "/missing.pt"), Error);
  ConvAeConfig even = Tiny();
  even.kernel = 4;
  EXPECT_THROW(ConvAe(even, 0), Error);
}

// Trained on two clips with the infiller's occlusions, ConvAE reproduces their gaps, far better
// than untrained; training resumes from its checkpoint.
TEST(ConvAeTrain, OverfitsATinySetAndResumes) {
  const std::string dir = test::TempDir("convae-train");
  const std::vector<MotionClip> clips = {Wave(120, 0), Wave(120, 3)};
  ConvAeTrainOptions o;
  o.model = Tiny();
  o.batch_size = 16;
  o.max_steps = 150;
  o.val_every = 75;
  o.log_every = 25;
  o.val_windows = 32;
  o.warmup_steps = 10;
  o.lr = 3e-3;
  o.lr_final = 3e-3;
  o.out = dir + "/convae.pt";
  o.seed = 4;
  const ConvAeTrainReport r1 = TrainConvAe(clips, clips, o);
  EXPECT_EQ(r1.steps, 150);
  EXPECT_TRUE(std::filesystem::exists(o.out));
  EXPECT_TRUE(std::filesystem::exists(r1.log_csv));
  o.max_steps = 400;
  std::vector<std::string> lines;
  const ConvAeTrainReport r2 = TrainConvAe(clips, clips, o, [&](const std::string& s) { lines.push_back(s); });
  ASSERT_FALSE(lines.empty());
  EXPECT_NE(lines.front().find("resumed"), std::string::npos) << lines.front();
  EXPECT_EQ(r2.steps, 400);
  EXPECT_LE(r2.best_val_loss, r1.best_val_loss);

  // The validation loss (here on the training clips) fell to a fraction of its first value.
  std::ifstream csv(r2.log_csv);
  std::string line;
  std::getline(csv, line);
  std::vector<double> val;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string tok; std::getline(ss, tok, ',');) f.push_back(tok);
    if (f.size() > 5 && !f[5].empty()) val.push_back(std::stod(f[5]));
  }
  ASSERT_GE(val.size(), 5u);
  EXPECT_LT(r2.best_val_loss, 0.35 * val.front()) << r2.best_val_loss << " vs " << val.front();

  const ConvAe trained = ConvAe::Load(o.out), fresh(o.model, 4);
  std::vector<bool> vis(120, true);
  for (int t = 50; t < 75; ++t) vis[t] = false;
  const double e_trained = GapError(InfillConvAe(trained, clips[0].pose_body, vis), clips[0].pose_body, vis);
  const double e_fresh = GapError(InfillConvAe(fresh, clips[0].pose_body, vis), clips[0].pose_body, vis);
  EXPECT_LT(e_trained, 0.5 * e_fresh) << e_trained << " vs " << e_fresh;
}

}  // namespace
}  // namespace glamr::nn

#include "src/nn/trajpred.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <filesystem>

#include "src/body/body_model.h"
#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/rotation.h"
#include "src/motion/ego_trajectory.h"
#include "src/motion/procedural.h"
#include "src/nn/infiller.h"
#include "src/nn/trajpred_train.h"
#include "tests/test_util.h"

namespace glamr::nn {
namespace {

TrajPredConfig Tiny(bool ego) {
  TrajPredConfig c;
  c.ego = ego;
  c.mlp_hidden1 = 32;
  c.mlp_hidden2 = 32;
  c.lstm_hidden = 16;
  c.posterior_hidden = 32;
  c.latent = 8;
  c.dec_hidden1 = 32;
  c.dec_hidden2 = 32;
  return c;
}

MotionClip Walk(uint64_t seed, double seconds) {
  ProceduralMotionOptions o;
  o.seed = seed;
  o.duration_s = seconds;
  o.gait = "mixed";
  return ProceduralMotion(o);
}

TEST(TrajInputFeatures, RestPoseGivesRestJointsRelativeToPelvis) {
  const Eigen::MatrixXd f = TrajInputFeatures(Eigen::MatrixXd::Zero(2, 69));
  ASSERT_EQ(f.rows(), 2);
  ASSERT_EQ(f.cols(), 69);
  const JointMat rest = RestJoints(DefaultBodyModel(), Eigen::VectorXd::Zero(0));
  for (int j = 1; j < kNumJoints; ++j)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(f(1, 3 * (j - 1) + k), rest(j, k) - rest(0, k), 1e-12);
  // Bending the left knee moves the left ankle and foot only.
  Eigen::MatrixXd pose = Eigen::MatrixXd::Zero(1, 69);
  pose(0, 3 * (4 - 1)) = 1.0;  // joint 4 = L_knee, about x
  const Eigen::MatrixXd g = TrajInputFeatures(pose);
  for (int j = 1; j < kNumJoints; ++j) {
    const double moved = (g.block<1, 3>(0, 3 * (j - 1)) - f.block<1, 3>(0, 3 * (j - 1))).norm();
    if (j == 7 || j == 10) EXPECT_GT(moved, 0.05) << j;
    else EXPECT_LT(moved, 1e-12) << j;
  }
  EXPECT_THROW(TrajInputFeatures(Eigen::MatrixXd::Zero(3, 72)), Error);
}

TEST(TrajPredictor, PredictShapesStartAndDeterminism) {
  for (bool ego : {true, false}) {
    const TrajPredictor p(Tiny(ego), 3);
    const MotionClip clip = Walk(1, 4);
    TrajPredictOptions o;
    o.num_samples = 3;
    o.seed = 7;
    o.start_x = 1.5;
    o.start_y = -2;
    o.start_heading = 0.8;
    const std::vector<TrajSample> a = PredictTrajectory(p, clip.pose_body, o);
    const std::vector<TrajSample> b = PredictTrajectory(p, clip.pose_body, o);
    ASSERT_EQ(a.size(), 3u);
    for (int i = 0; i < 3; ++i) {
      ASSERT_EQ(a[i].trans.rows(), clip.num_frames());
      ASSERT_EQ(a[i].root_orient.cols(), 3);
      ASSERT_EQ(a[i].ego.cols(), kEgoDim);
      EXPECT_EQ(a[i].trans, b[i].trans);
      EXPECT_TRUE(a[i].trans.allFinite());
      // The no-ego variant's first frame is its own output, the ego variant's is the start.
      if (ego) {
        EXPECT_NEAR(a[i].trans(0, 0), 1.5, 1e-6);
        EXPECT_NEAR(a[i].trans(0, 1), -2.0, 1e-6);
        // Heading = start heading plus whatever twist the network's eta_0 carries.
        const Mat3 eta0 = rot::SixDToMatrix<double>(a[i].ego.row(0).segment<6>(kEgoEta).transpose());
        const double expect = rot::WrapAngle(0.8 + rot::HeadingAngle(rot::MatrixToQuat(eta0)));
        EXPECT_NEAR(RootHeading(rot::AxisAngleToQuat<double>(a[i].root_orient.row(0).transpose())), expect, 1e-6);
      }
      // ego and global agree.
      Eigen::MatrixXd tr, ro;
      EgoToGlobal(a[i].ego, &tr, &ro);
      EXPECT_LT((tr - a[i].trans).cwiseAbs().maxCoeff(), 1e-6);
    }
    // Different samples differ; the prior mean is one result.
    EXPECT_GT((a[0].ego - a[1].ego).cwiseAbs().maxCoeff(), 1e-7);
    o.prior_mean = true;
    EXPECT_EQ(PredictTrajectory(p, clip.pose_body, o).size(), 1u);
    o.prior_mean = false;
    o.num_samples = 0;
    EXPECT_THROW(PredictTrajectory(p, clip.pose_body, o), Error);
  }
}

TEST(TrajPredictor, SaveLoadRoundTrip) {
  const std::string dir = test::TempDir("trajpred-save");
  const TrajPredictor p(Tiny(true), 5);
  p.Save(dir + "/m.pt", "{\"note\": 1}");
  const TrajPredictor q = TrajPredictor::Load(dir + "/m.pt");
  EXPECT_EQ(q.metadata(), "{\"note\": 1}");
  EXPECT_TRUE(q.config().ego);
  EXPECT_EQ(q.config().lstm_hidden, 16);
  EXPECT_EQ(q.num_parameters(), p.num_parameters());
  const MotionClip clip = Walk(2, 2);
  TrajPredictOptions o;
  o.num_samples = 2;
  const auto a = PredictTrajectory(p, clip.pose_body, o), b = PredictTrajectory(q, clip.pose_body, o);
  EXPECT_EQ(a[1].ego, b[1].ego);
  AtomicWriteFile(dir + "/bad.pt", std::string("not a checkpoint"));
  EXPECT_THROW(TrajPredictor::Load(dir + "/bad.pt"), Error);
  EXPECT_THROW(TrajPredictor::Load(dir + "/missing.pt"), Error);
}

TEST(TrajTraining, LossFallsResumeContinuesAndSeedReproduces) {
  const std::string dir = test::TempDir("trajpred-train");
  std::vector<MotionClip> train = {Walk(10, 8), Walk(11, 8)}, val = {Walk(12, 5)};
  TrajTrainOptions o;
  o.config = Tiny(true);
  o.out = dir + "/m.pt";
  o.iterations = 60;
  o.batch = 8;
  o.seq_len = 40;
  o.lr = 3e-3;
  o.lr_final = 1e-3;
  o.log_every = 10;
  o.val_every = 30;
  o.checkpoint_every = 30;
  o.quiet = true;
  // First 30 iterations, then resume to 60.
  TrajTrainOptions first = o;
  first.iterations = 60;
  first.max_minutes = 1e-9;  // stops right after the first iteration, checkpointed
  const TrajTrainResult r0 = TrainTrajPredictor(train, val, first);
  EXPECT_FALSE(r0.finished);
  EXPECT_EQ(r0.iterations_done, 1);
  ASSERT_TRUE(std::filesystem::exists(o.out + ".ckpt"));
  TrajTrainOptions resume = o;
  resume.resume = true;
  const TrajTrainResult r1 = TrainTrajPredictor(train, val, resume);
  EXPECT_TRUE(r1.finished);
  EXPECT_EQ(r1.iterations_done, 60);
  EXPECT_TRUE(std::isfinite(r1.val_loss));
  EXPECT_TRUE(std::filesystem::exists(o.out + ".csv"));
  EXPECT_TRUE(std::filesystem::exists(o.out + ".png"));
  const std::string csv = ReadFileText(o.out + ".csv");
  EXPECT_EQ(csv.rfind("iteration,lr,loss", 0), 0u);
  // The log's first and last training losses: training lowers the loss.
  std::vector<double> losses;
  size_t pos = csv.find('\n') + 1;
  while (pos < csv.size()) {
    const size_t e = csv.find('\n', pos);
    const std::string row = csv.substr(pos, e - pos);
    const size_t c1 = row.find(','), c2 = row.find(',', c1 + 1), c3 = row.find(',', c2 + 1);
    losses.push_back(std::stod(row.substr(c2 + 1, c3 - c2 - 1)));
    pos = e + 1;
  }
  ASSERT_GE(losses.size(), 3u);
  EXPECT_LT(losses.back(), losses[1]);

  // An uninterrupted run with the same seed gives the same weights.
  TrajTrainOptions straight = o;
  straight.out = dir + "/m2.pt";
  TrainTrajPredictor(train, val, straight);
  const TrajPredictor a = TrajPredictor::Load(o.out), b = TrajPredictor::Load(straight.out);
  TrajPredictOptions po;
  po.prior_mean = true;
  const auto pa = PredictTrajectory(a, val[0].pose_body, po), pb = PredictTrajectory(b, val[0].pose_body, po);
  EXPECT_LT((pa[0].ego - pb[0].ego).cwiseAbs().maxCoeff(), 1e-5);

  // A checkpoint of another configuration is refused.
  TrajTrainOptions other = resume;
  other.config.latent = 4;
  EXPECT_THROW(TrainTrajPredictor(train, val, other), Error);
}

// A few quiet iterations of a tiny predictor on 30-frame windows, writing dir/m.pt.
TrajTrainOptions TinyRun(const std::string& dir, bool ego, int iterations) {
  TrajTrainOptions o;
  o.config = Tiny(ego);
  o.out = dir + "/m.pt";
  o.iterations = iterations;
  o.batch = 4;
  o.seq_len = 30;
  o.quiet = true;
  return o;
}

TEST(TrajTraining, NoEgoVariantTrains) {
  TrajTrainOptions o = TinyRun(test::TempDir("trajpred-noego"), false, 10);
  o.log_every = 5;
  const TrajTrainResult r = TrainTrajPredictor({Walk(20, 4)}, {}, o);
  EXPECT_TRUE(r.finished);
  EXPECT_TRUE(std::isfinite(r.train_loss));
  EXPECT_FALSE(TrajPredictor::Load(o.out).config().ego);
  // Too-short clips only: a clear error.
  o.seq_len = 1000;
  EXPECT_THROW(TrainTrajPredictor({Walk(20, 4)}, {}, o), Error);
}

// Time warp: the same path in 1 / rate of the time, so root speed times rate; the training run
// records its rates and refuses rates outside [0.25, 4].
TEST(TrajTraining, TimeWarpPlaysTheClipFasterOrSlower) {
  const MotionClip c = Walk(120, 4);
  auto speed = [](const MotionClip& m) {
    double d = 0;
    for (int t = 1; t < m.num_frames(); ++t) d += (m.trans.row(t) - m.trans.row(t - 1)).head<2>().norm();
    return d * m.fps / (m.num_frames() - 1);
  };
  for (double rate : {0.8, 1.25, 2.0}) {
    const MotionClip w = TimeWarpClip(c, rate);
    EXPECT_EQ(w.fps, c.fps);
    EXPECT_NEAR(w.num_frames(), (c.num_frames() - 1) / rate + 1, 1.0) << rate;
    EXPECT_NEAR(speed(w) / speed(c), rate, 0.02 * rate) << rate;
    EXPECT_LT((w.trans.row(0) - c.trans.row(0)).norm(), 1e-9);
    // The same path: the end is at most one frame's travel short.
    EXPECT_LT((w.trans.bottomRows(1) - c.trans.bottomRows(1)).norm(), 1.05 * speed(w) / w.fps) << rate;
  }
  EXPECT_THROW(TimeWarpClip(c, 0.1), Error);
  EXPECT_THROW(TimeWarpClip(c, 5.0), Error);

  // Training on a 4 s clip: with warps it also sees the clip and its mirror at both rates.
  TrajTrainOptions o = TinyRun(test::TempDir("trajpred-warp"), true, 4);
  EXPECT_TRUE(TrainTrajPredictor({Walk(20, 4)}, {}, o).finished);
  const nlohmann::json plain = nlohmann::json::parse(TrajPredictor::Load(o.out).metadata());
  o.time_warps = {0.8, 1.25};
  EXPECT_TRUE(TrainTrajPredictor({Walk(20, 4)}, {}, o).finished);
  const nlohmann::json meta = nlohmann::json::parse(TrajPredictor::Load(o.out).metadata());
  EXPECT_EQ(meta.at("time_warps"), nlohmann::json::parse("[0.8, 1.25]"));
  EXPECT_EQ(plain.at("train_clips").get<int>(), 2);
  EXPECT_EQ(meta.at("train_clips").get<int>(), 3 * plain.at("train_clips").get<int>());
  o.time_warps = {0.1};
  EXPECT_THROW(TrainTrajPredictor({Walk(20, 4)}, {}, o), Error);
}

// The prior-mean term: with a zero learning rate every run sees the same weights and batches,
// so the training loss grows by the weight times the prior mean's error (linear in the weight)
// while the prior-mean validation error stays; integrating along the true heading changes the
// term; the run records it, and a checkpoint of the other loss does not resume.
TEST(TrajTraining, PriorReconAddsThePriorMeansError) {
  const std::string dir = test::TempDir("trajpred-prior-recon");
  const std::vector<MotionClip> clips = {Walk(31, 4), Walk(32, 4)};
  TrajTrainOptions o = TinyRun(dir, true, 4);
  o.lr = o.lr_final = 0.0;
  o.log_every = 4;
  o.val_every = 4;
  auto run = [&](double w, bool heading, const std::string& name) {
    TrajTrainOptions r = o;
    r.prior_recon_weight = w;
    r.prior_recon_true_heading = heading;
    r.out = dir + "/" + name + ".pt";
    return TrainTrajPredictor(clips, clips, r);
  };
  const TrajTrainResult paper = run(0, false, "paper"), one = run(1, false, "one"), two = run(2, false, "two");
  const TrajTrainResult heading = run(1, true, "heading");
  const double term = one.train_loss - paper.train_loss;
  EXPECT_GT(term, 1e-3);
  EXPECT_NEAR(two.train_loss - paper.train_loss, 2 * term, 1e-4 * (1 + term));
  EXPECT_NEAR(one.val_trans_m, paper.val_trans_m, 1e-9);
  EXPECT_GT(std::abs(heading.train_loss - one.train_loss), 1e-6);
  const nlohmann::json meta = nlohmann::json::parse(TrajPredictor::Load(dir + "/heading.pt").metadata());
  EXPECT_EQ(meta.at("prior_recon_weight").get<double>(), 1.0);
  EXPECT_TRUE(meta.at("prior_recon_true_heading").get<bool>());
  // A checkpoint of the paper's loss does not resume with the term.
  TrajTrainOptions stop = o;
  stop.out = dir + "/stop.pt";
  stop.max_minutes = 1e-9;
  EXPECT_FALSE(TrainTrajPredictor(clips, clips, stop).finished);
  stop.max_minutes = 0;
  stop.resume = true;
  stop.prior_recon_weight = 1;
  EXPECT_THROW(TrainTrajPredictor(clips, clips, stop), Error);
  // The heading flag needs the term and the ego variant; the weight must be >= 0.
  TrajTrainOptions bad = o;
  bad.out = dir + "/bad.pt";
  bad.prior_recon_true_heading = true;
  EXPECT_THROW(TrainTrajPredictor(clips, clips, bad), Error);
  bad.prior_recon_weight = 1;
  bad.config = Tiny(false);
  EXPECT_THROW(TrainTrajPredictor(clips, clips, bad), Error);
  bad = o;
  bad.prior_recon_weight = -1;
  EXPECT_THROW(TrainTrajPredictor(clips, clips, bad), Error);
}

TEST(TrajTraining, RandomOcclusionMaskKeepsItsRanges) {
  const std::vector<bool> m = RandomOcclusionMask(600, 5, 40, 10, 20, 7);
  EXPECT_EQ(m, RandomOcclusionMask(600, 5, 40, 10, 20, 7));
  EXPECT_NE(m, RandomOcclusionMask(600, 5, 40, 10, 20, 8));
  // Every run lies in its range, except the ones cut by the ends of the sequence.
  int begin = 0, runs = 0;
  for (int t = 1; t <= 600; ++t) {
    if (t < 600 && m[t] == m[begin]) continue;
    const int len = t - begin;
    if (begin > 0 && t < 600) {
      if (m[begin]) EXPECT_TRUE(len >= 10 && len <= 20) << "visible run of " << len;
      else EXPECT_TRUE(len >= 5 && len <= 40) << "occluded run of " << len;
    }
    ++runs, begin = t;
  }
  EXPECT_GT(runs, 10);
  // A sequence shorter than any visible stretch still has a visible frame.
  for (uint64_t seed = 0; seed < 20; ++seed) {
    const std::vector<bool> s = RandomOcclusionMask(3, 50, 60, 50, 60, seed);
    EXPECT_TRUE(s[0] || s[1] || s[2]) << seed;
  }
  EXPECT_THROW(RandomOcclusionMask(10, 0, 5, 1, 2, 0), Error);
}

// The visibility input: clean input is all ones, and the flags change the prediction. Training
// on infilled input from another model's weights (--init-from) with a zero learning rate keeps
// that model's predictions on clean input: the widened column starts at zero.
TEST(TrajTraining, VisibilityInputAndInitFrom) {
  const std::string dir = test::TempDir("trajpred-vis");
  TrajPredConfig plain = Tiny(true);
  TrajPredictor(plain, 3).Save(dir + "/plain.pt");
  Infiller(InfillerConfig{}, 5).Save(dir + "/infiller.pt");
  TrajTrainOptions o;
  o.config = plain;
  o.config.visibility_input = true;
  o.out = dir + "/vis.pt";
  o.iterations = 2;
  o.batch = 2;
  o.seq_len = 60;
  o.lr = o.lr_final = 0.0;
  o.quiet = true;
  o.infiller = dir + "/infiller.pt";
  o.init_from = dir + "/plain.pt";
  o.occlusion_variants = 1;
  o.gap_min = 10, o.gap_max = 30;
  TrainTrajPredictor({Walk(3, 4)}, {}, o);
  const TrajPredictor vis = TrajPredictor::Load(o.out), base = TrajPredictor::Load(dir + "/plain.pt");
  EXPECT_TRUE(vis.config().visibility_input);
  EXPECT_EQ(vis.num_parameters(), base.num_parameters() + plain.mlp_hidden1);
  const MotionClip c = Walk(9, 3);
  TrajPredictOptions p;
  p.prior_mean = true;
  const Eigen::MatrixXd a = PredictTrajectory(base, c.pose_body, p).at(0).ego;
  EXPECT_LT((PredictTrajectory(vis, c.pose_body, p).at(0).ego - a).cwiseAbs().maxCoeff(), 1e-5);
  p.visible.assign(c.num_frames(), true);
  for (int t = 20; t < 50; ++t) p.visible[t] = false;
  // Random weights on a zero column: the flags only matter once the column is trained.
  const TrajPredictor fresh(o.config, 11);
  TrajPredictOptions all = p;
  all.visible.clear();
  EXPECT_GT((PredictTrajectory(fresh, c.pose_body, p).at(0).ego - PredictTrajectory(fresh, c.pose_body, all).at(0).ego)
                .cwiseAbs()
                .maxCoeff(),
            1e-6);
  p.visible.resize(5);
  EXPECT_THROW(PredictTrajectory(fresh, c.pose_body, p), Error);
  // Infilled input needs the visibility column; other sizes cannot start from the model.
  o.config.visibility_input = false;
  EXPECT_THROW(TrainTrajPredictor({Walk(3, 4)}, {}, o), Error);
  o.config = plain;
  o.config.visibility_input = true;
  o.config.latent = 4;
  o.out = dir + "/other.pt";
  EXPECT_THROW(TrainTrajPredictor({Walk(3, 4)}, {}, o), Error);
}

}  // namespace
}  // namespace glamr::nn

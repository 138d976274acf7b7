// The FID protocol (eval/fid.h): shrinkage, the reference normaliser, n/a below a minimum, and
// the properties the old definition (normalised by the scored ground truth) did not have.
#include "eval/fid.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "eval/kinetic.h"
#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/npy.h"
#include "src/motion/bvh.h"
#include "src/motion/procedural.h"
#include "src/motion/retarget.h"
#include "tests/test_util.h"

namespace glamr::eval {
namespace {

constexpr int kF = 72;

Eigen::MatrixXd Normal(int rows, int cols, uint64_t seed, double sd = 1.0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, sd);
  Eigen::MatrixXd x(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) x(i, j) = n(rng);
  return x;
}

// A reference with the given per-feature mean and std (identity correlation), in both spaces.
FidReference SyntheticReference(const Eigen::VectorXd& mean, const Eigen::VectorXd& sd) {
  FidReference r;
  r.path = "synthetic";
  r.num_windows = 1000;
  for (FidReferenceStats* s : {&r.world, &r.body}) {
    for (int f = 3; f < kF; ++f) s->kept.push_back(f);
    s->mean = mean;
    s->std = sd;
    s->cov = sd.array().square().matrix().asDiagonal();
  }
  return r;
}

const FidReference& CommittedReference() {
  static const FidReference r = LoadFidReference(std::string(GLAMR_SOURCE_DIR) + "/models/fid_reference.npz");
  return r;
}

// The world-space kinetic features of consecutive `window`-frame windows of a clip.
std::vector<Eigen::VectorXd> Windows(const MotionClip& c, int window, int stride, FidSpace space = FidSpace::kWorld) {
  const BodyPoser poser(DefaultBodyModel(), Eigen::VectorXd::Zero(DefaultBodyModel().num_betas()));
  std::vector<Eigen::VectorXd> out;
  for (int s = 0; s + window <= c.num_frames(); s += stride) out.push_back(ClipKineticFeatures(poser, c, s, s + window, space));
  return out;
}

// The same windows with the pose held at each window's first frame until its last frame, which
// snaps back to the truth: the last-pose baseline over a gap.
std::vector<Eigen::VectorXd> FrozenWindows(const MotionClip& c, int window, int stride) {
  const BodyPoser poser(DefaultBodyModel(), Eigen::VectorXd::Zero(DefaultBodyModel().num_betas()));
  std::vector<Eigen::VectorXd> out;
  for (int s = 0; s + window <= c.num_frames(); s += stride) {
    MotionClip w = c;
    w.trans = c.trans.middleRows(s, window);
    w.root_orient = c.root_orient.middleRows(s, window);
    w.pose_body = c.pose_body.middleRows(s, window);
    for (int t = 1; t + 1 < window; ++t) {
      w.trans.row(t) = w.trans.row(0);
      w.root_orient.row(t) = w.root_orient.row(0);
      w.pose_body.row(t) = w.pose_body.row(0);
    }
    out.push_back(ClipKineticFeatures(poser, w, 0, window, FidSpace::kWorld));
  }
  return out;
}

MotionClip Walk(uint64_t seed, double seconds, const std::string& gait = "walk", double speed = 1.0) {
  ProceduralMotionOptions o;
  o.seed = seed;
  o.duration_s = seconds;
  o.gait = gait;
  o.speed_scale = speed;
  return ProceduralMotion(o);
}

TEST(ShrunkCovariance, KeepsVariancesAndShrinksNoiseCovariances) {
  // Independent columns, few rows: the sample covariances are noise, so lambda is large.
  const Eigen::MatrixXd x = Normal(20, 30, 1);
  double lam = -1;
  const Eigen::MatrixXd s = ShrunkCovariance(x, &lam);
  const Eigen::MatrixXd c = x.rowwise() - x.colwise().mean();
  const Eigen::MatrixXd plain = c.transpose() * c / 19.0;
  EXPECT_GT(lam, 0.5);
  EXPECT_LE(lam, 1.0);
  EXPECT_NEAR((s.diagonal() - plain.diagonal()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(s(0, 1), (1 - lam) * plain(0, 1), 1e-12);
  // Columns that are multiples of one column v: every term of both sums carries the same factor,
  // so lambda = n / (n - 1)^3 sum_k (v_k^2 - mean v^2)^2 / var(v)^2 (v centred), by hand.
  const int n = 25;
  Eigen::VectorXd v = Normal(n, 1, 2).col(0);
  v.array() -= v.mean();
  Eigen::MatrixXd same(n, 4);
  for (int j = 0; j < 4; ++j) same.col(j) = (j + 1.0) * v;
  const double var = v.squaredNorm() / (n - 1.0);
  const double spread = (v.array().square() - v.array().square().mean()).square().sum();
  const double expected = n / std::pow(n - 1.0, 3) * spread / (var * var);
  double lam_same = -1;
  const Eigen::MatrixXd ss = ShrunkCovariance(same, &lam_same);
  EXPECT_NEAR(lam_same, expected, 1e-12);
  EXPECT_NEAR(ss(0, 3), (1 - expected) * 4.0 * var, 1e-12);
  // Many rows of strongly correlated columns: little to shrink.
  const Eigen::MatrixXd mix = Eigen::MatrixXd::Identity(10, 10) + Eigen::MatrixXd::Constant(10, 10, 0.8);
  double lam_many = -1;
  ShrunkCovariance(Normal(5000, 10, 3) * mix, &lam_many);
  EXPECT_LT(lam_many, 0.05);
  // A common rescaling leaves lambda alone; a column that barely varies changes nothing.
  double lam_scaled = -1;
  const Eigen::MatrixXd s2 = ShrunkCovariance(7.0 * x, &lam_scaled);
  EXPECT_NEAR(lam_scaled, lam, 1e-10);
  EXPECT_NEAR((s2 - 49.0 * s).norm() / s2.norm(), 0.0, 1e-10);
  Eigen::MatrixXd wider(20, 31);
  wider << x, 1e-7 * Normal(20, 1, 4);
  double lam_wider = -1;
  ShrunkCovariance(wider, &lam_wider);
  EXPECT_NEAR(lam_wider, lam, 1e-9);
  EXPECT_THROW(ShrunkCovariance(Eigen::MatrixXd::Zero(1, 3)), Error);
}

TEST(Fid, ReferenceUnitsByHandAndThePelvisDropped) {
  // Reference std 2 on every feature; pred is gt shifted by 1 raw unit on the kept features:
  // FID = 69 * (1/2)^2 in reference units and 69 in raw units (same covariances).
  const FidReference ref = SyntheticReference(Eigen::VectorXd::Zero(kF), Eigen::VectorXd::Constant(kF, 2.0));
  const Eigen::MatrixXd gt = Normal(400, kF, 4);
  Eigen::MatrixXd pred = gt.array() + 1.0;
  pred.leftCols(3).setConstant(1e6);  // the pelvis columns are not used at all
  const FidResult r = ComputeFid(pred, gt, ref, FidSpace::kWorld);
  EXPECT_EQ(r.features, 69);
  EXPECT_NEAR(r.fid, 69 * 0.25, 1e-6);
  EXPECT_NEAR(r.fid_raw, 69.0, 1e-6);
  EXPECT_TRUE(r.note.empty()) << r.note;
  EXPECT_EQ(r.shrink_pred, 0.0);
  EXPECT_NEAR(ComputeFid(gt, gt, ref, FidSpace::kWorld).fid, 0.0, 1e-6);
  // The reference mean cancels out of the difference.
  const FidReference shifted = SyntheticReference(Eigen::VectorXd::Constant(kF, 5.0), Eigen::VectorXd::Constant(kF, 2.0));
  EXPECT_NEAR(ComputeFid(pred, gt, shifted, FidSpace::kWorld).fid, r.fid, 1e-6);
  EXPECT_THROW(ComputeFid(Eigen::MatrixXd::Zero(20, 6), Eigen::MatrixXd::Zero(20, 6), ref, FidSpace::kWorld), Error);
}

TEST(Fid, NaBelowTheMinimumAndShrunkBelowTwiceTheFeatures) {
  const FidReference ref = SyntheticReference(Eigen::VectorXd::Zero(kF), Eigen::VectorXd::Ones(kF));
  const FidResult few = ComputeFid(Normal(9, kF, 5), Normal(40, kF, 6), ref, FidSpace::kWorld);
  EXPECT_TRUE(std::isnan(few.fid));
  EXPECT_TRUE(std::isnan(few.fid_raw));
  EXPECT_NE(few.note.find("FID n/a: 9 segments"), std::string::npos) << few.note;
  // 40 segments of 69 features: shrunk, said so, and close to the truth. Two sets drawn from
  // one unit Gaussian: the plain sample covariance (rank 39) would put them about 69 apart; the
  // shrunk estimate is far closer to the population value 0.
  const FidResult small = ComputeFid(Normal(40, kF, 7), Normal(40, kF, 8), ref, FidSpace::kWorld);
  EXPECT_TRUE(std::isfinite(small.fid));
  EXPECT_GT(small.shrink_pred, 0.5);
  EXPECT_NE(small.note.find("shrunk"), std::string::npos) << small.note;
  EXPECT_LT(small.fid, 15.0);
  // Enough segments: the plain estimate.
  const FidResult many = ComputeFid(Normal(300, kF, 9), Normal(300, kF, 10), ref, FidSpace::kWorld);
  EXPECT_EQ(many.shrink_pred, 0.0);
  EXPECT_TRUE(many.note.empty());
  Eigen::MatrixXd bad = Normal(40, kF, 11);
  bad(3, 10) = std::numeric_limits<double>::infinity();
  const FidResult nonfinite = ComputeFid(bad, Normal(40, kF, 12), ref, FidSpace::kWorld);
  EXPECT_TRUE(std::isnan(nonfinite.fid));
  EXPECT_NE(nonfinite.note.find("not finite"), std::string::npos);
}

TEST(FidReference, ComputedWrittenAndReadBack) {
  const std::vector<MotionClip> clips = {Walk(1, 120), Walk(2, 90, "jog")};
  const FidReference r = ComputeFidReference(clips, {}, DefaultBodyModel());
  EXPECT_EQ(r.num_windows, 120 + 90);  // 3600 / 30 + 2700 / 30
  EXPECT_EQ(r.num_clips, 2);
  ASSERT_EQ(r.world.kept.size(), 69u);
  EXPECT_EQ(r.world.kept.front(), 3);
  EXPECT_EQ(r.world.kept, FidKeptFeatures(FidSpace::kWorld));
  ASSERT_EQ(r.body.kept.size(), 60u);
  EXPECT_EQ(r.body.kept.front(), 12);
  // The stats are those of the windows.
  const Eigen::MatrixXd w = FidReferenceWindows(clips, {}, DefaultBodyModel(), FidSpace::kBody);
  ASSERT_EQ(w.rows(), 210);
  EXPECT_NEAR((r.body.mean - w.colwise().mean().transpose()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(r.body.std[10], std::sqrt((w.col(10).array() - w.col(10).mean()).square().mean()), 1e-12);
  EXPECT_LT(r.world.std.head(3).norm(), 1e-12);  // the pelvis, zero by construction
  EXPECT_LT(r.body.std.head(12).norm(), 1e-12);   // ... and in the body space its children too
  const std::string dir = test::TempDir("fid_reference");
  const std::string path = dir + "/ref.npz";
  FidReference with_prov = r;
  with_prov.provenance = "{\"source\": \"test\"}";
  WriteFidReference(with_prov, path);
  const FidReference back = LoadFidReference(path);
  EXPECT_EQ(back.num_windows, r.num_windows);
  EXPECT_EQ(back.world.kept, r.world.kept);
  EXPECT_EQ(back.body.kept, r.body.kept);
  EXPECT_EQ(back.provenance, with_prov.provenance);
  EXPECT_NEAR((back.world.cov - r.world.cov).norm(), 0.0, 1e-15);
  EXPECT_NEAR(FidToReference(w, back, FidSpace::kBody), 0.0, 1e-4);  // the windows against their own Gaussian
  EXPECT_GT(FidToReference(w.topRows(120), back, FidSpace::kBody), 0.1);  // the walks alone are not the mixture
  // Errors name the file and member.
  NpzMap m = ReadNpz(path);
  m.erase("world_std");
  WriteNpz(dir + "/missing.npz", m);
  EXPECT_NE(test::ErrorOf([&] { LoadFidReference(dir + "/missing.npz"); }).find("missing.npz: member 'world_std' is missing"),
            std::string::npos);
  m = ReadNpz(path);
  std::vector<double> sd = m["body_std"].As<double>();
  sd[20] = 0.0;
  m["body_std"] = NdArray::From<double>({kF}, sd);
  WriteNpz(dir + "/flat.npz", m);
  EXPECT_NE(test::ErrorOf([&] { LoadFidReference(dir + "/flat.npz"); }).find("feature 20 (joint 6) of the body space does not vary"),
            std::string::npos);
  EXPECT_THROW(ComputeFidReference({Walk(3, 0.5)}, {}, DefaultBodyModel()), Error);  // 15 frames: no window
}

TEST(FidCommittedReference, IsLargeVariedAndSane) {
  const FidReference& r = CommittedReference();
  EXPECT_GE(r.num_windows, 2000);
  EXPECT_GE(r.num_clips, 200);
  EXPECT_EQ(r.window, 30);
  EXPECT_EQ(r.world.kept.size(), 69u);
  EXPECT_EQ(r.body.kept.size(), 60u);
  EXPECT_NE(r.provenance.find("train"), std::string::npos);
  // Hands move faster than the spine relative to the pelvis (mean squared horizontal speed).
  EXPECT_GT(r.world.mean[3 * 20], 3 * r.world.mean[3 * 3]);
}

// A benchmark of one procedural walker: 40 segments of 30 frames, some of whose features
// (neck, head, collars) barely vary. Predictions: another walk.
struct WalkerBench {
  Eigen::MatrixXd gt, pred, frozen;
};
WalkerBench MakeWalkerBench() {
  WalkerBench b;
  const MotionClip truth = Walk(11, 41, "walk");
  const MotionClip other = Walk(12, 41, "walk", 1.15);
  b.gt = StackFeatures(Windows(truth, 30, 30));
  b.pred = StackFeatures(Windows(other, 30, 30));
  b.frozen = StackFeatures(FrozenWindows(truth, 30, 30));
  return b;
}

TEST(FidCommittedReference, GroundTruthThatBarelyVariesGivesAnOrdinaryValue) {
  const WalkerBench b = MakeWalkerBench();
  ASSERT_EQ(b.gt.rows(), 41);
  // The truth's spread around its mean shrunk 10^4 times: every true feature barely varies.
  const Eigen::RowVectorXd mean = b.gt.colwise().mean();
  const Eigen::MatrixXd barely = (1e-4 * (b.gt.rowwise() - mean)).rowwise() + mean;
  const FidResult r = ComputeFid(b.pred, barely, CommittedReference(), FidSpace::kWorld);
  EXPECT_TRUE(std::isfinite(r.fid));
  EXPECT_GT(r.fid, 0.01);
  EXPECT_LT(r.fid, 1000.0);
  EXPECT_TRUE(std::isfinite(r.fid_raw));
  // ... and of the size of the value against the varying truth.
  const FidResult varying = ComputeFid(b.pred, b.gt, CommittedReference(), FidSpace::kWorld);
  EXPECT_LT(r.fid, 3 * varying.fid + 10);
}

TEST(FidCommittedReference, ValueUnchangedWhenATrueColumnIsMadeConstant) {
  const WalkerBench b = MakeWalkerBench();
  // Each true feature in turn is made to barely vary (1e-6 of its spread, as the neck of a
  // procedural walker does), then exactly constant: FID may not move (the normaliser is the
  // fixed reference, not the truth's own spread).
  for (int f : {9, 36, 45, 60, 71}) {
    SCOPED_TRACE(f);
    const double mean = b.gt.col(f).mean();
    Eigen::MatrixXd barely = b.gt, flat = b.gt;
    barely.col(f) = (1e-6 * (b.gt.col(f).array() - mean) + mean).matrix();
    flat.col(f).setConstant(mean);
    const double f_barely = ComputeFid(b.pred, barely, CommittedReference(), FidSpace::kWorld).fid;
    const double f_flat = ComputeFid(b.pred, flat, CommittedReference(), FidSpace::kWorld).fid;
    ASSERT_TRUE(std::isfinite(f_barely));
    EXPECT_NEAR(f_flat, f_barely, 1e-6 * f_barely + 1e-9);
  }
}

TEST(FidCommittedReference, AFrozenPoseScoresWorseThanAMovingSample) {
  const WalkerBench b = MakeWalkerBench();
  const double moving = ComputeFid(b.pred, b.gt, CommittedReference(), FidSpace::kWorld).fid;
  const double frozen = ComputeFid(b.frozen, b.gt, CommittedReference(), FidSpace::kWorld).fid;
  EXPECT_GT(frozen, moving);
  EXPECT_GT(frozen, 2 * moving);
}

// The same on real motion: CMU walks (subject 07) retargeted, as truth and as a moving sample.
TEST(FidCommittedReference, AFrozenPoseScoresWorseThanRealMotion) {
  std::string dir;
  GLAMR_REQUIRE_SHARED("mocap/cmu/bvh/07", dir);
  auto load = [&](const std::vector<const char*>& files) {
    std::vector<Eigen::VectorXd> moving, frozen;
    for (const char* f : files) {
      const std::string path = dir + "/" + f;
      if (!std::filesystem::exists(path)) continue;
      const SourceMotion m = ReadBvh(path);
      const MotionClip c = Retarget(m, DetectMapping(m)).clip;
      for (const auto& v : Windows(c, 30, 10)) moving.push_back(v);
      for (const auto& v : FrozenWindows(c, 30, 10)) frozen.push_back(v);
    }
    return std::make_pair(moving, frozen);
  };
  const auto truth = load({"07_01.bvh", "07_02.bvh", "07_03.bvh", "07_04.bvh", "07_05.bvh", "07_06.bvh"});
  const auto sample = load({"07_07.bvh", "07_08.bvh", "07_09.bvh", "07_10.bvh", "07_11.bvh", "07_12.bvh"});
  ASSERT_GE(truth.first.size(), 20u);
  ASSERT_GE(sample.first.size(), 20u);
  const Eigen::MatrixXd gt = StackFeatures(truth.first);
  const double moving = ComputeFid(StackFeatures(sample.first), gt, CommittedReference(), FidSpace::kWorld).fid;
  const double frozen = ComputeFid(StackFeatures(truth.second), gt, CommittedReference(), FidSpace::kWorld).fid;
  EXPECT_GT(frozen, moving) << "moving " << moving << ", frozen " << frozen;
}

}  // namespace
}  // namespace glamr::eval

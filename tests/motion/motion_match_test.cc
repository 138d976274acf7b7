#include "src/motion/motion_match.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "src/core/error.h"
#include "src/core/rotation.h"
#include "src/motion/ego_trajectory.h"
#include "src/motion/resample.h"

namespace glamr {
namespace {

// A periodic body motion: every joint swings at `freq` (radians a frame) with its own phase.
Eigen::MatrixXd Swing(int frames, double freq, double phase, double amp = 0.4) {
  Eigen::MatrixXd p(frames, 69);
  for (int t = 0; t < frames; ++t)
    for (int k = 0; k < 69; ++k) p(t, k) = amp * std::sin(freq * t + phase + 0.7 * k) * (k % 3 == 0 ? 1.0 : 0.3);
  return p;
}

MotionClip Clip(const Eigen::MatrixXd& pose, const std::string& name) {
  MotionClip c;
  c.name = name;
  c.pose_body = pose;
  c.trans = Eigen::MatrixXd::Zero(pose.rows(), 3);
  c.root_orient = Eigen::MatrixXd::Zero(pose.rows(), 3);
  return c;
}

// Library: three motion types, each swinging at its own rate.
std::vector<MotionClip> Library() {
  return {Clip(Swing(400, 0.05, 0.0), "slow"), Clip(Swing(400, 0.12, 1.0), "medium"), Clip(Swing(400, 0.25, 2.0), "fast")};
}

std::vector<bool> Gap(int T, int a, int b) {
  std::vector<bool> v(static_cast<size_t>(T), true);
  for (int t = a; t < b; ++t) v[static_cast<size_t>(t)] = false;
  return v;
}

double MeanAbsError(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y, int a, int b) {
  return (x.middleRows(a, b - a) - y.middleRows(a, b - a)).cwiseAbs().mean();
}

TEST(MotionMatch, FillsAGapWithTheMotionThatFitsItsEnds) {
  MotionMatchBuildOptions bo;
  bo.mirror = false;
  const MotionMatchDatabase db = MotionMatchDatabase::Build(Library(), bo);
  EXPECT_EQ(db.num_frames(), 1200);
  EXPECT_EQ(db.num_sequences(), 3);
  // The medium motion at another phase than the library's, with a 60-frame gap.
  const int T = 150, a = 40, b = 100;
  const Eigen::MatrixXd truth = Swing(T, 0.12, 2.5);
  const std::vector<bool> vis = Gap(T, a, b);
  MotionMatchOptions o;
  o.num_samples = 2;
  const std::vector<MotionMatch> m = FindMotionMatches(db, truth, vis, a, b, o);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].sequence, 1);  // the medium clip
  EXPECT_EQ(m[0].length, b - a);  // the same pace: no warp
  EXPECT_LE(m[0].cost, m[1].cost);
  EXPECT_NEAR(m[0].cost, 0.0, 1e-3);
  EXPECT_GE(std::abs(m[0].start - m[1].start), o.min_separation);

  const std::vector<Eigen::MatrixXd> s = MotionMatchInfill(db, truth, vis, o);
  ASSERT_EQ(s.size(), 2u);
  const Eigen::MatrixXd slerp = SlerpInfill(truth, vis);
  EXPECT_LT(MeanAbsError(s[0], truth, a, b), 0.02);
  EXPECT_GT(MeanAbsError(slerp, truth, a, b), 0.1);
  for (int t = 0; t < T; ++t) {
    if (vis[static_cast<size_t>(t)]) {
      EXPECT_EQ(s[0].row(t), truth.row(t)) << t;
    }
  }
  // The filled frames join the visible ones without a jump.
  EXPECT_LT((s[1].row(a) - truth.row(a - 1)).cwiseAbs().maxCoeff(), 0.1);
  EXPECT_LT((s[1].row(b - 1) - truth.row(b)).cwiseAbs().maxCoeff(), 0.1);
}

TEST(MotionMatch, FindsTheLibraryMotionAtAnotherPace) {
  MotionMatchBuildOptions bo;
  bo.mirror = false;
  const MotionMatchDatabase db = MotionMatchDatabase::Build(Library(), bo);
  // The medium motion, 1.25 times as fast: the library stretch is 1.25 times the gap.
  const int T = 160, a = 50, b = 110;
  const Eigen::MatrixXd truth = Swing(T, 0.15, 0.3);
  MotionMatchOptions o;
  o.num_samples = 1;
  const std::vector<MotionMatch> m = FindMotionMatches(db, truth, Gap(T, a, b), a, b, o);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].sequence, 1);
  EXPECT_EQ(m[0].length, 75);
  const Eigen::MatrixXd s = MotionMatchInfill(db, truth, Gap(T, a, b), o).at(0);
  EXPECT_LT(MeanAbsError(s, truth, a, b), 0.03);
  o.warps = {1.0};  // without the warp the pace is wrong
  EXPECT_GT(MeanAbsError(MotionMatchInfill(db, truth, Gap(T, a, b), o).at(0), truth, a, b), 2 * MeanAbsError(s, truth, a, b));
}

TEST(MotionMatch, NeverReadsOccludedRowsAndIsDeterministic) {
  const MotionMatchDatabase db = MotionMatchDatabase::Build(Library());
  EXPECT_EQ(db.num_sequences(), 6);  // with the mirrors
  const int T = 120;
  const Eigen::MatrixXd truth = Swing(T, 0.25, 0.4);
  std::vector<bool> vis = Gap(T, 20, 50);
  for (int t = 80; t < 95; ++t) vis[static_cast<size_t>(t)] = false;
  Eigen::MatrixXd hidden = truth, garbage = truth;
  for (int t = 0; t < T; ++t)
    if (!vis[static_cast<size_t>(t)]) hidden.row(t).setZero(), garbage.row(t).setConstant(std::numeric_limits<double>::quiet_NaN());
  MotionMatchOptions o;
  o.num_samples = 3;
  const std::vector<Eigen::MatrixXd> x = MotionMatchInfill(db, hidden, vis, o);
  const std::vector<Eigen::MatrixXd> y = MotionMatchInfill(db, garbage, vis, o);
  ASSERT_EQ(x.size(), 3u);
  for (size_t i = 0; i < x.size(); ++i) {
    EXPECT_TRUE(x[i].allFinite());
    EXPECT_EQ(x[i], y[i]);
  }
  EXPECT_GT((x[0] - x[1]).cwiseAbs().maxCoeff(), 1e-6);  // different matches, different samples
  EXPECT_EQ(MotionMatchInfill(db, hidden, vis, o)[2], x[2]);
  for (int threads : {1, 4}) {  // the scan's threads do not change the answer
    o.threads = threads;
    EXPECT_EQ(MotionMatchInfill(db, hidden, vis, o), x) << threads << " threads";
  }
  o.threads = 2;
  o.context_offsets = {9, 0, 5, 2, 2};  // order and repeats do not matter
  EXPECT_EQ(MotionMatchInfill(db, hidden, vis, o), x);
  // Nor do the build's threads: the same features, steps and samples. An empty clip is left out
  // whichever thread meets it; 20 more clips (80 sequences with the mirrors) make several of the
  // covariance's blocks of 32.
  std::vector<MotionClip> lib = Library();
  lib.insert(lib.begin() + 1, Clip(Eigen::MatrixXd(0, 69), "empty"));
  for (int k = 0; k < 20; ++k) lib.push_back(Clip(Swing(60 + k, 0.02 * (k + 1), 0.3 * k), "extra" + std::to_string(k)));
  const MotionMatchDatabase one = MotionMatchDatabase::Build(lib, MotionMatchBuildOptions{.threads = 1});
  const std::vector<Eigen::MatrixXd> from_one = MotionMatchInfill(one, hidden, vis, o);
  for (int threads : {2, 3, 7}) {
    const MotionMatchDatabase many = MotionMatchDatabase::Build(lib, MotionMatchBuildOptions{.threads = threads});
    ASSERT_EQ(many.num_sequences(), one.num_sequences());
    ASSERT_EQ(one.num_sequences(), 46);  // 23 clips with frames, each with its mirror
    EXPECT_EQ(many.features(), one.features()) << threads << " threads";
    for (int q = 0; q < one.num_sequences(); ++q) {
      EXPECT_EQ(many.SequenceStart(q), one.SequenceStart(q));
      EXPECT_EQ(many.Pose(q, 7), one.Pose(q, 7));
      EXPECT_EQ(many.Step(q, 9), one.Step(q, 9));
    }
    EXPECT_EQ(MotionMatchInfill(many, hidden, vis, o), from_one) << threads << " threads";
  }
}

TEST(MotionMatch, EndsAndEdgeCases) {
  MotionMatchBuildOptions bo;
  bo.mirror = false;
  bo.feature = MotionMatchBuildOptions::Feature::kRotations;
  const MotionMatchDatabase db = MotionMatchDatabase::Build(Library(), bo);
  const int T = 100;
  const Eigen::MatrixXd truth = Swing(T, 0.05, 0.8);
  MotionMatchOptions o;
  o.num_samples = 2;
  // A gap at the start is matched on the frames after it alone, one at the end on those before.
  for (const auto& [a, b] : {std::pair{0, 30}, std::pair{70, 100}}) {
    const std::vector<MotionMatch> m = FindMotionMatches(db, truth, Gap(T, a, b), a, b, o);
    ASSERT_EQ(m.size(), 2u);
    EXPECT_EQ(m[0].sequence, 0);
    EXPECT_LT(MeanAbsError(MotionMatchInfill(db, truth, Gap(T, a, b), o)[0], truth, a, b), 0.05);
  }
  // Nothing visible: slerp's answer (zeros).
  EXPECT_EQ(MotionMatchInfill(db, truth, std::vector<bool>(T, false), o)[0], SlerpInfill(truth, std::vector<bool>(T, false)));
  // A gap longer than every library clip: slerp there.
  const Eigen::MatrixXd long_seq = Swing(700, 0.05, 0.0);
  const std::vector<bool> lv = Gap(700, 100, 600);
  EXPECT_TRUE(FindMotionMatches(db, long_seq, lv, 100, 600, o).empty());
  EXPECT_EQ(MotionMatchInfill(db, long_seq, lv, o)[1], SlerpInfill(long_seq, lv));
  // More samples than places: the best ones again, in turn.
  o.num_samples = 40;
  o.min_separation = 100;
  const std::vector<MotionMatch> few = FindMotionMatches(db, truth, Gap(T, 40, 60), 40, 60, o);
  EXPECT_GE(few.size(), 3u);
  EXPECT_LT(few.size(), 40u);
  EXPECT_EQ(MotionMatchInfill(db, truth, Gap(T, 40, 60), o).size(), 40u);
}

TEST(MotionMatch, PoolGivesMedoidsOfTheBestMatches) {
  const MotionMatchDatabase db = MotionMatchDatabase::Build(Library());
  const int T = 150, a = 40, b = 100;
  const Eigen::MatrixXd truth = Swing(T, 0.12, 2.5);
  MotionMatchOptions o;
  o.num_samples = 3;
  o.pool = 12;
  const std::vector<MotionMatch> m = FindMotionMatches(db, truth, Gap(T, a, b), a, b, o);
  ASSERT_EQ(m.size(), 3u);
  o.pool = 0;
  o.num_samples = 12;
  const std::vector<MotionMatch> best = FindMotionMatches(db, truth, Gap(T, a, b), a, b, o);
  for (const MotionMatch& x : m) {
    bool found = false;
    for (const MotionMatch& y : best) found = found || (x.sequence == y.sequence && x.start == y.start && x.length == y.length);
    EXPECT_TRUE(found) << "a medoid that is not one of the 12 best matches";
  }
}

TEST(MotionMatch, LongGapsMayChangeMotionInTwoParts) {
  MotionMatchBuildOptions bo;
  bo.mirror = false;
  const MotionMatchDatabase db = MotionMatchDatabase::Build(Library(), bo);
  // Slow swinging before the gap, fast after it: no library clip holds both.
  const int T = 200, a = 40, b = 160;
  Eigen::MatrixXd truth = Swing(T, 0.05, 0.3);
  truth.bottomRows(100) = Swing(100, 0.25, 1.1);
  const std::vector<bool> vis = Gap(T, a, b);
  MotionMatchOptions o;
  o.num_samples = 3;
  o.split_min_gap = 0;
  const std::vector<Eigen::MatrixXd> one = MotionMatchInfill(db, truth, vis, o);
  o.split_min_gap = 30;
  const std::vector<Eigen::MatrixXd> two = MotionMatchInfill(db, truth, vis, o);
  ASSERT_EQ(two.size(), 3u);
  EXPECT_LT(MeanAbsError(two[0], truth, a, b), 0.6 * MeanAbsError(one[0], truth, a, b));
  // The first part continues the slow motion, the second leads into the fast one.
  EXPECT_LT(MeanAbsError(two[0], truth, a, a + 20), 0.05);
  EXPECT_LT(MeanAbsError(two[0], truth, b - 20, b), 0.05);
  // No part serves two samples.
  EXPECT_GT((two[0] - two[1]).middleRows(a, 20).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_GT((two[0] - two[1]).middleRows(b - 20, 20).cwiseAbs().maxCoeff(), 1e-6);
  // Shorter than split_min_gap: single matches only.
  o.split_min_gap = 121;
  EXPECT_EQ(MotionMatchInfill(db, truth, vis, o)[0], one[0]);
}

TEST(MotionMatch, BodyPartsAreMatchedEachOnItsOwn) {
  // Library: legs and arms swing at different rates in different clips; the query has the legs
  // of one and the arms of another, which no clip holds together.
  auto mix = [](int T, double leg_freq, double arm_freq, double phase) {
    const Eigen::MatrixXd legs = Swing(T, leg_freq, phase), arms = Swing(T, arm_freq, phase + 0.5);
    Eigen::MatrixXd p = arms;
    for (int j : {0, 1, 3, 4, 6, 7, 9, 10}) p.middleCols(3 * j, 3) = legs.middleCols(3 * j, 3);
    return p;
  };
  MotionMatchBuildOptions bo;
  bo.mirror = false;
  bo.body_parts = true;
  const MotionMatchDatabase db = MotionMatchDatabase::Build({Clip(mix(400, 0.05, 0.05, 0.0), "a"), Clip(mix(400, 0.25, 0.25, 1.0), "b")}, bo);
  ASSERT_EQ(db.num_parts(), 3);
  EXPECT_EQ(db.PartJoints(1), (std::vector<int>{0, 1, 3, 4, 6, 7, 9, 10}));
  EXPECT_EQ(db.PartJoints(0).size() , 23u);
  EXPECT_EQ(db.PartJoints(2).size(), 15u);
  const int T = 150, a = 40, b = 100;
  const Eigen::MatrixXd truth = mix(T, 0.05, 0.25, 2.0);
  const std::vector<bool> vis = Gap(T, a, b);
  MotionMatchOptions o;
  o.num_samples = 1;
  const double whole = MeanAbsError(MotionMatchInfill(db, truth, vis, o)[0], truth, a, b);
  o.body_parts = true;
  const double parts = MeanAbsError(MotionMatchInfill(db, truth, vis, o)[0], truth, a, b);
  EXPECT_LT(parts, 0.02);
  EXPECT_GT(whole, 3 * parts);
  MotionMatchBuildOptions plain = bo;
  plain.body_parts = false;
  EXPECT_THROW(MotionMatchInfill(MotionMatchDatabase::Build(Library(), plain), truth, vis, o), Error);
}

TEST(MotionMatch, RelativeContextFindsTheSameMotionPosedDifferently) {
  // Clip 0 swings like the query but every joint is held a little further (0.08 rad an axis); clip 1 (short, so
  // that clip 0's stretches are among the cheapest 200 a sample that get re-ranked) swings
  // slowly round the query's own pose.
  Eigen::MatrixXd offset = Swing(400, 0.12, 1.0);
  offset.array() += 0.08;
  MotionMatchBuildOptions bo;
  bo.mirror = false;
  const MotionMatchDatabase db = MotionMatchDatabase::Build({Clip(offset, "offset"), Clip(Swing(100, 0.04, 0.0, 0.15), "slow")}, bo);
  const int T = 150, a = 40, b = 100;
  const Eigen::MatrixXd truth = Swing(T, 0.12, 2.5);
  const std::vector<bool> vis = Gap(T, a, b);
  MotionMatchOptions o;
  o.num_samples = 1;
  o.split_min_gap = 0;
  o.relative_context = 0;
  const std::vector<MotionMatch> absolute = FindMotionMatches(db, truth, vis, a, b, o);
  const double e_abs = MeanAbsError(MotionMatchInfill(db, truth, vis, o)[0], truth, a, b);
  o.relative_context = 1;
  const std::vector<MotionMatch> relative = FindMotionMatches(db, truth, vis, a, b, o);
  const double e_rel = MeanAbsError(MotionMatchInfill(db, truth, vis, o)[0], truth, a, b);
  ASSERT_EQ(absolute.size(), 1u);
  ASSERT_EQ(relative.size(), 1u);
  EXPECT_EQ(absolute[0].sequence, 1) << "the poses alone pick the slow clip";
  EXPECT_EQ(relative[0].sequence, 0) << "the motion relative to the gap's ends picks the offset clip";
  EXPECT_LT(e_rel, 0.5 * e_abs) << e_rel << " " << e_abs;
}

TEST(MotionMatch, BadInputIsRefused) {
  EXPECT_THROW(MotionMatchDatabase::Build({}), Error);
  EXPECT_THROW(MotionMatchDatabase::Build({Clip(Eigen::MatrixXd::Zero(10, 63), "short")}), Error);
  try {
    MotionMatchDatabase::Build({Clip(Eigen::MatrixXd::Zero(10, 63), "cmu/01/01_01")});
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cmu/01/01_01"), std::string::npos) << e.what();
  }
  MotionMatchBuildOptions bo;
  bo.feature_dims = 0;
  EXPECT_THROW(MotionMatchDatabase::Build(Library(), bo), Error);
  const MotionMatchDatabase db = MotionMatchDatabase::Build(Library());
  EXPECT_THROW(MotionMatchInfill(db, Eigen::MatrixXd::Zero(10, 60), std::vector<bool>(10, true), {}), Error);
  EXPECT_THROW(MotionMatchInfill(db, Eigen::MatrixXd::Zero(10, 69), std::vector<bool>(9, true), {}), Error);
  EXPECT_THROW(FindMotionMatches(db, Eigen::MatrixXd::Zero(10, 69), std::vector<bool>(10, true), 5, 3, {}), Error);
  const std::vector<bool> gap = Gap(40, 10, 20);
  for (const auto& bad : std::vector<std::function<void(MotionMatchOptions&)>>{
           [](MotionMatchOptions& o) { o.context_offsets = {0, -1}; },  // would read the gap
           [](MotionMatchOptions& o) { o.warps = {}; }, [](MotionMatchOptions& o) { o.warps = {1.0, 0.0}; },
           [](MotionMatchOptions& o) { o.min_separation = 0; }, [](MotionMatchOptions& o) { o.split_weight = -1; }}) {
    MotionMatchOptions o;
    bad(o);
    EXPECT_THROW(MotionMatchInfill(db, Swing(40, 0.1, 0.0), gap, o), Error);
  }
}

// A clip whose root walks at `speed` (m/s, 30 fps) along its heading, which turns by `turn`
// radians a frame.
MotionClip Walker(const Eigen::MatrixXd& pose, const std::string& name, double speed, double turn) {
  MotionClip c = Clip(pose, name);
  const Eigen::Matrix3d B = rot::QuatToMatrix<double>(BaseOrientation());
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  for (int t = 0; t < pose.rows(); ++t) {
    const double phi = turn * t;
    if (t > 0) xy += speed / 30.0 * Eigen::Vector2d(std::cos(phi - turn), std::sin(phi - turn));
    c.trans.row(t) << xy.x(), xy.y(), 0.9;
    const Eigen::AngleAxisd aa(Eigen::AngleAxisd(phi, Eigen::Vector3d::UnitZ()).toRotationMatrix() * B);
    c.root_orient.row(t) = (aa.angle() * aa.axis()).transpose();
  }
  return c;
}

TEST(MotionMatch, TrajectoryTravelsAsTheLibraryMotionThatMovesLikeTheBody) {
  const std::vector<MotionClip> lib = {Walker(Swing(400, 0.05, 0.0), "slow walk", 0.6, 0.0),
                                       Walker(Swing(400, 0.12, 1.0), "turning run", 1.8, 0.01),
                                       Walker(Swing(400, 0.25, 2.0), "standing", 0.0, 0.0)};
  const MotionMatchDatabase db = MotionMatchDatabase::Build(lib);
  ASSERT_TRUE(db.has_trajectory());
  // Mirrored sequences step mirrored: same forward step, sideways step and turn negated.
  EXPECT_NEAR(db.Step(2, 100).x(), db.Step(3, 100).x(), 1e-6);
  EXPECT_NEAR(db.Step(3, 100).z(), -0.01, 1e-5);
  MotionMatchTrajectoryOptions o;
  const int T = 150;
  auto mean_step = [&](const Eigen::MatrixXd& pose) {
    const Eigen::MatrixXd s = MotionMatchTrajectory(db, pose, o);
    EXPECT_EQ(s.rows(), T);
    EXPECT_EQ(s.row(0).cwiseAbs().maxCoeff(), 0.0);
    return Eigen::Vector3d(s.bottomRows(T - 1).colwise().mean().transpose());
  };
  // The run's motion at another phase: its speed (0.06 m a frame) and turn.
  const Eigen::Vector3d run = mean_step(Swing(T, 0.12, 2.5));
  EXPECT_NEAR(run.x(), 0.06, 0.004);
  EXPECT_NEAR(run.y(), 0.0, 0.003);
  EXPECT_NEAR(run.z(), 0.01, 0.001);
  // The same motion 1.2 times as fast covers 1.2 times the ground a frame.
  const Eigen::Vector3d faster = mean_step(Swing(T, 0.12 * 1.2, 2.5));
  EXPECT_NEAR(faster.x() / run.x(), 1.2, 0.08);
  // A slow motion pins its pace less (the poses change little over a window): within 20 %.
  EXPECT_NEAR(mean_step(Swing(T, 0.05, 1.3)).x(), 0.02, 0.004);
  EXPECT_NEAR(mean_step(Swing(T, 0.25, 0.4)).norm(), 0.0, 1e-4);
  // A sequence shorter than two windows is matched in windows of half its length.
  EXPECT_NEAR(MotionMatchTrajectory(db, Swing(20, 0.12, 2.5), o).bottomRows(19).col(0).mean(), 0.06, 0.006);

  // Clips without a root trajectory, and bad options, are refused.
  std::vector<MotionClip> bare = lib;
  bare[1].trans.resize(0, 3);
  EXPECT_FALSE(MotionMatchDatabase::Build(bare).has_trajectory());
  EXPECT_THROW(MotionMatchTrajectory(MotionMatchDatabase::Build(bare), Swing(T, 0.12, 2.5), o), Error);
  o.window = 1;
  EXPECT_THROW(MotionMatchTrajectory(db, Swing(T, 0.12, 2.5), o), Error);
  o.window = 30;
  EXPECT_THROW(MotionMatchTrajectory(db, Eigen::MatrixXd::Zero(T, 66), o), Error);
}

}  // namespace
}  // namespace glamr

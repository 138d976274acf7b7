#include "eval/infiller_eval.h"

#include <gtest/gtest.h>

#include <cmath>

#include "src/core/error.h"
#include "tests/test_util.h"

namespace glamr::eval {
namespace {

// One body-pose joint angle (left knee flexion) changing linearly in time, the rest still:
// slerp of the axis-angle rows recovers it exactly, holding the last pose does not.
MotionClip LinearClip(int T, const std::string& name) {
  MotionClip c;
  c.name = name;
  c.trans = Eigen::MatrixXd::Zero(T, 3);
  c.root_orient = Eigen::MatrixXd::Zero(T, 3);
  c.pose_body = Eigen::MatrixXd::Zero(T, 69);
  for (int t = 0; t < T; ++t) c.pose_body(t, 3 * 3) = 1.2 * t / (T - 1);  // joint 4 (L_knee), x axis
  c.betas = Eigen::VectorXd::Zero(10);
  return c;
}

// Knees and elbows turning at a constant 1.2 rad/s about x (a gap of up to 60 frames turns
// them under pi, so slerp follows exactly).
MotionClip FastLinearClip(int T, const std::string& name) {
  MotionClip c = LinearClip(T, name);
  for (int t = 0; t < T; ++t)
    for (int j : {4, 5, 18, 19}) c.pose_body(t, 3 * (j - 1)) = 0.04 * t;
  return c;
}

TEST(InfillerEval, BaselinesOnALinearMotionAndOcclusionCounts) {
  const nn::Infiller untrained(nn::InfillerConfig{}, 3);
  const std::vector<MotionClip> clips = {LinearClip(300, "a"), LinearClip(650, "b"), LinearClip(120, "short")};
  InfillerEvalOptions o;
  o.min_gap = 20;
  o.max_gap = 60;
  o.num_samples = 2;
  const InfillerEvalResult r = EvaluateInfiller(untrained, clips, o);
  EXPECT_EQ(r.windows, 3);  // 1 + 2 windows of 300 frames; the short clip has none
  EXPECT_EQ(r.clips_used, 2);
  EXPECT_GE(r.infilled_frames, 3 * 20);
  EXPECT_LE(r.infilled_frames, 3 * 60);
  ASSERT_EQ(r.methods.size(), 4u);
  EXPECT_LT(r.methods[2].pa_mpjpe_mm, 1e-6) << r.methods[2].method;  // slerp
  EXPECT_GT(r.methods[3].pa_mpjpe_mm, 1.0) << r.methods[3].method;   // last pose
  EXPECT_TRUE(std::isfinite(r.methods[0].pa_mpjpe_mm));

  // More occlusions a window: each window scored that many times with its own gap; the first
  // occlusion of each window is the single-occlusion protocol's.
  o.occlusions_per_window = 4;
  const InfillerEvalResult r4 = EvaluateInfiller(untrained, clips, o);
  EXPECT_EQ(r4.windows, 12);
  EXPECT_EQ(r4.clips_used, 2);
  EXPECT_LT(r4.methods[2].pa_mpjpe_mm, 1e-6);
  o.occlusions_per_window = 1;
  o.max_windows = 1;
  const InfillerEvalResult first = EvaluateInfiller(untrained, clips, o);
  o.occlusions_per_window = 4;
  o.max_windows = 1;
  const InfillerEvalResult first4 = EvaluateInfiller(untrained, clips, o);
  EXPECT_EQ(first.infilled_frames, first4.infilled_frames);
  EXPECT_DOUBLE_EQ(first.methods[3].pa_mpjpe_mm, first4.methods[3].pa_mpjpe_mm);
}

// FID against the committed reference: slerp reproduces a linear motion exactly (FID ~0),
// holding the last pose freezes it (worse); with 3 gaps FID is n/a and says why.
TEST(InfillerEval, FidAgainstTheReferenceRanksAFrozenPoseBelowTheExactMotion) {
  const nn::Infiller untrained(nn::InfillerConfig{}, 3);
  const std::vector<MotionClip> clips = {FastLinearClip(300, "a"), FastLinearClip(650, "b")};
  InfillerEvalOptions o;
  o.min_gap = 20;
  o.max_gap = 60;
  o.num_samples = 2;
  const InfillerEvalResult none = EvaluateInfiller(untrained, clips, o);
  EXPECT_TRUE(std::isnan(none.methods[2].fid));
  EXPECT_NE(none.methods[2].fid_note.find("no FID reference"), std::string::npos);
  o.fid_reference = std::make_shared<const FidReference>(LoadFidReference(std::string(GLAMR_SOURCE_DIR) + "/models/fid_reference.npz"));
  const InfillerEvalResult few = EvaluateInfiller(untrained, clips, o);
  EXPECT_TRUE(std::isnan(few.methods[2].fid));
  EXPECT_NE(few.methods[2].fid_note.find("FID n/a: 3 segments"), std::string::npos) << few.methods[2].fid_note;
  o.occlusions_per_window = 5;
  const InfillerEvalResult r = EvaluateInfiller(untrained, clips, o);
  ASSERT_EQ(r.windows, 15);
  const double slerp = r.methods[2].fid, last = r.methods[3].fid;
  EXPECT_NEAR(slerp, 0.0, 2 * 60 * 1e-5 + 1e-6);
  EXPECT_NEAR(r.methods[2].fid_raw, 0.0, 2 * 60 * 1e-5 + 1e-6);
  EXPECT_GT(last, slerp + 0.1);  // about 0.5: only the four turning joints differ
  EXPECT_NE(r.methods[3].fid_note.find("shrunk"), std::string::npos) << r.methods[3].fid_note;
  const MetricTable t = InfillerEvalTable({{"gaps", r}}, "t", o.fid_reference.get());
  ASSERT_FALSE(t.notes.empty());
  EXPECT_NE(t.notes[0].find("fid_reference.npz"), std::string::npos);
  EXPECT_GE(t.ColumnIndex("fid_raw"), 0);
}

// Motion measures: a held pose does not move (speed ratio 0); slerp of a constant-speed motion
// moves at the truth's speed (ratio 1); one sample has no diversity, two differ; the speed
// ratio and APD appear in the table, unranked and ranked as they should.
TEST(InfillerEval, SpeedRatioDiversityAndFootSliding) {
  const nn::Infiller untrained(nn::InfillerConfig{}, 3);
  const std::vector<MotionClip> clips = {FastLinearClip(300, "a"), FastLinearClip(650, "b")};
  InfillerEvalOptions o;
  o.min_gap = 60;  // FastLinearClip turns under pi in 60 frames: slerp follows it exactly
  o.max_gap = 60;
  o.num_samples = 3;
  const InfillerEvalResult r = EvaluateInfiller(untrained, clips, o);
  const InfillerMethodScore &best = r.methods[0], &mean = r.methods[1], &slerp = r.methods[2], &last = r.methods[3];
  EXPECT_NEAR(slerp.speed_ratio, 1.0, 1e-6);
  EXPECT_NEAR(slerp.speed_ratio_long, 1.0, 1e-6);  // every gap is >= 60 frames
  EXPECT_NEAR(last.speed_ratio, 0.0, 1e-12);
  EXPECT_TRUE(std::isfinite(best.speed_ratio));
  EXPECT_GT(best.apd_mm, 0.0);
  EXPECT_DOUBLE_EQ(best.apd_mm, best.apd_long_mm);
  EXPECT_TRUE(std::isnan(mean.apd_mm));
  EXPECT_TRUE(std::isnan(slerp.apd_mm));
  // The feet of this motion do not move in the world (zero root, turning knees and elbows):
  // the truth holds them still wherever slerp follows it exactly, so slerp slides not at all.
  EXPECT_TRUE(std::isnan(slerp.foot_sliding_mm) || slerp.foot_sliding_mm < 1e-6) << slerp.foot_sliding_mm;
  o.min_gap = 5;
  o.max_gap = 20;
  const InfillerEvalResult s = EvaluateInfiller(untrained, clips, o);
  EXPECT_TRUE(std::isnan(s.methods[2].speed_ratio_long));  // no long gap
  EXPECT_TRUE(std::isnan(s.methods[0].apd_long_mm));
  const MetricTable t = InfillerEvalTable({{"gaps", r}}, "t");
  const int sc = t.ColumnIndex("speed_ratio"), ac = t.ColumnIndex("apd");
  ASSERT_GE(sc, 0);
  ASSERT_GE(ac, 0);
  EXPECT_FALSE(t.columns[sc].ranked);
  EXPECT_TRUE(t.columns[ac].ranked);
  EXPECT_FALSE(t.columns[ac].lower_is_better);
  EXPECT_NEAR(t.rows[2].values[sc], 1.0, 1e-6);
}

TEST(InfillerEval, BadOptionsAreErrors) {
  const nn::Infiller untrained(nn::InfillerConfig{}, 3);
  const std::vector<MotionClip> clips = {LinearClip(300, "a")};
  InfillerEvalOptions o;
  o.occlusions_per_window = 0;
  EXPECT_THROW(EvaluateInfiller(untrained, clips, o), Error);
  o = {};
  o.min_gap = 50;
  o.max_gap = 40;
  EXPECT_THROW(EvaluateInfiller(untrained, clips, o), Error);
  o = {};
  EXPECT_THROW(EvaluateInfiller(untrained, {LinearClip(100, "short")}, o), Error);
}

}  // namespace
}  // namespace glamr::eval

#include "eval/bench_eval.h"

#include <gtest/gtest.h>

#include <cmath>

#include "eval/compare.h"
#include "eval/metrics.h"
#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/rotation.h"
#include "src/glamr/pipeline.h"
#include "tests/test_util.h"

namespace glamr::eval {
namespace {

// One person walking along +x at `speed` m/s in a fixed pose, facing +x, lowest joint on z = 0;
// frames [gap_begin, gap_end) invisible. The estimates are exact, seen by a level camera at
// (-4, 0, 1.5) looking along +x.
SequenceTruth Walker(const std::string& name, int T, int gap_begin, int gap_end, double speed = 1.0) {
  const BodyModel& body = DefaultBodyModel();
  SequenceTruth s;
  s.name = name;
  s.fps = 30;
  s.num_people = 1;
  s.num_frames = T;
  WorldMotion m;
  m.pose_body = Eigen::MatrixXd::Zero(T, 69);
  m.betas = Eigen::MatrixXd::Zero(T, 10);
  // Base orientation (y-up body to z-up world) then a turn to face +x.
  const Quat facing = rot::QuatMul<double>(rot::AxisAngleToQuat<double>(Vec3(0, 0, -M_PI / 2)), BaseOrientation());
  const Vec3 aa = rot::QuatToAxisAngle<double>(facing);
  m.root_orient = aa.transpose().replicate(T, 1);
  m.root_world = Eigen::MatrixXd::Zero(T, 3);
  for (int t = 0; t < T; ++t) m.root_world(t, 0) = speed * t / 30.0;
  Eigen::MatrixXd j = WorldJoints(body, m.root_world, m.root_orient, m.pose_body, m.betas);
  double lowest = 1e9;
  for (int k = 0; k < 24; ++k) lowest = std::min(lowest, j(0, 3 * k + 2));
  m.root_world.col(2).setConstant(-lowest);
  j = WorldJoints(body, m.root_world, m.root_orient, m.pose_body, m.betas);
  s.people = {m};
  s.joints_world = {j};
  s.visible = {std::vector<bool>(T, true)};
  for (int t = gap_begin; t < gap_end; ++t) s.visible[0][t] = false;
  // Exact estimates from the level camera.
  Observations& o = s.obs;
  o.path = name + "/obs.npz";
  o.fps = 30;
  o.num_people = 1;
  o.num_frames = T;
  o.visible = s.visible;
  Eigen::Matrix3d R;
  R << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  const Eigen::Vector3d tcw = -R * Eigen::Vector3d(-4, 0, 1.5);
  Eigen::MatrixXd rc = Eigen::MatrixXd::Zero(T, 3), oc = Eigen::MatrixXd::Zero(T, 3);
  for (int t = 0; t < T; ++t) {
    if (!s.visible[0][t]) continue;
    rc.row(t) = (R * m.root_world.row(t).transpose() + tcw).transpose();
    oc.row(t) = rot::MatrixToAxisAngle<double>(R * rot::AxisAngleToMatrix<double>(m.root_orient.row(t).transpose())).transpose();
  }
  o.est_root_cam = {rc};
  o.est_orient_cam = {oc};
  o.est_pose_body = {m.pose_body};
  o.est_betas = {m.betas};
  o.keypoints_px = {Eigen::MatrixXd::Zero(T, 72)};
  o.K = std::vector<Eigen::Matrix3d>(T, Eigen::Matrix3d::Identity());
  return s;
}

const MetricRow& Row(const MetricTable& t, const std::string& seq, const std::string& method) {
  const MetricRow* r = t.FindRow(seq, method);
  if (!r) throw Error("row " + seq + " / " + method + " missing");
  return *r;
}
double Value(const MetricTable& t, const std::string& seq, const std::string& method, const std::string& key) {
  return Row(t, seq, method).values.at(t.ColumnIndex(key));
}

TEST(BenchEval, ExactRaisedAndLastPoseByHand) {
  const SequenceTruth a = Walker("a", 90, 30, 60), b = Walker("b", 90, 20, 50);
  BenchEvaluator ev(DefaultBodyModel());
  for (const SequenceTruth* s : {&a, &b}) {
    WorldMotion raised = s->people[0];
    raised.root_world.col(2).array() += 0.1;
    ev.AddSequence(*s, {{"exact", s->people},
                        {"raised", {raised}},
                        {kBaselineLinear, StaticCameraBaseline(DefaultBodyModel(), s->obs, false)},
                        {kBaselineLastPose, StaticCameraBaseline(DefaultBodyModel(), s->obs, true)}});
  }
  const BenchEvaluation e = ev.Finish();
  ASSERT_EQ(e.methods.size(), 4u);
  for (const char* seq : {"a", "b", "overall"}) {
    EXPECT_NEAR(Value(e.table1, seq, "exact", "g_mpjpe"), 0.0, 1e-6) << seq;
    EXPECT_NEAR(Value(e.table1, seq, "exact", "g_pve"), 0.0, 1e-6) << seq;
    EXPECT_NEAR(Value(e.table1, seq, "exact", "pa_mpjpe_all"), 0.0, 1e-6) << seq;
    EXPECT_NEAR(Value(e.table1, seq, "exact", "accel"), 0.0, 1e-6) << seq;
    EXPECT_NEAR(Value(e.world, seq, "exact", "w_mpjpe100"), 0.0, 1e-6) << seq;
    EXPECT_NEAR(Value(e.world, seq, "exact", "rte"), 0.0, 1e-6) << seq;
    // A 10 cm height error: G-MPJPE keeps z, so exactly 100 mm; Procrustes, Accel, the
    // world-grounded similarity fits and RTE's rigid fit remove it.
    EXPECT_NEAR(Value(e.table1, seq, "raised", "g_mpjpe"), 100.0, 1e-6) << seq;
    EXPECT_NEAR(Value(e.table1, seq, "raised", "g_pve"), 100.0, 1e-6) << seq;
    EXPECT_NEAR(Value(e.table1, seq, "raised", "pa_mpjpe_invisible"), 0.0, 1e-6) << seq;
    EXPECT_NEAR(Value(e.table1, seq, "raised", "accel"), 0.0, 1e-6) << seq;
    EXPECT_NEAR(Value(e.world, seq, "raised", "wa_mpjpe100"), 0.0, 1e-5) << seq;
    EXPECT_NEAR(Value(e.world, seq, "raised", "rte"), 0.0, 1e-6) << seq;
    // Exact estimates of a constant-velocity walk in a fixed pose: the level static camera
    // with the feet on the ground and linear interpolation reproduce it.
    EXPECT_NEAR(Value(e.table1, seq, kBaselineLinear, "g_mpjpe"), 0.0, 1e-3) << seq;
    EXPECT_NEAR(Value(e.table1, seq, kBaselineLinear, "pa_mpjpe_invisible"), 0.0, 1e-6) << seq;
    // Holding the last pose: at gap frame k (k = 1..30 after the last visible frame) the body
    // is k/30 m behind, mean 15.5/30 m over the gap, a third of that over the 90 frames.
    EXPECT_NEAR(Value(e.table1, seq, kBaselineLastPose, "g_mpjpe"), 1000.0 * 15.5 / 30.0 / 3.0, 1e-3) << seq;
  }
  // FID is pooled over the benchmark's invisible runs and only reported overall; without a
  // reference, and with 4 segments, it is n/a, and the table says why.
  EXPECT_TRUE(std::isnan(Value(e.table1, "a", "exact", "fid")));
  EXPECT_TRUE(std::isnan(Value(e.table1, "overall", "exact", "fid")));
  EXPECT_TRUE(std::isnan(Value(e.table1, "overall", "exact", "fid_raw")));
  ASSERT_FALSE(e.table1.notes.empty());
  EXPECT_NE(e.table1.notes[0].find("FID n/a: no FID reference"), std::string::npos) << e.table1.notes[0];
  // Per-frame curves: one per (sequence, method), T values, the last-pose error grows in the gap.
  ASSERT_EQ(e.series.size(), 8u);
  const FrameSeries& lp = e.series[3];
  EXPECT_EQ(lp.method, kBaselineLastPose);
  ASSERT_EQ(lp.g_mpjpe_mm.size(), 90u);
  EXPECT_NEAR(lp.g_mpjpe_mm[30], 1000.0 / 30, 1e-3);
  EXPECT_NEAR(lp.g_mpjpe_mm[59], 1000.0, 1e-3);
  EXPECT_NEAR(lp.g_mpjpe_mm[60], 0.0, 1e-3);
  ASSERT_EQ(e.invisible_ranges.size(), 2u);
  EXPECT_EQ(e.invisible_ranges[0].second, (std::vector<std::pair<int, int>>{{30, 60}}));
}

TEST(BenchEval, FidAgainstTheCommittedReference) {
  BenchEvalOptions o;
  o.fid_reference = std::make_shared<const FidReference>(LoadFidReference(std::string(GLAMR_SOURCE_DIR) + "/models/fid_reference.npz"));
  BenchEvaluator ev(DefaultBodyModel(), o);
  // Twelve sequences, one 30-frame gap each: one segment each, 12 in all; below 2 x 69 the
  // covariances are shrunk and the table says so.
  for (int k = 0; k < 12; ++k) {
    const SequenceTruth s = Walker("s" + std::to_string(k), 90, 20 + 2 * k, 50 + 2 * k, 0.8 + 0.05 * k);
    ev.AddSequence(s, {{"exact", s.people}, {kBaselineLastPose, StaticCameraBaseline(DefaultBodyModel(), s.obs, true)}});
  }
  const BenchEvaluation e = ev.Finish();
  // (A walker in a fixed pose has no root-relative motion: zero covariances, whose square root
  // takes the 1e-5 ridge of the protocol, -2 x 69 x 1e-5 at most.)
  EXPECT_NEAR(Value(e.table1, "overall", "exact", "fid"), 0.0, 2 * 69 * 1e-5 + 1e-9);
  EXPECT_NEAR(Value(e.table1, "overall", "exact", "fid_raw"), 0.0, 2 * 69 * 1e-5 + 1e-9);
  EXPECT_TRUE(std::isfinite(Value(e.table1, "overall", kBaselineLastPose, "fid")));
  EXPECT_TRUE(std::isnan(Value(e.table1, "s0", "exact", "fid")));
  ASSERT_GE(e.table1.notes.size(), 2u);
  EXPECT_NE(e.table1.notes[0].find("fid_reference.npz"), std::string::npos) << e.table1.notes[0];
  EXPECT_NE(e.table1.notes[1].find("12 segments for 69 features"), std::string::npos) << e.table1.notes[1];
}

TEST(BenchEval, FidSegmentsCoverLongRunsWithWindows) {
  std::vector<bool> vis(200, true);
  for (int t = 10; t < 15; ++t) vis[t] = false;   // 5 frames: too short
  for (int t = 20; t < 40; ++t) vis[t] = false;   // 20 frames: one segment, the invisible frames only
  for (int t = 100; t < 170; ++t) vis[t] = false; // 70 frames: windows of 30 every 15, the last one at the end
  const std::vector<std::pair<int, int>> seg = FidSegments(vis, {});
  const std::vector<std::pair<int, int>> expect = {{20, 40}, {100, 130}, {115, 145}, {130, 160}, {140, 170}};
  EXPECT_EQ(seg, expect);
}

TEST(BenchEval, MismatchedMethodsAreErrors) {
  const SequenceTruth a = Walker("a", 40, 10, 20);
  BenchEvaluator ev(DefaultBodyModel());
  WorldMotion short_motion = a.people[0];
  short_motion.root_world.conservativeResize(30, 3);
  EXPECT_NE(test::ErrorOf([&] { ev.AddSequence(a, {{"short", {short_motion}}}); }).find("frames"), std::string::npos);
  EXPECT_NE(test::ErrorOf([&] { ev.AddSequence(a, {{"two", {a.people[0], a.people[0]}}}); }).find("people"), std::string::npos);
  EXPECT_NE(test::ErrorOf([&] { ev.AddSequence(a, {{"x", a.people}, {"x", a.people}}); }).find("twice"), std::string::npos);
}

TEST(Compare, RegressionsBeyondTheTolerance) {
  MetricTable old_t;
  old_t.title = "t";
  old_t.columns = {{"err", "Err", "mm", 1, true}, {"score", "Score", "", 1, false}};
  old_t.rows = {{"overall", "GLAMR", {100.0, 0.5}}, {"overall", "gone", {1.0, 1.0}}, {"s1", "GLAMR", {1.0, 1.0}}};
  MetricTable new_t = old_t;
  new_t.rows = {{"overall", "GLAMR", {104.0, 0.5}}, {"s1", "GLAMR", {500.0, 0.0}}};
  std::vector<MetricDelta> d = CompareTables(old_t, new_t);
  ASSERT_EQ(d.size(), 2u);  // only overall rows present in both
  EXPECT_FALSE(d[0].regression);  // +4 % is within 5 %
  EXPECT_NEAR(d[0].delta, 4.0, 1e-12);
  new_t.rows[0].values = {106.0, 0.4};  // +6 % error, -20 % of a higher-is-better score
  d = CompareTables(old_t, new_t);
  EXPECT_TRUE(d[0].regression);
  EXPECT_TRUE(d[1].regression);
  new_t.rows[0].values = {90.0, std::nan("")};  // better error; a score that became NaN
  d = CompareTables(old_t, new_t);
  EXPECT_FALSE(d[0].regression);
  EXPECT_TRUE(d[1].regression);
  EXPECT_NE(DeltasToMarkdown(d, {}).find("1 of 2 metrics worse"), std::string::npos);
}

}  // namespace
}  // namespace glamr::eval

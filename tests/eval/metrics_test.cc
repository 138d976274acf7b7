#include "eval/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "src/core/error.h"

namespace glamr::eval {
namespace {

// A random walk of J joints over T frames (a stand-in motion with spread in all axes).
PointSeq RandomMotion(int frames, int joints, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixX3d base(joints, 3);
  for (int j = 0; j < joints; ++j)
    for (int c = 0; c < 3; ++c) base(j, c) = 0.3 * g(rng);
  PointSeq seq;
  for (int t = 0; t < frames; ++t) {
    for (int j = 0; j < joints; ++j)
      for (int c = 0; c < 3; ++c) base(j, c) += 0.01 * g(rng);
    seq.push_back(base);
  }
  return seq;
}

// Root track with the given root xy per frame at height 0.9 and heading phi (radians).
RootTrack MakeRoot(const std::vector<Vec3>& pos, const std::vector<double>& heading) {
  RootTrack r;
  r.trans.resize(pos.size(), 3);
  r.quat.resize(pos.size(), 4);
  for (size_t t = 0; t < pos.size(); ++t) {
    r.trans.row(t) = pos[t].transpose();
    r.quat.row(t) = rot::QuatMul<double>(rot::QuatFromHeading(heading[t]), BaseOrientation()).transpose();
  }
  return r;
}

PointSeq Shifted(const PointSeq& seq, const Eigen::RowVector3d& d) {
  PointSeq out = seq;
  for (auto& f : out) f.rowwise() += d;
  return out;
}

TEST(Metrics, BaseOrientationFacesPlusXWithHeadingZero) {
  // The canonical body faces +z with y up; b maps that facing to world +x and y to world z.
  EXPECT_LT((rot::QuatRotate<double>(BaseOrientation(), Vec3(0, 0, 1)) - Vec3(1, 0, 0)).norm(), 1e-12);
  EXPECT_LT((rot::QuatRotate<double>(BaseOrientation(), Vec3(0, 1, 0)) - Vec3(0, 0, 1)).norm(), 1e-12);
  EXPECT_NEAR(RootHeading(BaseOrientation()), 0.0, 1e-12);
  for (double phi : {0.5, -2.0, 3.0}) {
    const Quat q = rot::QuatMul<double>(rot::QuatFromHeading(phi), BaseOrientation());
    EXPECT_NEAR(RootHeading(q), phi, 1e-12);
    // A body tilt after the heading does not change it (pitch about the body's own left axis).
    const Quat tilted = rot::QuatMul<double>(q, rot::AxisAngleToQuat<double>(Vec3(0.3, 0, 0)));
    EXPECT_NEAR(RootHeading(tilted), phi, 1e-9);
  }
}

TEST(Metrics, RootTrackFromClipConvertsAxisAngle) {
  MotionClip clip;
  clip.trans = Eigen::MatrixXd::Zero(2, 3);
  clip.root_orient.resize(2, 3);
  clip.root_orient.row(0) = rot::QuatToAxisAngle<double>(BaseOrientation()).transpose();
  clip.root_orient.row(1) =
      rot::QuatToAxisAngle<double>(rot::QuatMul<double>(rot::QuatFromHeading(1.0), BaseOrientation())).transpose();
  const RootTrack r = RootTrackFromClip(clip);
  EXPECT_NEAR(RootHeading(r.quat.row(0).transpose()), 0.0, 1e-12);
  EXPECT_NEAR(RootHeading(r.quat.row(1).transpose()), 1.0, 1e-12);
}

TEST(Metrics, HeadingFrameByHand) {
  // Root at (2, 1) heading +90 deg: a point 2 m to the root's +y (its facing) lands on +x.
  Eigen::MatrixX3d p(1, 3);
  p << 2, 3, 0.5;
  const Quat q = rot::QuatMul<double>(rot::QuatFromHeading(M_PI / 2), BaseOrientation());
  const Eigen::MatrixX3d h = ToHeadingFrame(p, Vec3(2, 1, 0.9), q);
  EXPECT_NEAR(h(0, 0), 2.0, 1e-12);
  EXPECT_NEAR(h(0, 1), 0.0, 1e-12);
  EXPECT_NEAR(h(0, 2), 0.5, 1e-12);  // z kept, the root height is not subtracted
}

TEST(Metrics, GMpjpeIdentityAndVerticalOffset) {
  const PointSeq gt = RandomMotion(40, 6, 1);
  std::vector<Vec3> pos;
  std::vector<double> heading;
  for (int t = 0; t < 40; ++t) pos.emplace_back(0.1 * t, 0.05 * t, 0.9), heading.push_back(0.02 * t);
  const RootTrack root = MakeRoot(pos, heading);
  const GlobalErrorOptions opt{30.0, 0.5};  // windows of 15 frames
  EXPECT_NEAR(GMpjpe(gt, gt, root, root, opt).mean, 0.0, 1e-12);
  // z is kept by the re-expression: a 5 cm vertical offset is a 50 mm error in every frame.
  const FrameErrors up = GMpjpe(Shifted(gt, {0, 0, 0.05}), gt, root, root, opt);
  ASSERT_EQ(up.per_frame.size(), 40u);
  for (double e : up.per_frame) EXPECT_NEAR(e, 50.0, 1e-9);
  // A horizontal offset of the points alone (same root) keeps its length under the rotation.
  EXPECT_NEAR(GMpjpe(Shifted(gt, {0.03, -0.04, 0}), gt, root, root, opt).mean, 50.0, 1e-9);
}

TEST(Metrics, GMpjpeIgnoresARigidHeadingChangeOfTheWholeMotion) {
  // The prediction is the truth turned by 1 rad about z and moved: with the root track moved
  // alike, every window re-expresses both to the same coordinates.
  const int T = 35;
  const PointSeq gt = RandomMotion(T, 5, 2);
  const Mat3 Rz = rot::AxisAngleToMatrix<double>(Vec3(0, 0, 1.0));
  const Eigen::RowVector3d shift(3.0, -2.0, 0.0);
  std::vector<Vec3> gpos, ppos;
  std::vector<double> gh, ph;
  PointSeq pred;
  for (int t = 0; t < T; ++t) {
    gpos.emplace_back(gt[t].row(0).transpose());
    gh.push_back(0.1 * std::sin(0.3 * t));
    ppos.emplace_back(Rz * gpos.back() + shift.transpose());
    ph.push_back(gh.back() + 1.0);
    Eigen::MatrixX3d f = gt[t] * Rz.transpose();
    f.rowwise() += shift;
    pred.push_back(f);
  }
  const FrameErrors e = GMpjpe(pred, gt, MakeRoot(ppos, ph), MakeRoot(gpos, gh), {30.0, 0.4});
  EXPECT_LT(e.mean, 1e-9);
  // Without the heading difference in the prediction's root track the error is large.
  EXPECT_GT(GMpjpe(pred, gt, MakeRoot(ppos, gh), MakeRoot(gpos, gh), {30.0, 0.4}).mean, 100.0);
}

TEST(Metrics, GMpjpeWindowsRestartAtTheirFirstFrame) {
  // fps 1, window 3 s: windows [0,3) and [3,5). The prediction drifts by d from frame 3 on,
  // points and root alike, so the second window re-anchors and sees no error.
  const int T = 5;
  const PointSeq gt = RandomMotion(T, 4, 3);
  std::vector<Vec3> gpos;
  std::vector<double> heading(T, 0.4);
  for (int t = 0; t < T; ++t) gpos.emplace_back(gt[t].row(0).transpose());
  const Eigen::RowVector3d d(0.6, 0.8, 0.0);  // 1 m
  PointSeq pred = gt;
  std::vector<Vec3> ppos = gpos;
  for (int t = 3; t < T; ++t) pred[t].rowwise() += d, ppos[t] += d.transpose();
  const GlobalErrorOptions windows{1.0, 3.0};
  EXPECT_EQ(WindowStarts(T, windows), (std::vector<int>{0, 3}));
  EXPECT_LT(GMpjpe(pred, gt, MakeRoot(ppos, heading), MakeRoot(gpos, heading), windows).mean, 1e-9);
  // One long window: frames 3 and 4 are off by 1 m.
  const FrameErrors one = GMpjpe(pred, gt, MakeRoot(ppos, heading), MakeRoot(gpos, heading), {1.0, 10.0});
  EXPECT_NEAR(one.per_frame[2], 0.0, 1e-9);
  EXPECT_NEAR(one.per_frame[3], 1000.0, 1e-9);
  EXPECT_NEAR(one.mean, 400.0, 1e-9);
}

TEST(Metrics, GMpjpeManualComputation) {
  // Two windows of 2 frames (fps 1, window 2 s), one point per frame, values worked by hand.
  // gt root: (0,0) heading 0 at frame 0; (2,1) heading +90 deg at frame 2.
  // pred root: (5,5) heading 180 deg at frame 0; (10,10) heading 0 at frame 2.
  auto pts = [](double x, double y, double z) {
    Eigen::MatrixX3d m(1, 3);
    m << x, y, z;
    return m;
  };
  const PointSeq gt = {pts(1, 0, 1), pts(1, 1, 1), pts(2, 3, 0.5), pts(3, 1, 0.5)};
  const PointSeq pred = {pts(4, 5, 1), pts(4, 5, 1.2), pts(12, 10.3, 0.5), pts(10, 9, 0.5)};
  const RootTrack gr = MakeRoot({{0, 0, 0.9}, {0, 0, 0.9}, {2, 1, 0.9}, {9, 9, 0.9}}, {0, 0, M_PI / 2, 1.0});
  const RootTrack pr = MakeRoot({{5, 5, 0.9}, {7, 7, 0.9}, {10, 10, 0.9}, {0, 0, 0.9}}, {M_PI, 2.0, 0, -1.0});
  // Frame 0: gt (1,0,1); pred (4,5)-(5,5) = (-1,0) turned by -180 deg = (1,0): error 0.
  // Frame 1: gt (1,1,1); pred (-1,0,1.2) -> (1,0,1.2): error sqrt(1 + 0.04).
  // Frame 2: gt (2,3)-(2,1) = (0,2) turned by -90 deg = (2,0); pred (2,0.3): error 0.3.
  // Frame 3: gt (1,0) -> (0,-1); pred (0,-1): error 0.
  const FrameErrors e = GMpjpe(pred, gt, pr, gr, {1.0, 2.0});
  ASSERT_EQ(e.per_frame.size(), 4u);
  EXPECT_NEAR(e.per_frame[0], 0.0, 1e-9);
  EXPECT_NEAR(e.per_frame[1], 1000.0 * std::sqrt(1.04), 1e-9);
  EXPECT_NEAR(e.per_frame[2], 300.0, 1e-9);
  EXPECT_NEAR(e.per_frame[3], 0.0, 1e-9);
  EXPECT_NEAR(e.mean, (1000.0 * std::sqrt(1.04) + 300.0) / 4.0, 1e-9);
  // G-PVE is the same computation on vertices.
  EXPECT_EQ(GPve(pred, gt, pr, gr, {1.0, 2.0}).per_frame, e.per_frame);
}

TEST(Metrics, GMpjpeRejectsMismatchedInput) {
  const PointSeq gt = RandomMotion(4, 3, 4);
  const RootTrack r = MakeRoot(std::vector<Vec3>(4, Vec3::Zero()), std::vector<double>(4, 0.0));
  const RootTrack short_r = MakeRoot(std::vector<Vec3>(3, Vec3::Zero()), std::vector<double>(3, 0.0));
  EXPECT_THROW(GMpjpe(RandomMotion(5, 3, 4), gt, r, r), Error);
  EXPECT_THROW(GMpjpe(RandomMotion(4, 2, 4), gt, r, r), Error);
  EXPECT_THROW(GMpjpe(gt, gt, short_r, r), Error);
}

// The hand case of PA-MPJPE: a root at the origin and four joints on the unit circle in the
// xy plane; the prediction lifts two opposite joints by +h and the other two by -h. The
// optimal similarity is R = I, t = 0, s = 1 / (1 + h^2), so each circle joint is off by
// h / sqrt(1 + h^2) and the mean over the 5 joints is 0.8 h / sqrt(1 + h^2).
Eigen::MatrixX3d CircleJoints() {
  Eigen::MatrixX3d g(5, 3);
  g << 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0;
  return g;
}
Eigen::MatrixX3d LiftedCircle(double h) {
  Eigen::MatrixX3d p = CircleJoints();
  p(1, 2) = h, p(2, 2) = h, p(3, 2) = -h, p(4, 2) = -h;
  return p;
}
double LiftedError(double h) { return 1000.0 * 0.8 * h / std::sqrt(1.0 + h * h); }

TEST(Metrics, PaMpjpeFrameByHand) {
  EXPECT_NEAR(PaMpjpeFrame(LiftedCircle(0.1), CircleJoints()), LiftedError(0.1), 1e-9);
  EXPECT_NEAR(PaMpjpeFrame(LiftedCircle(0.3), CircleJoints()), LiftedError(0.3), 1e-9);
  // A similarity of the truth (about a moved pelvis) is removed completely.
  Eigen::MatrixX3d moved = (1.3 * CircleJoints()) * rot::AxisAngleToMatrix<double>(Vec3(0.7, -0.2, 1.1)).transpose();
  moved.rowwise() += Eigen::RowVector3d(4, 5, 6);
  EXPECT_NEAR(PaMpjpeFrame(moved, CircleJoints()), 0.0, 1e-9);
  EXPECT_GT(Mpjpe({moved}, {CircleJoints()}).mean, 100.0);
}

TEST(Metrics, PaMpjpeVisibleInvisibleAndBestOfN) {
  const PointSeq gt(4, CircleJoints());
  PointSeq pred = {LiftedCircle(0.1), LiftedCircle(0.2), LiftedCircle(0.3), LiftedCircle(0.4)};
  const std::vector<bool> visible = {true, true, false, false};

  const PaMpjpeResult plain = PaMpjpe(pred, gt, visible);
  EXPECT_NEAR(plain.visible, (LiftedError(0.1) + LiftedError(0.2)) / 2, 1e-9);
  EXPECT_NEAR(plain.invisible, (LiftedError(0.3) + LiftedError(0.4)) / 2, 1e-9);
  EXPECT_NEAR(plain.all, (LiftedError(0.1) + LiftedError(0.2) + LiftedError(0.3) + LiftedError(0.4)) / 4, 1e-9);
  EXPECT_EQ(plain.num_visible, 2);
  EXPECT_EQ(plain.num_invisible, 2);
  EXPECT_EQ(plain.best_sample, -1);

  // Sample A: exact on frame 3, h = 0.1 on frame 2. Sample B: exact on frame 2, h = 0.5 on 3.
  const PointSeq a = {LiftedCircle(0.9), LiftedCircle(0.9), LiftedCircle(0.1), CircleJoints()};
  const PointSeq b = {LiftedCircle(0.9), LiftedCircle(0.9), CircleJoints(), LiftedCircle(0.5)};
  const PaMpjpeResult seq = PaMpjpe(pred, gt, visible, {b, a});
  EXPECT_EQ(seq.best_sample, 1);  // a has the lower invisible mean
  ASSERT_EQ(seq.sample_invisible.size(), 2u);
  EXPECT_NEAR(seq.sample_invisible[0], LiftedError(0.5) / 2, 1e-9);  // b
  EXPECT_NEAR(seq.sample_invisible[1], LiftedError(0.1) / 2, 1e-9);  // a
  EXPECT_TRUE(plain.sample_invisible.empty());
  EXPECT_NEAR(seq.invisible, LiftedError(0.1) / 2, 1e-9);
  EXPECT_NEAR(seq.visible, plain.visible, 1e-12);  // visible frames stay on pred
  EXPECT_NEAR(seq.per_frame[2], LiftedError(0.1), 1e-9);
  EXPECT_NEAR(seq.per_frame[3], 0.0, 1e-9);

  PaMpjpeOptions per_frame;
  per_frame.best_of = BestOfMode::kPerFrame;
  const PaMpjpeResult frame = PaMpjpe(pred, gt, visible, {b, a}, per_frame);
  EXPECT_NEAR(frame.invisible, 0.0, 1e-9);
  EXPECT_EQ(frame.best_sample, -1);

  const PaMpjpeResult all_visible = PaMpjpe(pred, gt, std::vector<bool>(4, true), {a});
  EXPECT_TRUE(std::isnan(all_visible.invisible));
  EXPECT_EQ(all_visible.num_invisible, 0);

  EXPECT_THROW(PaMpjpe(pred, gt, {true, false}), Error);
  EXPECT_THROW(PaMpjpe(pred, gt, visible, {PointSeq(3, CircleJoints())}), Error);
}

TEST(Metrics, MpjpeCentresOnTheRoot) {
  const PointSeq gt = RandomMotion(10, 5, 5);
  const PointSeq moved = Shifted(gt, {0.3, 0.4, 0.0});
  EXPECT_NEAR(Mpjpe(moved, gt).mean, 0.0, 1e-9);
  EXPECT_NEAR(Mpjpe(moved, gt, /*root_joint=*/-1).mean, 500.0, 1e-9);
  // One of five joints off by 5 cm: 10 mm.
  PointSeq one = gt;
  for (auto& f : one) f(3, 1) += 0.05;
  EXPECT_NEAR(Mpjpe(one, gt).mean, 10.0, 1e-9);
  EXPECT_THROW(Mpjpe(one, gt, 5), Error);
}

TEST(Metrics, AccelErrorByHand) {
  const int T = 12;
  const PointSeq gt = RandomMotion(T, 4, 6);
  // A constant velocity of the whole body (and of any joint) has no second difference.
  PointSeq drift = gt;
  for (int t = 0; t < T; ++t) drift[t].rowwise() += Eigen::RowVector3d(0.1, 0.0, 0.02) * t;
  EXPECT_NEAR(AccelError(drift, gt).mean, 0.0, 1e-9);
  // Joint 2 gets 1 mm * t^2 along x: second difference 2 mm on one joint of four = 0.5 mm.
  PointSeq quad = gt;
  for (int t = 0; t < T; ++t) quad[t](2, 0) += 0.001 * t * t;
  const FrameErrors e = AccelError(quad, gt);
  ASSERT_EQ(e.per_frame.size(), static_cast<size_t>(T - 2));
  EXPECT_EQ(e.frames.front(), 1);
  EXPECT_EQ(e.frames.back(), T - 2);
  for (double v : e.per_frame) EXPECT_NEAR(v, 0.5, 1e-9);
  // The same acceleration on the root moves every centred joint but the root: 1.5 mm.
  PointSeq root_quad = gt;
  for (int t = 0; t < T; ++t) root_quad[t](0, 0) += 0.001 * t * t;
  EXPECT_NEAR(AccelError(root_quad, gt).mean, 1.5, 1e-9);
  EXPECT_TRUE(std::isnan(AccelError(PointSeq(gt.begin(), gt.begin() + 2), PointSeq(gt.begin(), gt.begin() + 2)).mean));
}

TEST(Metrics, WorldSegmentsMergeADegenerateTail) {
  using Segs = std::vector<std::pair<int, int>>;
  EXPECT_EQ(WorldSegments(250), (Segs{{0, 100}, {100, 200}, {200, 250}}));
  EXPECT_EQ(WorldSegments(201), (Segs{{0, 100}, {100, 201}}));
  EXPECT_EQ(WorldSegments(202), (Segs{{0, 100}, {100, 202}}));
  EXPECT_EQ(WorldSegments(203), (Segs{{0, 100}, {100, 200}, {200, 203}}));
  EXPECT_EQ(WorldSegments(2), (Segs{{0, 2}}));
  EXPECT_EQ(WorldSegments(100), (Segs{{0, 100}}));
}

TEST(Metrics, WMpjpeAndWaMpjpe) {
  const int T = 100;
  const PointSeq gt = RandomMotion(T, 6, 7);
  // A similarity of the whole motion is removed by both.
  PointSeq sim = gt;
  const Mat3 R = rot::AxisAngleToMatrix<double>(Vec3(0.1, 0.2, 2.0));
  for (auto& f : sim) {
    f = (0.8 * f) * R.transpose();
    f.rowwise() += Eigen::RowVector3d(5, -3, 1);
  }
  EXPECT_NEAR(WMpjpe(sim, gt).mean, 0.0, 1e-8);
  EXPECT_NEAR(WaMpjpe(sim, gt).mean, 0.0, 1e-8);
  // A 10 cm jump at frame 50: the first-two-frames fit is the identity, so half the frames
  // are 100 mm off; the whole-segment fit spreads it and does better.
  PointSeq jump = gt;
  for (int t = 50; t < T; ++t) jump[t].rowwise() += Eigen::RowVector3d(0.1, 0, 0);
  const FrameErrors w = WMpjpe(jump, gt);
  EXPECT_NEAR(w.per_frame[49], 0.0, 1e-9);
  EXPECT_NEAR(w.per_frame[50], 100.0, 1e-9);
  EXPECT_NEAR(w.mean, 50.0, 1e-9);
  const double wa = WaMpjpe(jump, gt).mean;
  EXPECT_GT(wa, 1.0);
  EXPECT_LT(wa, 50.0);
}

TEST(Metrics, WMpjpeRefitsEverySegment) {
  // Each 10-frame segment of the prediction is offset by its own constant: every segment's
  // own fit removes it; one long segment cannot.
  const int T = 30;
  const PointSeq gt = RandomMotion(T, 5, 8);
  PointSeq pred = gt;
  for (int t = 0; t < T; ++t) pred[t].rowwise() += Eigen::RowVector3d(0.0, 0.2 * (t / 10), 0.0);
  EXPECT_NEAR(WMpjpe(pred, gt, {10}).mean, 0.0, 1e-8);
  EXPECT_GT(WMpjpe(pred, gt, {30}).mean, 100.0);
}

TEST(Metrics, RteByHand) {
  // True root walks 10 m along x in 101 frames; the prediction's path is twice as long about
  // the same midpoint. A rigid fit cannot scale: the error at frame k is |k - 50| * 0.1 m.
  Eigen::MatrixXd gt(101, 3), pred(101, 3);
  for (int k = 0; k < 101; ++k) {
    gt.row(k) << 0.1 * k, 2.0, 0.9;
    pred.row(k) << 5.0 + 0.2 * (k - 50), 2.0, 0.9;
  }
  EXPECT_NEAR(Rte(pred, gt), 100.0 * (0.1 * 2550.0 / 101.0) / 10.0, 1e-9);
  // A rigidly moved copy has no error.
  const Mat3 R = rot::AxisAngleToMatrix<double>(Vec3(0.0, 0.0, 0.7));
  Eigen::MatrixXd rigid = gt * R.transpose();
  rigid.rowwise() += Eigen::RowVector3d(1, 2, 3);
  EXPECT_NEAR(Rte(rigid, gt), 0.0, 1e-9);
  EXPECT_TRUE(std::isnan(Rte(Eigen::MatrixXd::Zero(5, 3), Eigen::MatrixXd::Zero(5, 3))));
  EXPECT_THROW(Rte(Eigen::MatrixXd::Zero(5, 3), Eigen::MatrixXd::Zero(4, 3)), Error);
}

TEST(Metrics, JitterByHand) {
  // x(t) = a (t / fps)^3 has a constant jerk 6a m/s^3: jitter 0.6 a in units of 10 m/s^3.
  const double fps = 30.0, a = 5.0;
  PointSeq cubic, quadratic;
  for (int t = 0; t < 20; ++t) {
    const double s = t / fps;
    Eigen::MatrixX3d f = Eigen::MatrixX3d::Zero(3, 3);
    f.col(1).setConstant(a * s * s * s);
    cubic.push_back(f);
    f.col(1).setConstant(a * s * s);
    quadratic.push_back(f);
  }
  const FrameErrors j = Jitter(cubic, fps);
  ASSERT_EQ(j.per_frame.size(), 17u);
  EXPECT_EQ(j.frames.front(), 1);
  EXPECT_NEAR(j.mean, 0.6 * a, 1e-6);
  EXPECT_NEAR(Jitter(quadratic, fps).mean, 0.0, 1e-6);
  EXPECT_NEAR(Jitter(cubic, 60.0).mean, 0.6 * a * 8.0, 1e-5);  // same positions, twice the rate
}

TEST(Metrics, FootSlidingByHand) {
  // 4 feet (SMPL joints 7, 8, 10, 11 of 24). Truth: feet 7 and 10 planted, 8 and 11 swinging
  // at 5 cm/frame. Prediction: every foot creeps 4 mm/frame along y, non-foot joints fly.
  const int T = 6;
  PointSeq gt, pred;
  for (int t = 0; t < T; ++t) {
    Eigen::MatrixX3d g = Eigen::MatrixX3d::Zero(24, 3), p = Eigen::MatrixX3d::Zero(24, 3);
    for (int j = 0; j < 24; ++j) p(j, 0) = 0.5 * t;  // ignored: not a foot point
    for (int j : {8, 11}) g(j, 0) = 0.05 * t;
    for (int j : {7, 8, 10, 11}) p(j, 0) = 0.0, p(j, 1) = 0.004 * t;
    gt.push_back(g);
    pred.push_back(p);
  }
  const FrameErrors f = FootSliding(pred, gt);
  EXPECT_NEAR(f.mean, 4.0, 1e-9);
  ASSERT_EQ(f.per_frame.size(), static_cast<size_t>(T - 1));
  // A prediction that keeps planted feet still has no sliding, whatever the swinging feet do.
  PointSeq still = pred;
  for (int t = 0; t < T; ++t) still[t](7, 1) = 0.0, still[t](10, 1) = 0.0;
  EXPECT_NEAR(FootSliding(still, gt).mean, 0.0, 1e-12);
  // No contacts at all: NaN.
  FootSlidingOptions swing;
  swing.foot_points = {8, 11};
  EXPECT_TRUE(std::isnan(FootSliding(pred, gt, swing).mean));
  swing.foot_points = {30};
  EXPECT_THROW(FootSliding(pred, gt, swing), Error);
}

TEST(Metrics, PointSeqFromStackedIsFrameMajor) {
  Eigen::MatrixXd stacked(6, 3);
  for (int r = 0; r < 6; ++r) stacked.row(r) << r, 10 * r, 100 * r;
  const PointSeq seq = PointSeqFromStacked(stacked, 3);
  ASSERT_EQ(seq.size(), 2u);
  EXPECT_EQ(seq[1](0, 0), 3.0);
  EXPECT_EQ(seq[1](2, 2), 500.0);
  EXPECT_THROW(PointSeqFromStacked(stacked, 4), Error);
}

}  // namespace
}  // namespace glamr::eval

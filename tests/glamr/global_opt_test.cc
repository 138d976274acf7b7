#include "src/glamr/global_opt.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "src/core/error.h"
#include "src/motion/ego_trajectory.h"
#include "tests/glamr/scene_fixture.h"

namespace glamr {
namespace {

using test::MakeOptInput;
using test::MakeScene;
using test::MaxCamRotErrorDeg;
using test::MaxRootError;

// Weights for a camera whose centre moves and that looks down at the people: the paper's
// camera priors (a still, level camera) would fight that truth, so they are lowered here and
// the test checks that the optimiser itself recovers the path.
GlobalOptOptions MovingCameraOptions() {
  GlobalOptOptions o;
  o.weights.cam_centre_smooth = 1.0;
  o.weights.cam_up = 1e2;
  return o;
}

TEST(GlobalOpt, RecoversMovingCameraAndTrajectory) {
  test::SceneOptions so;
  so.cam_speed_m_s = 0.4;
  so.cam_height_m = 1.6;
  const test::Scene s = MakeScene(so);
  const GlobalOptInput in = MakeOptInput(s);
  // The start is really off: the initial trajectory drifts away from the truth.
  ASSERT_GT(MaxRootError(in.people[0].init_root_world, s.truth[0].trans), 0.3);
  const GlobalOptResult r = OptimizeGlobal(DefaultBodyModel(), in, MovingCameraOptions());
  std::printf("moving camera: root error %.4f m, camera rotation error %.4f deg, %d iterations, %.3f s\n",
              MaxRootError(r.root_world[0], s.truth[0].trans), MaxCamRotErrorDeg(r.cam_from_world, s.cam_from_world),
              r.iterations, r.solve_seconds);
  EXPECT_LT(MaxRootError(r.root_world[0], s.truth[0].trans), 0.05) << r.report;
  EXPECT_LT(MaxCamRotErrorDeg(r.cam_from_world, s.cam_from_world), 1.0) << r.report;
  EXPECT_LT(r.final_cost, 0.05 * r.initial_cost);
}

// Exact estimates and an exact ego prediction from a drifting start: the truth is the optimum
// at any length once the priors hold for it (the camera pans to follow the walker, so its
// rotation smoothness is off here), and the solver reaches it. With cameras parameterised in
// the world this stopped 9.9 m from the truth at 1000 frames and 35 m at 3000.
TEST(GlobalOpt, RecoversTheTruthOfLongSequences) {
  for (int frames : {100, 300, 1000, 3000}) {
    test::SceneOptions so;
    so.frames = frames;
    const test::Scene s = MakeScene(so);
    const GlobalOptInput in = MakeOptInput(s);
    // The camera pans to follow the walker: a prior on its angular acceleration (which a steady
    // pan does not pay) instead of the paper's on its angular velocity.
    GlobalOptOptions o;
    o.weights.cam_rot_smooth = 0;
    o.weights.cam_rot_accel = 1e1;
    const GlobalOptResult r = OptimizeGlobal(DefaultBodyModel(), in, o);
    std::printf("%d frames: root error %.4f m from %.2f m, %d iterations\n", frames, MaxRootError(r.root_world[0], s.truth[0].trans),
                MaxRootError(in.people[0].init_root_world, s.truth[0].trans), r.iterations);
    EXPECT_LT(MaxRootError(r.root_world[0], s.truth[0].trans), 0.02) << frames << " frames: " << r.report;
    // With the paper's camera-rotation smoothness the optimum moves a few centimetres off the
    // truth (the price of that prior on a panning camera); world-parameterised cameras (the
    // formulation before) stopped metres away instead.
    if (frames == 1000) {
      GlobalOptOptions d;
      d.max_iterations = 30;
      const double rel = MaxRootError(OptimizeGlobal(DefaultBodyModel(), in, d).root_world[0], s.truth[0].trans);
      d.cameras_relative_to_anchor = false;
      const GlobalOptResult w = OptimizeGlobal(DefaultBodyModel(), in, d);
      const double world = MaxRootError(w.root_world[0], s.truth[0].trans);
      std::printf("1000 frames, paper weights, 30 iterations: root error %.4f m (cameras in the world: %.4f m)\n", rel, world);
      EXPECT_LT(rel, 0.2);
      EXPECT_GT(world, 5 * rel);
      EXPECT_GT(world, 1.0);
    }
  }
}

TEST(GlobalOpt, AngularAccelerationPriorIsFreeForASteadyPan) {
  // Level cameras turning about world z by theta_t: the acceleration term costs
  // 1/2 w / (T - 2) fps^4 sum (theta_t+1 - 2 theta_t + theta_t-1)^2, nothing for a steady pan.
  test::SceneOptions so;
  so.frames = 60;
  const test::Scene s = MakeScene(so);
  GlobalOptInput in = MakeOptInput(s);
  const int T = so.frames;
  const Eigen::Matrix3d level = (Eigen::Matrix3d() << 0, -1, 0, 0, 0, -1, 1, 0, 0).finished();  // optical axis +x
  auto accel_cost = [&](const std::vector<double>& theta, double w) {
    for (int t = 0; t < T; ++t) {
      Eigen::Matrix4d C = Eigen::Matrix4d::Identity();
      C.topLeftCorner<3, 3>() = level * Eigen::AngleAxisd(theta[t], Eigen::Vector3d::UnitZ()).toRotationMatrix().transpose();
      C.topRightCorner<3, 1>() = -C.topLeftCorner<3, 3>() * Eigen::Vector3d(-6, 0, 1.5);
      in.init_cam_from_world[t] = C;
    }
    GlobalOptOptions o;
    o.max_iterations = 1;
    const double base = OptimizeGlobal(DefaultBodyModel(), in, o).initial_cost;
    o.weights.cam_rot_accel = w;
    return OptimizeGlobal(DefaultBodyModel(), in, o).initial_cost - base;
  };
  std::vector<double> steady(T), wobble(T);
  double sum = 0;
  for (int t = 0; t < T; ++t) steady[t] = 0.01 * t, wobble[t] = 0.1 * std::sin(2 * M_PI * t / 30.0);
  for (int t = 1; t + 1 < T; ++t) sum += std::pow(wobble[t + 1] - 2 * wobble[t] + wobble[t - 1], 2);
  const double fps = in.fps;
  EXPECT_NEAR(accel_cost(steady, 10.0), 0.0, 1e-9);
  EXPECT_NEAR(accel_cost(wobble, 10.0), 0.5 * 10.0 / (T - 2) * std::pow(fps, 4) * sum, 1e-6 * std::pow(fps, 4) * sum);
}

TEST(GlobalOpt, RecoversPanningCameraWithPaperWeights) {
  // A camera standing still, level and panning to follow the walker: what the paper's priors
  // (centre smoothness 1e3, up-vector 1e6) describe.
  test::SceneOptions so;
  so.frames = 120;
  const test::Scene s = MakeScene(so);
  const GlobalOptResult r = OptimizeGlobal(DefaultBodyModel(), MakeOptInput(s));
  std::printf("panning camera, paper weights: root error %.4f m, camera rotation error %.4f deg, %d iterations\n",
              MaxRootError(r.root_world[0], s.truth[0].trans), MaxCamRotErrorDeg(r.cam_from_world, s.cam_from_world),
              r.iterations);
  EXPECT_LT(MaxRootError(r.root_world[0], s.truth[0].trans), 0.05) << r.report;
  EXPECT_LT(MaxCamRotErrorDeg(r.cam_from_world, s.cam_from_world), 1.0) << r.report;
}

// With the paper's camera priors a dolly shot is recovered as a nearly still camera: moving
// camera and person together costs only E_reg's dxy (3e2) against centre smoothness (1e3), so
// the recovered centre moves a small fraction of the true path (docs/pipeline.md).
TEST(GlobalOpt, PaperCameraPriorSlowsADollyShot) {
  test::SceneOptions so;
  so.cam_speed_m_s = 0.6;
  const test::Scene s = MakeScene(so);
  GlobalOptOptions paper;
  paper.weights.cam_centre_smooth = 1e3;
  paper.weights.root_smooth = 0.0;
  const GlobalOptResult r = OptimizeGlobal(DefaultBodyModel(), MakeOptInput(s), paper);
  auto centre = [](const Eigen::Matrix4d& C) -> Eigen::Vector3d {
    return -C.topLeftCorner<3, 3>().transpose() * C.topRightCorner<3, 1>();
  };
  const double true_move = (centre(s.cam_from_world.back()) - centre(s.cam_from_world.front())).norm();
  const double got_move = (centre(r.cam_from_world.back()) - centre(r.cam_from_world.front())).norm();
  std::printf("dolly %.2f m/s, paper weights: camera moved %.3f m of %.3f m, root error %.3f m\n", so.cam_speed_m_s, got_move,
              true_move, MaxRootError(r.root_world[0], s.truth[0].trans));
  EXPECT_LT(got_move, 0.5 * true_move);
  EXPECT_GT(MaxRootError(r.root_world[0], s.truth[0].trans), 0.2);
}

TEST(GlobalOpt, GaugeHoldsPersonZeroStartAndMovesWithTheScene) {
  const test::Scene s = MakeScene({});
  GlobalOptInput in = MakeOptInput(s);
  const GlobalOptResult r = OptimizeGlobal(DefaultBodyModel(), in, MovingCameraOptions());
  // Person 0's frame-0 x, y and heading stay at their initial values; z and tilt do not.
  const Eigen::RowVector3d p0 = in.people[0].init_root_world.row(0);
  EXPECT_NEAR(r.root_world[0](0, 0), p0(0), 1e-12);
  EXPECT_NEAR(r.root_world[0](0, 1), p0(1), 1e-12);
  EXPECT_GT(std::abs(r.root_world[0](0, 2) - p0(2)), 0.01);  // the perturbed height was corrected
  const double h_init = RootHeading(rot::AxisAngleToQuat<double>(in.people[0].init_orient_world.row(0).transpose()));
  const double h_out = RootHeading(rot::AxisAngleToQuat<double>(r.orient_world[0].row(0).transpose()));
  EXPECT_NEAR(rot::WrapAngle(h_out - h_init), 0.0, 2e-3);

  // The same problem moved by a world xy shift and yaw: the solution moves with it.
  const double yaw = 0.7;
  const Eigen::Vector3d shift(3.0, -2.0, 0.0);
  const Mat3 G = rot::AxisAngleToMatrix<double>(Vec3(0, 0, yaw));
  Eigen::Matrix4d world2_from_world = Eigen::Matrix4d::Identity();
  world2_from_world.topLeftCorner<3, 3>() = G;
  world2_from_world.topRightCorner<3, 1>() = shift;
  GlobalOptInput in2 = in;
  for (GlobalOptPerson& p : in2.people)
    for (int t = 0; t < s.T; ++t) {
      p.init_root_world.row(t) = (G * p.init_root_world.row(t).transpose() + shift).transpose();
      p.init_orient_world.row(t) =
          rot::MatrixToAxisAngle<double>(G * rot::AxisAngleToMatrix<double>(p.init_orient_world.row(t).transpose())).transpose();
    }
  for (Eigen::Matrix4d& C : in2.init_cam_from_world) C = C * world2_from_world.inverse();
  const GlobalOptResult r2 = OptimizeGlobal(DefaultBodyModel(), in2, MovingCameraOptions());
  Eigen::MatrixXd moved = r.root_world[0];
  for (int t = 0; t < s.T; ++t) moved.row(t) = (G * r.root_world[0].row(t).transpose() + shift).transpose();
  EXPECT_LT(MaxRootError(r2.root_world[0], moved), 1e-3);
  std::vector<Eigen::Matrix4d> cams_moved = r.cam_from_world;
  for (Eigen::Matrix4d& C : cams_moved) C = C * world2_from_world.inverse();
  EXPECT_LT(MaxCamRotErrorDeg(r2.cam_from_world, cams_moved), 0.05);
}

TEST(GlobalOpt, TwoPeopleKeepTheirRelativePlacement) {
  test::SceneOptions so;
  so.people = 2;
  so.cam_distance_m = 6.0;
  const test::Scene s = MakeScene(so);
  // Person 1 starts 0.8 m and 17 degrees off its place: only the video can put it back.
  const GlobalOptInput in = MakeOptInput(s, 0.8);
  const Eigen::MatrixXd rel_true = s.truth[1].trans - s.truth[0].trans;
  ASSERT_GT(MaxRootError(in.people[1].init_root_world - in.people[0].init_root_world, rel_true), 0.5);
  const GlobalOptResult r = OptimizeGlobal(DefaultBodyModel(), in, MovingCameraOptions());
  EXPECT_LT(MaxRootError(r.root_world[1] - r.root_world[0], rel_true), 0.05) << r.report;
  EXPECT_LT(MaxRootError(r.root_world[1], s.truth[1].trans), 0.05) << r.report;
}

// Replaces a fraction of the keypoints with confident outliers 150-400 px away.
void AddOutliers(GlobalOptInput* in, double fraction, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  for (GlobalOptPerson& p : in->people)
    for (int t = 0; t < p.keypoints_px.rows(); ++t)
      for (int j = 0; j < kNumJoints; ++j) {
        if (u(rng) >= fraction) continue;
        const double a = 2 * M_PI * u(rng), d = 150 + 250 * u(rng);
        p.keypoints_px(t, 3 * j) += d * std::cos(a);
        p.keypoints_px(t, 3 * j + 1) += d * std::sin(a);
      }
}

TEST(GlobalOpt, OutlierKeypointsDoNotPullTheSolution) {
  const test::Scene s = MakeScene({});
  GlobalOptInput in = MakeOptInput(s);
  AddOutliers(&in, 0.15, 7);
  // Let the keypoints decide the position: no camera-frame translation estimate.
  GlobalOptOptions o = MovingCameraOptions();
  o.weights.traj_trans = 0;
  o.weights.kp2d = 100;
  const GlobalOptResult robust = OptimizeGlobal(DefaultBodyModel(), in, o);
  const double err_robust = MaxRootError(robust.root_world[0], s.truth[0].trans);
  EXPECT_LT(err_robust, 0.05) << robust.report;
  // The same with a plain squared loss (huge sigma; rho(s) ~ s for s << sigma^2, so small
  // residuals weigh the same) is pulled away: the test can fail.
  o.weights.kp2d_sigma_px = 1e7;
  const GlobalOptResult plain = OptimizeGlobal(DefaultBodyModel(), in, o);
  EXPECT_GT(MaxRootError(plain.root_world[0], s.truth[0].trans), 2 * err_robust);
}

TEST(GlobalOpt, LowConfidenceKeypointsAreDropped) {
  const test::Scene s = MakeScene({});
  GlobalOptInput in = MakeOptInput(s);
  // Garbage with confidence 0.2 everywhere in the second half: below min_conf, so ignored.
  for (int t = s.T / 2; t < s.T; ++t)
    for (int j = 0; j < kNumJoints; ++j) {
      in.people[0].keypoints_px(t, 3 * j) += 80;
      in.people[0].keypoints_px(t, 3 * j + 2) = 0.2;
    }
  const GlobalOptResult r = OptimizeGlobal(DefaultBodyModel(), in, MovingCameraOptions());
  EXPECT_LT(MaxRootError(r.root_world[0], s.truth[0].trans), 0.05);
}

TEST(GlobalOpt, InvisibleFramesFollowThePrediction) {
  const test::Scene s = MakeScene({});
  GlobalOptInput in = MakeOptInput(s);
  for (int t = 30; t < 60; ++t) in.people[0].visible[t] = false;
  GlobalOptOptions o = MovingCameraOptions();
  const GlobalOptResult r = OptimizeGlobal(DefaultBodyModel(), in, o);
  // Occluded frames are bridged by the ego trajectory and camera smoothness.
  EXPECT_LT(MaxRootError(r.root_world[0], s.truth[0].trans), 0.08) << r.report;
}

// reg_dxy_visible_scale: with a prediction that walks at half the true pace, E_reg on the
// visible steps drags the solution toward it; scaled down there, the evidence sets the steps.
TEST(GlobalOpt, VisibleStepScaleLetsTheEvidenceSetTheSpeed) {
  test::SceneOptions so;
  so.cam_speed_m_s = 0.0;
  const test::Scene s = MakeScene(so);
  GlobalOptInput in = MakeOptInput(s);
  for (int t = 1; t < in.people[0].ego_pred.rows(); ++t)
    in.people[0].ego_pred.block<1, 2>(t, kEgoDxy) *= 0.5;
  GlobalOptOptions o;
  const GlobalOptResult full = OptimizeGlobal(DefaultBodyModel(), in, o);
  o.weights.reg_dxy_visible_scale = 1e-3;
  const GlobalOptResult scaled = OptimizeGlobal(DefaultBodyModel(), in, o);
  const double e_full = MaxRootError(full.root_world[0], s.truth[0].trans);
  const double e_scaled = MaxRootError(scaled.root_world[0], s.truth[0].trans);
  std::printf("half-speed prediction: root error %.3f m with E_reg on every step, %.3f m scaled on visible steps\n", e_full,
              e_scaled);
  EXPECT_LT(e_scaled, 0.5 * e_full);
}

// optimize_focal: a walk towards a static camera, seen through intrinsics of half the true
// focal length (the estimator read its depths through them too, so they are halved). The
// evidence then shows the walk at half its pace in depth; with the focal scale free, E_reg's
// metric steps set it back to 2 and the trajectory to the truth.
TEST(GlobalOpt, FocalScaleRestoresTheDepthOfApproximateIntrinsics) {
  test::SceneOptions so;
  so.cam_in_front = true;
  so.cam_follows = false;
  so.cam_distance_m = 9.0;
  const test::Scene s = MakeScene(so);
  GlobalOptInput in = MakeOptInput(s);
  in.K[0](0, 0) *= 0.5, in.K[0](1, 1) *= 0.5;
  for (GlobalOptPerson& p : in.people) p.est_root_cam.col(2) *= 0.5;
  for (int t = 0; t < s.T; ++t) {
    const GlobalOptPerson& p = in.people[0];
    in.init_cam_from_world[t] = CameraFromPersonPose(p.init_root_world.row(t).transpose(), p.init_orient_world.row(t).transpose(),
                                                     p.est_root_cam.row(t).transpose(), p.est_orient_cam.row(t).transpose());
  }
  GlobalOptOptions o;
  o.weights.cam_centre_smooth = 1e3;
  o.weights.cam_rot_smooth = 1e3;
  const GlobalOptResult held = OptimizeGlobal(DefaultBodyModel(), in, o);
  o.optimize_focal = true;
  const GlobalOptResult free = OptimizeGlobal(DefaultBodyModel(), in, o);
  const double e_held = MaxRootError(held.root_world[0], s.truth[0].trans);
  const double e_free = MaxRootError(free.root_world[0], s.truth[0].trans);
  std::printf("half focal: root error %.3f m with the focal held, %.3f m with it free (scale %.3f)\n", e_held, e_free,
              free.focal_scale);
  EXPECT_EQ(held.focal_scale, 1.0);
  EXPECT_NEAR(free.focal_scale, 2.0, 0.15) << free.report;  // the default prior (10) holds it a little towards 1
  EXPECT_LT(e_free, 0.25 * e_held);
  EXPECT_LT(e_free, 0.1);
  o.weights.focal_prior = 1.0;
  const GlobalOptResult weak = OptimizeGlobal(DefaultBodyModel(), in, o);
  EXPECT_NEAR(weak.focal_scale, 2.0, 0.03) << weak.report;
  EXPECT_LT(MaxRootError(weak.root_world[0], s.truth[0].trans), e_free);
  // A known scale (min = max) is used as given.
  o.focal_scale_min = o.focal_scale_max = 2.0;
  EXPECT_DOUBLE_EQ(OptimizeGlobal(DefaultBodyModel(), in, o).focal_scale, 2.0);
  o.focal_scale_min = 3.0;
  EXPECT_THROW(OptimizeGlobal(DefaultBodyModel(), in, o), Error);
}

// visible_step_rms: E_reg's step residual (dx, dy) on the visible steps at the optimum, in m/s
// (the pipeline's static-camera test reads it). With the true cameras held and the evidence
// holding the trajectory, an exact prediction leaves no residual and one at half the pace
// leaves half the true speed, but not on the steps next to an occlusion.
TEST(GlobalOpt, VisibleStepRmsIsTheStepResidualInMetresPerSecond) {
  test::SceneOptions so;
  so.cam_follows = false;
  const test::Scene s = MakeScene(so);
  GlobalOptInput in = MakeOptInput(s);
  in.init_cam_from_world = s.cam_from_world;
  for (int t = 40; t < 50; ++t) in.people[0].visible[t] = false;
  GlobalOptOptions o;
  o.optimize_cameras = false;
  o.weights.reg_dxy = 1e-6;  // the evidence, not E_reg, sets the steps
  const GlobalOptResult exact = OptimizeGlobal(DefaultBodyModel(), in, o);
  EXPECT_LT(exact.visible_step_rms, 0.02);
  double sum = 0;
  int n = 0;
  for (int t = 1; t < s.T; ++t) {
    if (!(in.people[0].visible[t - 1] && in.people[0].visible[t])) continue;
    sum += (s.truth[0].trans.row(t).head<2>() - s.truth[0].trans.row(t - 1).head<2>()).squaredNorm() * s.fps * s.fps;
    ++n;
  }
  const double speed_rms = std::sqrt(sum / n);
  ASSERT_GT(speed_rms, 0.2);
  for (int t = 1; t < s.T; ++t) in.people[0].ego_pred.block<1, 2>(t, kEgoDxy) *= 0.5;
  for (int t = 40; t < 50; ++t) in.people[0].ego_pred.block<1, 2>(t, kEgoDxy) *= 10;  // off, but occluded
  const GlobalOptResult half = OptimizeGlobal(DefaultBodyModel(), in, o);
  std::printf("visible-step residual: %.4f m/s with the exact prediction, %.3f at half the pace (true speed %.3f m/s)\n",
              exact.visible_step_rms, half.visible_step_rms, speed_rms);
  EXPECT_NEAR(half.visible_step_rms, 0.5 * speed_rms, 0.05 * speed_rms);
}

// cam_rot_smooth_unseen_scale: a static camera, a person unseen for 30 frames, and a
// prediction that walks 3 times too far in that gap. With the pipeline's rotation prior alone the camera
// turns across the gap, where nothing sees it, to carry the person where E_reg wants him, and
// every frame after the gap is off; held there by a stiffer rotation prior it turns by a
// third as much (measured 16.1 against 4.9 deg; root error after the gap 1.70 against 1.06 m,
// the rest from the camera centre, which slides instead).
TEST(GlobalOpt, UnseenRotationScaleHoldsTheCameraAcrossAGap) {
  test::SceneOptions so;
  so.cam_follows = false;
  const test::Scene s = MakeScene(so);
  GlobalOptInput in = MakeOptInput(s);
  for (int t = 30; t < 60; ++t) in.people[0].visible[t] = false;
  for (int t = 30; t <= 60; ++t) in.people[0].ego_pred.block<1, 2>(t, kEgoDxy) *= 3;
  GlobalOptOptions o;
  o.weights.cam_rot_smooth = 1e3;  // the pipeline's camera priors
  o.weights.cam_centre_smooth = 1e3;
  const GlobalOptResult free_cam = OptimizeGlobal(DefaultBodyModel(), in, o);
  o.weights.cam_rot_smooth_unseen_scale = 1e3;
  const GlobalOptResult held = OptimizeGlobal(DefaultBodyModel(), in, o);
  const double e_free = MaxCamRotErrorDeg(free_cam.cam_from_world, s.cam_from_world);
  const double e_held = MaxCamRotErrorDeg(held.cam_from_world, s.cam_from_world);
  const double r_free = MaxRootError(free_cam.root_world[0].bottomRows(30), s.truth[0].trans.bottomRows(30));
  const double r_held = MaxRootError(held.root_world[0].bottomRows(30), s.truth[0].trans.bottomRows(30));
  std::printf("prediction 3x too far in a 30-frame gap: camera rotation error %.2f deg (root error after the gap %.3f m) "
              "with the pipeline's prior, %.2f deg (%.3f m) with it 1e3 times stiffer on unseen steps\n",
              e_free, r_free, e_held, r_held);
  EXPECT_GT(e_free, 1.0);
  EXPECT_LT(e_held, 0.5 * e_free);
  EXPECT_LT(r_held, 0.75 * r_free);  // the centre prior still lets the camera slide
}

TEST(GlobalOpt, PenetrationTermPushesOverlappingPeopleApart) {
  test::SceneOptions so;
  so.people = 2;
  so.frames = 30;
  so.person_spacing_m = 0.1;  // nearly on top of each other
  const test::Scene s = MakeScene(so);
  GlobalOptInput in = MakeOptInput(s);
  for (GlobalOptPerson& p : in.people) p.visible.assign(s.T, false);  // no video evidence
  GlobalOptOptions o = MovingCameraOptions();
  const double d_off = (OptimizeGlobal(DefaultBodyModel(), in, o).root_world[1].row(10) -
                        OptimizeGlobal(DefaultBodyModel(), in, o).root_world[0].row(10))
                           .norm();
  o.weights.pen = 1e4;
  const GlobalOptResult r = OptimizeGlobal(DefaultBodyModel(), in, o);
  const double d_on = (r.root_world[1].row(10) - r.root_world[0].row(10)).norm();
  EXPECT_GT(d_on, d_off + 0.05);
}

TEST(GlobalOpt, BadSizesNameTheField) {
  const test::Scene s = MakeScene({});
  GlobalOptInput in = MakeOptInput(s);
  in.people[0].ego_pred.conservativeResize(s.T, 9);
  try {
    OptimizeGlobal(DefaultBodyModel(), in);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("people[0].ego_pred"), std::string::npos) << e.what();
  }
  in = MakeOptInput(s);
  in.init_cam_from_world.pop_back();
  EXPECT_THROW(OptimizeGlobal(DefaultBodyModel(), in), Error);
}

TEST(GlobalOpt, CameraFromPersonPoseInvertsTheEstimate) {
  const Vec3 p_world(1, 2, 0.9), aa_world(0.3, -0.2, 1.1), p_cam(0.2, -0.1, 4.0), aa_cam(-1.0, 0.4, 0.2);
  const Eigen::Matrix4d C = CameraFromPersonPose(p_world, aa_world, p_cam, aa_cam);
  EXPECT_LT((C.topLeftCorner<3, 3>() * p_world + C.topRightCorner<3, 1>() - p_cam).norm(), 1e-12);
  EXPECT_LT(rot::GeodesicAngle<double>(Mat3(C.topLeftCorner<3, 3>() * rot::AxisAngleToMatrix<double>(aa_world)),
                                       rot::AxisAngleToMatrix<double>(aa_cam)),
            1e-9);
}

}  // namespace
}  // namespace glamr

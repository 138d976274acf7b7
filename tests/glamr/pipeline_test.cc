#include "src/glamr/pipeline.h"
#include "src/motion/motion_match.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "src/core/error.h"
#include "src/core/npy.h"
#include "src/core/rotation.h"
#include "src/motion/ego_trajectory.h"
#include "src/glamr/observations.h"
#include "src/nn/infiller.h"
#include "src/nn/trajpred.h"
#include "tests/glamr/scene_fixture.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// Writes the scene's estimates with every person visible except `person` over [from, to), as
// `dir`/obs.npz, and loads them back.
Observations ObsWithGap(const test::Scene& s, const std::string& dir, int person, int from, int to) {
  std::vector<std::vector<bool>> vis(s.truth.size(), std::vector<bool>(s.T, true));
  for (int t = from; t < to; ++t) vis[person][t] = false;
  test::WriteObsNpz(s, dir + "/obs.npz", vis);
  return LoadObservations(dir + "/obs.npz");
}

// Freshly initialised (untrained) networks, seeded.
// A one-person scene of `frames` frames whose person is occluded on [from, to).
struct SceneWithGap {
  test::Scene s;
  std::string dir;
  Observations obs;
  SceneWithGap(int frames, const std::string& name, int from, int to) : s(Make(frames)), dir(test::TempDir(name)) {
    obs = ObsWithGap(s, dir, 0, from, to);
  }
  static test::Scene Make(int frames) {
    test::SceneOptions so;
    so.frames = frames;
    return test::MakeScene(so);
  }
};

struct UntrainedNetworks {
  nn::Infiller infiller{nn::InfillerConfig{}, 3};
  nn::TrajPredictor predictor{nn::TrajPredConfig{}, 4};
};

TEST(Observations, LoadsTheBenchmarkFormat) {
  const test::Scene s = test::MakeScene({});
  const Observations o = ObsWithGap(s, test::TempDir("obs"), 0, 20, 40);
  EXPECT_EQ(o.num_people, 1);
  EXPECT_EQ(o.num_frames, s.T);
  EXPECT_FALSE(o.visible[0][25]);
  EXPECT_TRUE(o.visible[0][45]);
  EXPECT_NEAR((o.K[3] - s.K).norm(), 0, 1e-12);
  EXPECT_NEAR((o.est_root_cam[0].row(5) - s.est_root_cam[0].row(5)).norm(), 0, 1e-12);
  EXPECT_NEAR(o.keypoints_px[0](7, 3 * 5 + 1), s.keypoints[0](7, 3 * 5 + 1), 1e-12);
  EXPECT_EQ(o.est_betas[0].cols(), 10);
}

TEST(Observations, MissingOrInconsistentFieldsAreNamed) {
  const test::Scene s = test::MakeScene({});
  const std::string dir = test::TempDir("obs-bad");
  test::WriteObsNpz(s, dir + "/obs.npz");
  NpzMap m = ReadNpz(dir + "/obs.npz");

  NpzMap missing = m;
  missing.erase("est_root_orient_cam");
  WriteNpz(dir + "/missing.npz", missing);
  EXPECT_NE(ErrorOf([&] { LoadObservations(dir + "/missing.npz"); }).find("'est_root_orient_cam' is missing"), std::string::npos);

  NpzMap wrong = m;
  wrong["est_pose_body"] = NdArray::From<double>({1, s.T, 63}, std::vector<double>(s.T * 63, 0.0));
  WriteNpz(dir + "/wrong.npz", wrong);
  const std::string e = ErrorOf([&] { LoadObservations(dir + "/wrong.npz"); });
  EXPECT_NE(e.find("'est_pose_body' has shape (1, 90, 63), expected (1, 90, 69)"), std::string::npos) << e;

  NpzMap nan = m;
  std::vector<double> rc = m["est_root_cam"].As<double>();
  rc[3 * 4 + 1] = std::nan("");
  nan["est_root_cam"] = NdArray::From<double>({1, s.T, 3}, rc);
  WriteNpz(dir + "/nan.npz", nan);
  EXPECT_NE(ErrorOf([&] { LoadObservations(dir + "/nan.npz"); }).find("non-finite value at person 0, frame 4"), std::string::npos);
}

TEST(Cleanup, DropsFlippedOrientations) {
  const int T = 30;
  Eigen::MatrixXd aa(T, 3);
  for (int t = 0; t < T; ++t) aa.row(t) << 0.02 * t, 1.0, 0.0;
  aa.row(10) << 0.2, 1.0 + M_PI, 0.0;  // a flip for one frame
  aa.row(11) << 0.22, 1.0 + 2.0, 0.0;  // and a wild one right after
  std::vector<bool> vis(T, true);
  vis[5] = false;
  std::vector<bool> dropped;
  const std::vector<bool> kept = DropOrientationFlips(aa, vis, M_PI / 3, &dropped);
  EXPECT_FALSE(kept[5]);  // invisible stays invisible
  EXPECT_FALSE(dropped[5]);
  EXPECT_FALSE(kept[10]);
  EXPECT_FALSE(kept[11]);
  EXPECT_TRUE(dropped[10] && dropped[11]);
  int n = 0;
  for (int t = 0; t < T; ++t) n += dropped[t];
  EXPECT_EQ(n, 2);
}

TEST(Cleanup, AcceptsATurnMadeWhileOccluded) {
  // The person turns by 90 degrees during a 40-frame occlusion: not a flip.
  const int T = 60;
  Eigen::MatrixXd aa(T, 3);
  for (int t = 0; t < T; ++t) aa.row(t) << 0.0, 0.0, t < 30 ? 0.0 : M_PI / 2;
  std::vector<bool> vis(T, true);
  for (int t = 10; t < 50; ++t) vis[t] = false;
  std::vector<bool> dropped;
  const std::vector<bool> kept = DropOrientationFlips(aa, vis, M_PI / 3, &dropped);
  for (int t = 50; t < T; ++t) EXPECT_TRUE(kept[t]) << t;
  // A short occlusion (3 frames) still compares across it.
  for (int t = 10; t < 50; ++t) vis[t] = t >= 27 && t < 30 ? false : true;
  aa.row(30) << 0.0, M_PI, 0.0;
  const std::vector<bool> k2 = DropOrientationFlips(aa, vis, M_PI / 3);
  EXPECT_FALSE(k2[30]);
}

TEST(Cleanup, InterpolatesShapes) {
  Eigen::MatrixXd b(5, 2);
  b << 0, 0, 9, 9, 2, 4, 9, 9, 9, 9;
  const Eigen::MatrixXd r = InterpolateRows(b, {false, false, true, false, true});
  EXPECT_DOUBLE_EQ(r(0, 1), 4);
  EXPECT_DOUBLE_EQ(r(3, 0), 5.5);
  EXPECT_DOUBLE_EQ(r(3, 1), 6.5);
  EXPECT_THROW(InterpolateRows(b, {false, false, false, false, false}), Error);
}

TEST(Pipeline, CamerasInitialiseFromThePersonAndInterpolate) {
  const test::Scene s = test::MakeScene({});
  std::vector<bool> vis(s.T, true);
  for (int t = 30; t < 50; ++t) vis[t] = false;
  const std::vector<Eigen::Matrix4d> C =
      InitialCameras(s.truth[0].trans, s.truth[0].root_orient, s.est_root_cam[0], s.est_orient_cam[0], vis);
  EXPECT_LT((C[10] - s.cam_from_world[10]).norm(), 1e-9);
  // The truth pans smoothly, so the interpolated frames are close to it.
  EXPECT_LT(test::MaxCamRotErrorDeg({C[40]}, {s.cam_from_world[40]}), 2.0);
}

TEST(Pipeline, PlaceTrajectoryMovesFrameFOnTarget) {
  const test::Scene s = test::MakeScene({});
  Eigen::MatrixXd tr = s.truth[0].trans, ori = s.truth[0].root_orient;
  PlaceTrajectory(12, Eigen::Vector2d(5, -3), 1.0, &tr, &ori);
  EXPECT_NEAR(tr(12, 0), 5, 1e-12);
  EXPECT_NEAR(tr(12, 1), -3, 1e-12);
  EXPECT_NEAR(tr(12, 2), s.truth[0].trans(12, 2), 1e-12);
  EXPECT_NEAR(RootHeading(rot::AxisAngleToQuat<double>(ori.row(12).transpose())), 1.0, 1e-9);
  // Rigid: step lengths are kept.
  EXPECT_NEAR((tr.row(40) - tr.row(12)).norm(), (s.truth[0].trans.row(40) - s.truth[0].trans.row(12)).norm(), 1e-9);
}

TEST(Pipeline, RunsEndToEndWithUntrainedNetworks) {
  // Untrained networks give a poor prediction, but every stage runs and the output is complete.
  test::SceneOptions so;
  so.people = 2;
  so.frames = 60;
  so.cam_distance_m = 6;
  const test::Scene s = test::MakeScene(so);
  const std::string dir = test::TempDir("pipeline");
  const Observations obs = ObsWithGap(s, dir, 1, 20, 35);
  const UntrainedNetworks nets;
  const nn::Infiller& infiller = nets.infiller;
  const nn::TrajPredictor& predictor = nets.predictor;
  PipelineConfig config;
  config.num_samples = 2;
  config.stage4.max_iterations = 10;
  config.static_camera_candidate = false;  // the free-camera runs alone (the held static camera: below)
  const PipelineResult r = RunPipeline(DefaultBodyModel(), obs, infiller, predictor, config);
  ASSERT_EQ(r.people.size(), 2u);
  EXPECT_EQ(r.cam_from_world.size(), static_cast<size_t>(s.T));
  // Visible frames keep the estimated body pose; the gap was filled.
  EXPECT_LT((r.people[1].pose_body.row(10) - s.truth[1].pose_body.row(10)).norm(), 1e-9);
  EXPECT_FALSE(r.people[1].visible_used[25]);
  EXPECT_TRUE(r.people[1].pose_body.allFinite());
  EXPECT_EQ(r.people[0].pose_body_samples.size(), 2u);
  EXPECT_LE(r.stage4_final_cost, r.stage4_initial_cost);
  // Stage IV makes the cameras see each person roughly where the estimates say (the untrained
  // predictor pulls the other way).
  for (int i = 0; i < 2; ++i) {
    const Eigen::Matrix4d& C = r.cam_from_world[10];
    const Eigen::Vector3d pc = C.topLeftCorner<3, 3>() * r.people[i].root_world.row(10).transpose() + C.topRightCorner<3, 1>();
    EXPECT_LT((pc - s.est_root_cam[i].row(10).transpose()).norm(), 0.3) << "person " << i;
  }

  // Three Stage III candidates: each goes through Stage IV and the lowest final energy is kept.
  PipelineConfig three = config;
  three.trajpred_candidates = 3;
  const PipelineResult r3 = RunPipeline(DefaultBodyModel(), obs, infiller, predictor, three);
  ASSERT_EQ(r3.stage4_candidate_costs.size(), 3u);
  EXPECT_EQ(r3.stage4_candidate_costs[0], r.stage4_final_cost);  // candidate 0 is the single-candidate run
  const double lowest = *std::min_element(r3.stage4_candidate_costs.begin(), r3.stage4_candidate_costs.end());
  EXPECT_EQ(r3.stage4_final_cost, lowest);
  EXPECT_EQ(r3.stage4_candidate_costs[r3.stage4_candidate], lowest);

  // Speed factors multiply the candidates (each its own Stage IV run); the static-camera start
  // adds one more. Factor 1 alone is the single-candidate run; another factor changes the run.
  PipelineConfig scaled = config;
  scaled.trajpred_speed_scales = {1.0, 1.5};
  scaled.static_camera_start = true;
  const PipelineResult rsc = RunPipeline(DefaultBodyModel(), obs, infiller, predictor, scaled);
  ASSERT_EQ(rsc.stage4_candidate_costs.size(), 3u);
  EXPECT_EQ(rsc.stage4_candidate_costs[0], r.stage4_final_cost);
  EXPECT_NE(rsc.stage4_candidate_costs[1], r.stage4_final_cost);
  EXPECT_NE(rsc.stage4_candidate_costs[2], r.stage4_final_cost);
  EXPECT_EQ(rsc.stage4_final_cost, *std::min_element(rsc.stage4_candidate_costs.begin(), rsc.stage4_candidate_costs.end()));
  if (rsc.stage4_candidate == 2) {  // the static start begins with one camera on every frame
    EXPECT_TRUE(rsc.init_cam_from_world.front().isApprox(rsc.init_cam_from_world.back()));
  }

  // The static-camera candidate: one more run with every camera held at the level static
  // camera; it wins when its visible-step residual is at most the threshold. At 10 m/s it wins
  // here, and the cameras are one static camera; at 0 the free-camera run is kept unchanged.
  PipelineConfig held = config;
  held.static_camera_candidate = true;
  held.static_camera_max_step_rms = 10;
  held.static_camera_min_step_ratio = 0;
  const PipelineResult rh = RunPipeline(DefaultBodyModel(), obs, infiller, predictor, held);
  ASSERT_EQ(rh.stage4_candidate_costs.size(), 2u);
  ASSERT_EQ(rh.stage4_candidate_step_rms.size(), 2u);
  EXPECT_EQ(rh.stage4_candidate_costs[0], r.stage4_final_cost);
  EXPECT_EQ(rh.stage4_candidate, 1);
  EXPECT_GT(rh.stage4_candidate_step_rms[1], 0.0);
  EXPECT_LT(rh.stage4_candidate_step_rms[1], 10.0);
  for (int t = 0; t < s.T; ++t) {
    EXPECT_TRUE(rh.cam_from_world[t].isApprox(rh.cam_from_world[0], 1e-9)) << t;
    EXPECT_TRUE(rh.cam_from_world[t].isApprox(rh.init_cam_from_world[t], 1e-9)) << t;
  }
  EXPECT_FALSE(rh.cam_from_world[0].isApprox(r.cam_from_world[0], 1e-3));
  held.static_camera_max_step_rms = 10;
  held.static_camera_min_step_ratio = 100;  // the free run fits Stage III's steps well enough: kept
  EXPECT_EQ(RunPipeline(DefaultBodyModel(), obs, infiller, predictor, held).stage4_candidate, 0);
  held.static_camera_max_step_rms = 0;
  held.static_camera_min_step_ratio = 0;
  const PipelineResult rf = RunPipeline(DefaultBodyModel(), obs, infiller, predictor, held);
  EXPECT_EQ(rf.stage4_candidate, 0);
  EXPECT_EQ(rf.stage4_final_cost, r.stage4_final_cost);
  EXPECT_TRUE(rf.cam_from_world[10].isApprox(r.cam_from_world[10], 1e-12));

  // infill_sample (the default): Stage II's sample 0 is a seeded prior sample; visible frames
  // keep the estimate, the gap differs from the prior mean's, and the seed reproduces it.
  ASSERT_TRUE(config.infill_sample);
  PipelineConfig mean_cfg = config;
  mean_cfg.infill_sample = false;
  const PipelineResult& rs = r;
  const PipelineResult rs2 = RunPipeline(DefaultBodyModel(), obs, infiller, predictor, config);
  const PipelineResult rm = RunPipeline(DefaultBodyModel(), obs, infiller, predictor, mean_cfg);
  EXPECT_EQ(rs.people[1].pose_body.row(10), rm.people[1].pose_body.row(10));
  EXPECT_GT((rs.people[1].pose_body.row(25) - rm.people[1].pose_body.row(25)).norm(), 1e-6);
  EXPECT_EQ(rs.people[1].pose_body, rs2.people[1].pose_body);
  EXPECT_EQ(rs.people[1].pose_body, rs.people[1].pose_body_samples.at(0));

  // infill_match: the last sample is library motion (MotionMatchInfill of the estimates), the
  // others the network's; without the database the run is refused.
  PipelineConfig match_cfg = config;
  match_cfg.match_motions = "lib";
  match_cfg.match_samples = 1;
  EXPECT_THROW(RunPipeline(DefaultBodyModel(), obs, infiller, predictor, match_cfg), Error);
  MotionClip lib;
  lib.name = "library";
  lib.pose_body = obs.est_pose_body[1];
  lib.trans = lib.root_orient = Eigen::MatrixXd::Zero(lib.pose_body.rows(), 3);
  const MotionMatchDatabase db = MotionMatchDatabase::Build({lib});
  const PipelineResult rmm = RunPipeline(DefaultBodyModel(), obs, infiller, predictor, match_cfg, nullptr, &db);
  MotionMatchOptions mo;
  mo.num_samples = 1;
  ASSERT_EQ(rmm.people[1].pose_body_samples.size(), rs.people[1].pose_body_samples.size());
  EXPECT_EQ(rmm.people[1].pose_body_samples.back(), MotionMatchInfill(db, obs.est_pose_body[1], rmm.people[1].visible_used, mo).at(0));
  ASSERT_EQ(config.num_samples, 2);
  EXPECT_LT((rmm.people[1].pose_body - rs.people[1].pose_body).cwiseAbs().maxCoeff(), 1e-4);  // sample 0: the network's (a smaller batch: float rounding)
  EXPECT_EQ(rmm.people[1].visible_used, rs.people[1].visible_used);
  // ... and it is not the network's sample 1 it replaces: the gaps hold other motion.
  EXPECT_GT((rmm.people[1].pose_body_samples.back() - rs.people[1].pose_body_samples.back()).cwiseAbs().maxCoeff(), 1e-3);

  // trajectory_match: Stage III's steps replaced by those of the library motion that moves like
  // each person; the library here is person 1's own body motion walking straight at 0.9 m/s,
  // so person 1's initial trajectory steps 0.03 m a frame.
  PipelineConfig tm_cfg = config;
  tm_cfg.traj_match_motions = "lib";
  tm_cfg.traj_match_weight = tm_cfg.traj_match_occluded_weight = 1.0;
  tm_cfg.traj_match_matches = 1;  // the exact match alone
  EXPECT_THROW(RunPipeline(DefaultBodyModel(), obs, infiller, predictor, tm_cfg), Error);
  MotionClip walk = lib;
  for (int t = 0; t < walk.trans.rows(); ++t) walk.trans.row(t) << 0.03 * t, 0.0, 0.9;
  walk.root_orient = rot::QuatToAxisAngle<double>(BaseOrientation()).transpose().replicate(walk.trans.rows(), 1);  // facing +x
  const MotionMatchDatabase walk_db = MotionMatchDatabase::Build({walk});
  const PipelineResult rtm = RunPipeline(DefaultBodyModel(), obs, infiller, predictor, tm_cfg, nullptr, nullptr, &walk_db);
  auto median_step = [](const Eigen::MatrixXd& root) {
    std::vector<double> steps;
    for (int t = 1; t < root.rows(); ++t) steps.push_back((root.row(t) - root.row(t - 1)).head<2>().norm());
    std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
    return steps[steps.size() / 2];
  };
  EXPECT_NEAR(median_step(rtm.people[1].init_root_world), 0.03, 0.003);
  EXPECT_GT(std::abs(median_step(r.people[1].init_root_world) - 0.03), 0.003);  // the untrained predictor's steps are others

  WriteResultNpz(dir + "/res/result.npz", r);
  const NpzMap m = ReadNpz(dir + "/res/result.npz");
  for (const char* name : {"trans", "root_orient", "pose_body", "betas", "betas_per_frame", "joints_world", "cam_from_world",
                           "infilled", "timings_s", "timing_stages", "time_optimize_s", "pose_body_samples"})
    EXPECT_TRUE(m.count(name)) << name;
  EXPECT_EQ(m.at("trans").shape, (std::vector<int64_t>{2, s.T, 3}));
  EXPECT_EQ(m.at("joints_world").shape, (std::vector<int64_t>{2, s.T, 24, 3}));
  EXPECT_EQ(m.at("cam_from_world").shape, (std::vector<int64_t>{s.T, 4, 4}));
  EXPECT_EQ(m.at("pose_body_samples").shape, (std::vector<int64_t>{2, 2, s.T, 69}));
  EXPECT_EQ(m.at("betas").shape, (std::vector<int64_t>{2, 10}));
  const std::vector<bool> infilled = m.at("infilled").As<bool>();
  EXPECT_TRUE(infilled[s.T + 25]);
  EXPECT_FALSE(infilled[25]);
  EXPECT_NE(m.at("timing_stages").AsString().find("optimize"), std::string::npos);
}

// The diagnostic "oracle Stage III": the true trajectories replace the (here untrained)
// predictor, so a moving camera and a 20-frame occlusion are recovered to a few centimetres.
TEST(Pipeline, MoreShapeCoefficientsThanTheBodyAreNamed) {
  test::SceneOptions so;
  so.frames = 20;
  const test::Scene s = test::MakeScene(so);
  const std::string dir = test::TempDir("pipeline-betas");
  Observations obs = ObsWithGap(s, dir, 0, 5, 8);
  const int B = DefaultBodyModel().num_betas();
  obs.est_betas[0].conservativeResize(Eigen::NoChange, B + 2);
  obs.est_betas[0].rightCols(2).setZero();
  const UntrainedNetworks nets;
  const std::string e = ErrorOf([&] { RunPipeline(DefaultBodyModel(), obs, nets.infiller, nets.predictor, PipelineConfig{}); });
  EXPECT_NE(e.find(obs.path + ": field 'est_betas' holds " + std::to_string(B + 2) + " shape coefficients"), std::string::npos) << e;
}

TEST(Pipeline, OracleTrajectoryReplacesTheUntrainedPredictor) {
  test::SceneOptions so;
  so.frames = 60;
  so.cam_speed_m_s = 0.5;
  const test::Scene s = test::MakeScene(so);
  const std::string dir = test::TempDir("pipeline-oracle");
  const Observations obs = ObsWithGap(s, dir, 0, 25, 45);
  const UntrainedNetworks nets;
  const nn::Infiller& infiller = nets.infiller;
  const nn::TrajPredictor& predictor = nets.predictor;
  NpzMap gt;
  gt["trans"] = NdArray::FromMatrix<double>(s.truth[0].trans);
  gt["trans"].shape = {1, s.T, 3};
  gt["root_orient"] = NdArray::FromMatrix<double>(s.truth[0].root_orient);
  gt["root_orient"].shape = {1, s.T, 3};
  WriteNpz(dir + "/gt.npz", gt);
  PipelineConfig config;
  // A dolly shot: the camera priors of a still camera (the pipeline's defaults) would fight it.
  config.stage4.weights.cam_rot_smooth = config.stage4.weights.cam_centre_smooth = 1e1;
  config.oracle_trajectory = dir + "/gt.npz";
  const PipelineResult r = RunPipeline(DefaultBodyModel(), obs, infiller, predictor, config);
  const PipelineResult u = RunPipeline(DefaultBodyModel(), obs, infiller, predictor, PipelineConfig{});
  // The gauge holds frame 0 where the initial trajectory put it, so with the oracle the result
  // is in the true world frame: positions themselves are compared.
  double worst_abs = 0;
  for (int t = 0; t < s.T; ++t)
    worst_abs = std::max(worst_abs, (r.people[0].root_world.row(t) - s.truth[0].trans.row(t)).norm());
  EXPECT_LT(worst_abs, 0.05);
  // Without it the world frame is the predictor's, so only the distance travelled from frame 0
  // is compared.
  auto error = [&](const PipelineResult& res) {
    double worst = 0;
    for (int t = 0; t < s.T; ++t) {
      const Eigen::Vector3d d = res.people[0].root_world.row(t) - res.people[0].root_world.row(0);
      const Eigen::Vector3d g = s.truth[0].trans.row(t) - s.truth[0].trans.row(0);
      worst = std::max(worst, (d.head<2>().norm() - g.head<2>().norm()) * (d.head<2>().norm() - g.head<2>().norm()));
    }
    return std::sqrt(worst);
  };
  EXPECT_LT(error(r), 0.05);
  EXPECT_GT(error(u), 3 * error(r));  // the untrained predictor is far off
  // Wrong shape: the file and the array are named.
  gt["trans"] = NdArray::FromMatrix<double>(Eigen::MatrixXd(s.truth[0].trans.topRows(s.T - 1)));
  gt["trans"].shape = {1, s.T - 1, 3};
  WriteNpz(dir + "/bad.npz", gt);
  config.oracle_trajectory = dir + "/bad.npz";
  const std::string e = ErrorOf([&] { RunPipeline(DefaultBodyModel(), obs, infiller, predictor, config); });
  EXPECT_NE(e.find("bad.npz"), std::string::npos) << e;
  EXPECT_NE(e.find("'trans'"), std::string::npos) << e;
}

// The oracle pose replaces exactly the frames Stage II fills, in the result and its samples.
TEST(Pipeline, OraclePoseReplacesTheInfilledFrames) {
  const SceneWithGap g(60, "pipeline-oracle-pose", 25, 45);
  const test::Scene& s = g.s;
  const std::string& dir = g.dir;
  const Observations& obs = g.obs;
  const UntrainedNetworks nets;
  NpzMap gt;
  gt["pose_body"] = NdArray::FromMatrix<double>(s.truth[0].pose_body);
  gt["pose_body"].shape = {1, s.T, 69};
  WriteNpz(dir + "/gt.npz", gt);
  PipelineConfig config;
  config.stage4.max_iterations = 1;
  config.num_samples = 2;
  const PipelineResult u = RunPipeline(DefaultBodyModel(), obs, nets.infiller, nets.predictor, config);
  config.oracle_pose = dir + "/gt.npz";
  const PipelineResult r = RunPipeline(DefaultBodyModel(), obs, nets.infiller, nets.predictor, config);
  const PersonResult& p = r.people[0];
  ASSERT_EQ(p.pose_body_samples.size(), 2u);
  double gap_infilled = 0;
  for (int t = 0; t < s.T; ++t) {
    const Eigen::RowVectorXd want = p.visible_used[t] ? u.people[0].pose_body.row(t) : s.truth[0].pose_body.row(t);
    EXPECT_EQ((p.pose_body.row(t) - want).cwiseAbs().maxCoeff(), 0.0) << "frame " << t;
    EXPECT_EQ((p.pose_body_samples[1].row(t) - (p.visible_used[t] ? u.people[0].pose_body_samples[1].row(t) : want))
                  .cwiseAbs()
                  .maxCoeff(),
              0.0)
        << "frame " << t;
    if (!p.visible_used[t]) gap_infilled = std::max(gap_infilled, (u.people[0].pose_body.row(t) - want).cwiseAbs().maxCoeff());
  }
  EXPECT_GT(gap_infilled, 1e-3);  // the untrained infiller's frames were not the truth
  gt["pose_body"] = NdArray::FromMatrix<double>(Eigen::MatrixXd(s.truth[0].pose_body.topRows(s.T - 1)));
  gt["pose_body"].shape = {1, s.T - 1, 69};
  WriteNpz(dir + "/bad.npz", gt);
  config.oracle_pose = dir + "/bad.npz";
  const std::string e = ErrorOf([&] { RunPipeline(DefaultBodyModel(), obs, nets.infiller, nets.predictor, config); });
  EXPECT_NE(e.find("bad.npz"), std::string::npos) << e;
  EXPECT_NE(e.find("'pose_body'"), std::string::npos) << e;
}

// models.infiller_coarse: a coarse infiller whose training metadata records its frame step gives
// keyframes inside gaps of at least coarse_min_gap frames; shorter gaps and visible frames are
// as without it. One without a recorded step, or a path without the loaded weights, is refused.
TEST(Pipeline, CoarseInfillerGivesKeyframesInLongGaps) {
  const SceneWithGap g(120, "pipeline-coarse", 20, 100);
  const Observations& obs = g.obs;
  const UntrainedNetworks nets;
  nn::Infiller(nn::InfillerConfig{}, 7).Save(g.dir + "/coarse.pt", "{\"frame_step\": 4.0}");
  const nn::Infiller unrecorded(nn::InfillerConfig{}, 8);
  const nn::Infiller coarse = nn::Infiller::Load(g.dir + "/coarse.pt");
  PipelineConfig config;
  config.stage4.max_iterations = 1;
  const PipelineResult plain = RunPipeline(DefaultBodyModel(), obs, nets.infiller, nets.predictor, config);
  config.infiller_coarse_path = g.dir + "/coarse.pt";
  const PipelineResult r = RunPipeline(DefaultBodyModel(), obs, nets.infiller, nets.predictor, config, &coarse);
  const Eigen::MatrixXd& a = plain.people[0].pose_body;
  const Eigen::MatrixXd& b = r.people[0].pose_body;
  for (int t = 0; t < g.s.T; ++t) {
    if (r.people[0].visible_used[t]) {
      EXPECT_EQ(a.row(t), b.row(t)) << "visible frame " << t;
    }
  }
  EXPECT_GT((a.row(60) - b.row(60)).cwiseAbs().maxCoeff(), 1e-6);
  config.coarse_min_gap = 81;  // longer than the gap: the plain infill
  EXPECT_EQ(RunPipeline(DefaultBodyModel(), obs, nets.infiller, nets.predictor, config, &coarse).people[0].pose_body, a);
  std::string e = ErrorOf([&] { RunPipeline(DefaultBodyModel(), obs, nets.infiller, nets.predictor, config); });
  EXPECT_NE(e.find("no coarse infiller was given"), std::string::npos) << e;
  e = ErrorOf([&] { RunPipeline(DefaultBodyModel(), obs, nets.infiller, nets.predictor, config, &unrecorded); });
  EXPECT_NE(e.find("records frame step 0"), std::string::npos) << e;
}

// Heading and the rest of the orientation are interpolated apart: the heading linearly (the
// short way round through +-pi), the tilt by slerp; visible frames are kept.
TEST(Pipeline, OrientationInterpolationSeparatesTheHeading) {
  const int T = 12;
  std::vector<bool> vis(T, true);
  for (int t = 3; t < 9; ++t) vis[t] = false;  // gap [3, 9): ends at frames 2 and 9
  vis[0] = false;                              // a gap at the start holds the first visible frame
  const Quat b = BaseOrientation();
  auto orient = [&](double heading, double tilt) {
    const Quat q = rot::QuatMul<double>(rot::QuatMul<double>(rot::QuatFromHeading<double>(heading),
                                                             rot::AxisAngleToQuat<double>(Vec3(tilt, 0, 0))),
                                        b);
    return rot::QuatToAxisAngle<double>(q);
  };
  Eigen::MatrixXd o = Eigen::MatrixXd::Zero(T, 3);
  for (int t = 0; t < T; ++t) o.row(t) = orient(t <= 2 ? 3.0 : -3.0 + 0.01 * t, t <= 2 ? 0.1 : 0.3).transpose();
  const Eigen::MatrixXd r = InterpolateOrientationSeparateHeading(o, vis);
  for (int t : {1, 2, 9, 10, 11}) EXPECT_LT((r.row(t) - o.row(t)).norm(), 1e-12) << t;
  EXPECT_LT((r.row(0) - o.row(1)).norm(), 1e-12);
  // From 3.0 at frame 2 to -3.0 + 0.09 at frame 9 the short way is +0.373 rad through pi.
  const double h9 = -3.0 + 0.09, step = rot::WrapAngle(h9 - 3.0) / 7;
  EXPECT_GT(step, 0);
  for (int t = 3; t < 9; ++t) {
    const Quat q = rot::AxisAngleToQuat<double>(r.row(t).transpose());
    EXPECT_NEAR(rot::WrapAngle(RootHeading(q) - (3.0 + step * (t - 2))), 0, 1e-9) << t;
    // The tilt left after removing the heading moves from 0.1 to 0.3 rad linearly.
    const Quat rest = rot::RemoveHeading<double>(rot::QuatMul<double>(q, rot::QuatConj<double>(b)));
    EXPECT_NEAR(2 * std::atan2(rest(1), rest(0)), 0.1 + 0.2 * (t - 2) / 7.0, 1e-9) << t;
  }
  EXPECT_THROW(InterpolateOrientationSeparateHeading(o, std::vector<bool>(T, false)), Error);
}

// The authors' heading initialisation keeps the predicted steps, height and tilt and takes the
// heading of the estimates seen through the static camera.
TEST(Pipeline, EstimatedHeadingReplacesThePredictedOne) {
  test::SceneOptions so;
  so.frames = 60;
  const test::Scene s = test::MakeScene(so);  // a panning camera; frame 0's camera is the static one here
  std::vector<bool> vis(s.T, true);
  for (int t = 20; t < 40; ++t) vis[t] = false;
  // A prediction with the right steps but a drifting heading.
  Eigen::MatrixXd ego = GlobalToEgo(s.truth[0].trans, s.truth[0].root_orient);
  for (int t = 1; t < s.T; ++t) ego(t, kEgoDphi) = std::cos(0.02), ego(t, kEgoDphi + 1) = std::sin(0.02);
  const Eigen::MatrixXd out = EgoWithEstimatedHeading(ego, s.cam_from_world[0], s.est_root_cam[0], s.est_orient_cam[0], vis);
  EXPECT_LT((out.leftCols<kEgoDphi>() - ego.leftCols<kEgoDphi>()).norm(), 1e-12);
  Eigen::MatrixXd tr, ori;
  EgoToGlobal(out, &tr, &ori);
  // Seen through frame 0's camera, a visible frame's heading is the estimate's: the truth at
  // frame 0, and off by the camera's pan since then at later frames.
  const Mat3 R0 = s.cam_from_world[0].topLeftCorner<3, 3>();
  for (int t : {0, 10, 45, 59}) {
    const Mat3 Rw = R0.transpose() * rot::AxisAngleToMatrix<double>(s.est_orient_cam[0].row(t).transpose());
    EXPECT_NEAR(rot::WrapAngle(RootHeading(rot::AxisAngleToQuat<double>(ori.row(t).transpose())) -
                               RootHeading(rot::MatrixToQuat<double>(Rw))),
                0, 1e-9)
        << t;
  }
  EXPECT_NEAR(RootHeading(rot::AxisAngleToQuat<double>(ori.row(0).transpose())),
              RootHeading(rot::AxisAngleToQuat<double>(s.truth[0].root_orient.row(0).transpose())), 1e-9);
  EXPECT_THROW(EgoWithEstimatedHeading(ego.topRows(10), s.cam_from_world[0], s.est_root_cam[0], s.est_orient_cam[0], vis), Error);
}

// In the pipeline, the initial heading follows the estimates even when Stage III's (here an
// untrained network's) heading is wrong; the old initialisation keeps the wrong one.
TEST(Pipeline, InitialHeadingComesFromTheEstimates) {
  test::SceneOptions so;
  so.frames = 90;
  so.cam_distance_m = 8;
  so.cam_follows = false;  // a static camera: the estimates' heading seen through it is exact
  const test::Scene s = test::MakeScene(so);
  const std::string dir = test::TempDir("pipeline-heading");
  const Observations obs = ObsWithGap(s, dir, 0, 20, 35);
  const UntrainedNetworks nets;
  PipelineConfig config;
  config.stage4.max_iterations = 1;
  auto heading_error_deg = [&](const PipelineResult& r) {
    // Relative to frame 0, so that the world frames need not agree.
    const double h0 = RootHeading(rot::AxisAngleToQuat<double>(r.people[0].init_root_orient.row(0).transpose()));
    const double g0 = RootHeading(rot::AxisAngleToQuat<double>(s.truth[0].root_orient.row(0).transpose()));
    double worst = 0;
    for (int t = 0; t < s.T; ++t) {
      const double h = RootHeading(rot::AxisAngleToQuat<double>(r.people[0].init_root_orient.row(t).transpose())) - h0;
      const double g = RootHeading(rot::AxisAngleToQuat<double>(s.truth[0].root_orient.row(t).transpose())) - g0;
      worst = std::max(worst, std::abs(rot::WrapAngle(h - g)));
    }
    return worst * 180 / M_PI;
  };
  const PipelineResult r = RunPipeline(DefaultBodyModel(), obs, nets.infiller, nets.predictor, config);
  config.heading_from_estimates = false;
  const PipelineResult old = RunPipeline(DefaultBodyModel(), obs, nets.infiller, nets.predictor, config);
  // The camera pans by a few degrees over these 2 s; that is all the static camera gets wrong.
  double pan = 0;
  for (int t = 0; t < s.T; ++t) pan = std::max(pan, test::MaxCamRotErrorDeg({s.cam_from_world[0]}, {s.cam_from_world[t]}));
  const double h_new = heading_error_deg(r), h_old = heading_error_deg(old);
  std::printf("initial heading error: %.1f deg from the estimates (camera pan %.1f deg), %.1f deg from Stage III\n", h_new, pan, h_old);
  EXPECT_LT(h_new, 3.0);  // what is left: the turn inside the gap, interpolated
  EXPECT_GT(h_old, h_new + 5.0);
}

// A camera that pans to follow a walker (as the dynamic-h36m crop follows its person): the
// estimates seen through the first frame's camera turn the heading by the pan, so a step path
// held to that heading (the authors' parameterisation, fixed_travel_heading) bends the walk,
// while steps measured in the body's own heading (the default) let Stage III's forward steps
// turn the camera with the walker. Stage III is exact here; only the heading path differs.
TEST(Pipeline, StepsInTheBodysHeadingFollowAPanningCamera) {
  test::SceneOptions so;
  so.frames = 150;
  const test::Scene s = test::MakeScene(so);
  double pan = 0;
  for (int t = 0; t < s.T; ++t) pan = std::max(pan, test::MaxCamRotErrorDeg({s.cam_from_world[0]}, {s.cam_from_world[t]}));
  GlobalOptInput in = test::MakeOptInput(s);
  GlobalOptPerson& p = in.people[0];
  const Eigen::MatrixXd ego = EgoWithEstimatedHeading(p.ego_pred, s.cam_from_world[0], p.est_root_cam, p.est_orient_cam, p.visible);
  p.ego_pred = ego;
  EgoToGlobal(ego, &p.init_root_world, &p.init_orient_world);
  in.init_cam_from_world = InitialCameras(p.init_root_world, p.init_orient_world, p.est_root_cam, p.est_orient_cam, p.visible);
  GlobalOptOptions o = PipelineConfig{}.stage4;
  o.weights.reg_dphi = 0;  // the pipeline drops it with the estimated heading
  const GlobalOptResult body = OptimizeGlobal(DefaultBodyModel(), in, o);
  p.travel_heading.resize(s.T);
  for (int t = 0; t < s.T; ++t) p.travel_heading(t) = RootHeading(rot::AxisAngleToQuat<double>(p.init_orient_world.row(t).transpose()));
  const GlobalOptResult path = OptimizeGlobal(DefaultBodyModel(), in, o);
  const double e_init = test::MaxRootError(p.init_root_world, s.truth[0].trans);
  const double e_body = test::MaxRootError(body.root_world[0], s.truth[0].trans);
  const double e_path = test::MaxRootError(path.root_world[0], s.truth[0].trans);
  std::printf("camera panning %.1f deg: root error %.3f m at the start, %.3f m with steps in the body's heading, %.3f m along "
              "the initial heading path\n",
              pan, e_init, e_body, e_path);
  EXPECT_GT(pan, 20.0);
  EXPECT_GT(e_init, 0.5);
  // What is left with the body's heading is the rotation smoothness's price on a 60-degree pan.
  EXPECT_LT(e_body, 0.5);
  EXPECT_GT(e_path, 5 * e_body);
}

// A static camera seen through a crop window that swings sideways, and a little up and down
// (Dynamic Human3.6M's fake camera): the observations as the estimator gives them, in crop
// pixels with the crop's centre as principal point; the background's shift is the window's
// motion, reversed.
struct SwingingCropObs {
  test::Scene s;
  Observations obs;
  Eigen::MatrixXd shift;  // T x 2
  SwingingCropObs() {
    test::SceneOptions so;
    so.frames = 60;
    so.cam_follows = false;  // a static camera
    s = test::MakeScene(so);
    const std::string dir = test::TempDir("pipeline-crop");
    obs = ObsWithGap(s, dir, 0, 0, 0);
    shift = Eigen::MatrixXd::Zero(s.T, 2);
    for (int t = 0; t < s.T; ++t) {
      const double w = std::round(60 * std::sin(2 * M_PI * t / 40.0));  // the window's left edge, px
      const double h = std::round(8 * std::sin(2 * M_PI * t / 25.0));   // and top edge
      shift(t, 0) = -w, shift(t, 1) = -h;
      for (int j = 0; j < 24; ++j) obs.keypoints_px[0](t, 3 * j) -= w, obs.keypoints_px[0](t, 3 * j + 1) -= h;
      const Eigen::Vector3d X = obs.est_root_cam[0].row(t).transpose();
      Eigen::Vector3d px = s.K * (X / X.z());
      px.x() -= w, px.y() -= h;
      obs.est_root_cam[0].row(t) = (X.z() * (s.K.inverse() * px)).transpose();
    }
  }
};

TEST(Pipeline, WithBackgroundShiftRereadsTheEstimatesThroughTheShiftedIntrinsics) {
  const SwingingCropObs c;
  Observations o = c.obs;
  EXPECT_THROW(WithBackgroundShift(o), Error);  // no shift
  o.background_shift_px = c.shift;
  const Observations w = WithBackgroundShift(o);
  for (int t = 0; t < c.s.T; t += 7) {
    EXPECT_DOUBLE_EQ(w.K[t](0, 2), c.obs.K[t](0, 2) + c.shift(t, 0));
    EXPECT_DOUBLE_EQ(w.K[t](1, 2), c.obs.K[t](1, 2) + c.shift(t, 1));
    // Back where the static camera has the person (the scene's own estimate), at the same depth.
    EXPECT_LT((w.est_root_cam[0].row(t) - c.s.est_root_cam[0].row(t)).norm(), 1e-9) << t;
  }
}

TEST(Pipeline, CamerasFromTheBackgroundHoldTheCameraStill) {
  const SwingingCropObs c;
  const UntrainedNetworks nets;
  PipelineConfig config;
  config.background_cameras = true;
  Observations with = c.obs;
  with.background_shift_px = c.shift;
  const PipelineResult r = RunPipeline(DefaultBodyModel(), with, nets.infiller, nets.predictor, config);
  const PipelineResult free_cams = RunPipeline(DefaultBodyModel(), c.obs, nets.infiller, nets.predictor, config);  // no shift given
  EXPECT_EQ(r.background_shift_px, c.shift);
  EXPECT_EQ(free_cams.background_shift_px.size(), 0);
  // One still camera.
  double turn = 0, turn_free = 0;
  for (int t = 0; t < c.s.T; ++t) {
    turn = std::max(turn, test::MaxCamRotErrorDeg({r.cam_from_world[0]}, {r.cam_from_world[t]}));
    turn_free = std::max(turn_free, test::MaxCamRotErrorDeg({free_cams.cam_from_world[0]}, {free_cams.cam_from_world[t]}));
  }
  // The distance walked from frame 0 (the world frame is the untrained predictor's).
  auto error = [&](const PipelineResult& res) {
    double worst = 0;
    for (int t = 0; t < c.s.T; ++t) {
      const double d = (res.people[0].root_world.row(t) - res.people[0].root_world.row(0)).head<2>().norm();
      const double g = (c.s.truth[0].trans.row(t) - c.s.truth[0].trans.row(0)).head<2>().norm();
      worst = std::max(worst, std::abs(d - g));
    }
    return worst;
  };
  std::printf("crop swinging 120 px (16 px vertically): camera turn %.2f deg with the background's shift, %.2f deg without; distance error %.3f m "
              "against %.3f m\n",
              turn, turn_free, error(r), error(free_cams));
  EXPECT_LT(turn, 0.5);
  EXPECT_GT(turn_free, 2.0);
  // The untrained predictor's steps still pull against the estimates (a trained one walks with
  // them); with free cameras they take the whole trajectory, the cameras turning to fit.
  EXPECT_LT(error(r), 0.5);
  EXPECT_GT(error(free_cams), 4 * error(r));
  // The ablation without Stage III sees through the shifted intrinsics too.
  config.use_trajpred = false;
  const PipelineResult a = RunPipeline(DefaultBodyModel(), with, nets.infiller, nets.predictor, config);
  EXPECT_EQ(a.background_shift_px, c.shift);
  EXPECT_LT(error(a), 0.01);  // exact estimates through a camera held where it is
  // Given cameras (the SfM ablation's) hold the camera's turn already: no shift on top.
  config.fixed_cam_from_world = c.s.cam_from_world;
  EXPECT_EQ(RunPipeline(DefaultBodyModel(), with, nets.infiller, nets.predictor, config).background_shift_px.size(), 0);
}

TEST(PipelineConfig, MatchedConfigIsTheShippedOnePlusMotionMatching) {
  const std::string scenes = std::string(GLAMR_SOURCE_DIR) + "/scenes/";
  const PipelineConfig m = LoadPipelineConfig(scenes + "glamr-run-matched.yaml"), c = LoadPipelineConfig(scenes + "glamr-run.yaml");
  EXPECT_EQ(c.match_samples, 0);  // the shipped defaults need no library
  EXPECT_FALSE(c.TrajMatchOn());
  EXPECT_EQ(m.match_motions, "/tmp/glamr-motionlib");
  EXPECT_EQ(m.match_split, "train");
  EXPECT_EQ(m.match_samples, 1);
  EXPECT_EQ(m.traj_match_motions, m.match_motions);  // one database serves both
  EXPECT_EQ(m.traj_match_split, m.match_split);
  EXPECT_EQ(m.traj_match_window, 30);
  EXPECT_EQ(m.traj_match_matches, 5);
  EXPECT_EQ(m.traj_match_weight, 1.0);
  EXPECT_EQ(m.traj_match_occluded_weight, 0.5);
  // Stage III's matching (and its database) only where Stage III runs.
  EXPECT_TRUE(m.TrajMatchUsed());
  PipelineConfig no_traj = m, oracle = m;
  no_traj.use_trajpred = false;
  oracle.oracle_trajectory = "gt.npz";
  EXPECT_TRUE(no_traj.TrajMatchOn());
  EXPECT_FALSE(no_traj.TrajMatchUsed());
  EXPECT_FALSE(oracle.TrajMatchUsed());
  EXPECT_FALSE(c.TrajMatchUsed());
  EXPECT_FALSE(c.stage4.optimize_focal);  // the focal-length scale: on with matching only
  EXPECT_TRUE(m.stage4.optimize_focal);
  // Everything else as shipped.
  EXPECT_EQ(m.infiller_path, c.infiller_path);
  EXPECT_EQ(m.trajpred_path, c.trajpred_path);
  EXPECT_EQ(m.num_samples, c.num_samples);
  EXPECT_EQ(m.static_camera_candidate, c.static_camera_candidate);
  EXPECT_EQ(m.heading_from_estimates, c.heading_from_estimates);
  EXPECT_EQ(m.background_cameras, c.background_cameras);
  EXPECT_EQ(m.background_camera_smooth, c.background_camera_smooth);
  const GlobalOptWeights &a = m.stage4.weights, &b = c.stage4.weights;
  for (auto [x, y] : {std::pair{a.reg_dxy, b.reg_dxy}, {a.reg_z, b.reg_z}, {a.reg_eta, b.reg_eta}, {a.cam_rot_smooth, b.cam_rot_smooth},
                      {a.cam_centre_smooth, b.cam_centre_smooth}, {a.kp2d, b.kp2d}, {a.traj_orient, b.traj_orient},
                      {a.traj_trans, b.traj_trans}, {a.root_smooth, b.root_smooth}, {a.focal_prior, b.focal_prior}})
    EXPECT_EQ(x, y);
  EXPECT_EQ(m.stage4.max_iterations, c.stage4.max_iterations);
  EXPECT_EQ(m.stage4.focal_scale_min, c.stage4.focal_scale_min);
  EXPECT_EQ(m.stage4.focal_scale_max, c.stage4.focal_scale_max);
}

TEST(PipelineConfig, ShippedConfigHasThePaperDefaults) {
  const PipelineConfig c = LoadPipelineConfig(std::string(GLAMR_SOURCE_DIR) + "/scenes/glamr-run.yaml");
  // The shipped file and the built-in defaults agree, and both hold the paper's numbers (camera centre
  // and root smoothness are ours).
  const GlobalOptWeights d, &w = c.stage4.weights;
  EXPECT_EQ(w.kp2d, d.kp2d);
  EXPECT_EQ(w.kp2d_sigma_px, 100);
  EXPECT_EQ(w.kp2d_min_conf, 0.3);
  EXPECT_EQ(w.traj_orient, 1e5);
  EXPECT_EQ(w.traj_trans, d.traj_trans);
  EXPECT_EQ(w.reg_dxy, 3e2);
  EXPECT_EQ(w.reg_z, 1e2);
  EXPECT_EQ(w.reg_eta, 5e3);
  EXPECT_EQ(w.reg_dphi, 3e3);
  EXPECT_EQ(w.root_smooth, 1e2);
  EXPECT_EQ(w.cam_rot_smooth, 3e2);     // ours, chosen on the val split
  EXPECT_EQ(w.cam_centre_smooth, 1e4);  // the authors' Dynamic Human3.6M config (glamr_h36m.yml)
  const GlobalOptWeights& built_in = PipelineConfig{}.stage4.weights;
  EXPECT_EQ(built_in.cam_rot_smooth, w.cam_rot_smooth);
  EXPECT_EQ(built_in.cam_centre_smooth, w.cam_centre_smooth);
  EXPECT_EQ(c.trajpred_path, PipelineConfig{}.trajpred_path);
  EXPECT_TRUE(c.heading_from_estimates);
  EXPECT_FALSE(c.fixed_travel_heading);  // ours: E_reg's steps in the body's own heading
  EXPECT_EQ(c.fixed_travel_heading, PipelineConfig{}.fixed_travel_heading);
  EXPECT_EQ(w.cam_up, 1e6);
  EXPECT_EQ(w.pen, 0.0);
  EXPECT_EQ(w.pen_radius_m, d.pen_radius_m);
  EXPECT_EQ(w.scale_by_fps, d.scale_by_fps);
  EXPECT_EQ(c.stage4.max_iterations, GlobalOptOptions{}.max_iterations);
  EXPECT_EQ(c.flip_threshold_rad, PipelineConfig{}.flip_threshold_rad);
  EXPECT_EQ(c.infiller_path, "models/infiller.pt");
  EXPECT_EQ(c.stage4.linear_solver, "sparse_normal_cholesky");
  EXPECT_EQ(w.reg_dxy_visible_scale, 1.0);  // E_reg on every step, as the paper
  EXPECT_EQ(c.infill_sample, PipelineConfig{}.infill_sample);
  EXPECT_EQ(c.static_camera_candidate, PipelineConfig{}.static_camera_candidate);
  EXPECT_EQ(c.static_camera_max_step_rms, PipelineConfig{}.static_camera_max_step_rms);
  EXPECT_EQ(c.static_camera_min_step_ratio, PipelineConfig{}.static_camera_min_step_ratio);
  EXPECT_TRUE(c.background_cameras);  // ours: the pan from the frames where they show one
  EXPECT_EQ(c.background_cameras, PipelineConfig{}.background_cameras);
  EXPECT_EQ(c.background_camera_smooth, PipelineConfig{}.background_camera_smooth);
}

TEST(PipelineConfig, BadKeysAndValuesNameTheField) {
  const std::string dir = test::TempDir("cfg");
  {
    std::ofstream f(dir + "/a.yaml");
    f << "stage4:\n  weights:\n    kp2d: 1\n    cam_upp: 3\n";
  }
  EXPECT_NE(ErrorOf([&] { LoadPipelineConfig(dir + "/a.yaml"); }).find("cam_upp"), std::string::npos);
  {
    std::ofstream f(dir + "/b.yaml");
    f << "stage4:\n  weights:\n    reg_z: -1\n";
  }
  const std::string e = ErrorOf([&] { LoadPipelineConfig(dir + "/b.yaml"); });
  EXPECT_NE(e.find("stage4.weights.reg_z"), std::string::npos) << e;
  EXPECT_NE(e.find(":3"), std::string::npos) << e;  // the line
  for (const char* bad : {"trajpred_speed_scales: []\n", "trajpred_speed_scales: [1.0, 0]\n", "trajpred_speed_scales: [1.0, 20]\n"}) {
    {
      std::ofstream f(dir + "/c.yaml");
      f << "seed: 1\n" << bad;
    }
    const std::string es = ErrorOf([&] { LoadPipelineConfig(dir + "/c.yaml"); });
    EXPECT_NE(es.find("trajpred_speed_scales"), std::string::npos) << bad << es;
    EXPECT_NE(es.find(":2"), std::string::npos) << bad << es;
  }
  for (const auto& [text, expect] : std::vector<std::pair<std::string, std::string>>{
           {"samples: 100000\n", "field 'samples': 100000 is not in [1, 1000]"},
           {"trajpred_candidates: 1000000\n", "field 'trajpred_candidates': 1000000 is not in [1, 100]"},
           {"cleanup:\n  max_orientation_jump_rad: -1\n", "field 'cleanup.max_orientation_jump_rad': -1 is not in (0, pi]"},
           {"stage4:\n  weights:\n    kp2d_min_conf: 2\n", "field 'stage4.weights.kp2d_min_conf': 2 is above 1"},
           {"static_camera_max_step_rms: -0.5\n", "field 'static_camera_max_step_rms': -0.5 is not in [0, 10] (m/s)"},
           {"static_camera_max_step_rms: 11\n", "field 'static_camera_max_step_rms': 11 is not in [0, 10] (m/s)"},
           {"background_camera_smooth: 0.5\n", "field 'background_camera_smooth': 0.5 is not in [1, 1e12]"},
           {"background_cameras: 3\n", "background_cameras"},
           {"static_camera_min_step_ratio: -1\n", "field 'static_camera_min_step_ratio': -1 is not in [0, 100]"},
           {"static_camera_candidate: 3\n", "static_camera_candidate"},
           {"stage4:\n  focal_scale_min: 5\n", "field 'stage4.focal_scale_min': focal_scale_min 5 and focal_scale_max 4"},
           {"stage4:\n  focal_scale_max: 200\n", "field 'stage4.focal_scale_max': focal_scale_min 0.5 and focal_scale_max 200"},
           {"stage4:\n  weights:\n    focal_prior: -1\n", "stage4.weights.focal_prior"},
           {"coarse_min_gap: 0\n", "field 'coarse_min_gap': 0 must be at least 1 (frames)"},
           {"models:\n  infiller_corse: a.pt\n", "infiller_corse"},
           {"infill_match:\n  motions: lib\n  samples: 2\n", "field 'infill_match.samples': 2 is not in [0, samples = 1]"},
           {"infill_match:\n  samples: 1\n", "give infill_match.motions"},
           {"infill_match:\n  motions: lib\n  split: dev\n", "field 'infill_match.split': unknown split 'dev' (train, val, test, a '+'-joined list"},
           {"infill_match:\n  motion: lib\n", "motion"},
           {"trajectory_match:\n  weight: 1\n", "give trajectory_match.motions"},
           {"trajectory_match:\n  motions: lib\n  weight: 1.5\n", "field 'trajectory_match.weight': 1.5 is not in [0, 1]"},
           {"trajectory_match:\n  motions: lib\n  window: 1\n", "field 'trajectory_match.window': 1 is not in [2, 1000]"},
           {"trajectory_match:\n  motions: lib\n  matches: 0\n", "field 'trajectory_match.matches': 0 is not in [1, 100]"},
           {"trajectory_match:\n  motions: lib\n  split: dev\n", "field 'trajectory_match.split': unknown split 'dev' (train, val, test, a '+'-joined list"},
           {"trajectory_match:\n  motions: lib\n  split: train+train\n", "field 'trajectory_match.split': split 'train+train' names train twice"},
           {"trajectory_match:\n  motions: lib\n  weigth: 1\n", "weigth"}}) {
    {
      std::ofstream f(dir + "/e.yaml");
      f << text;
    }
    const std::string ee = ErrorOf([&] { LoadPipelineConfig(dir + "/e.yaml"); });
    EXPECT_NE(ee.find(expect), std::string::npos) << text << ee;
  }
  {
    std::ofstream f(dir + "/d.yaml");
    f << "trajpred_speed_scales: [0.8, 1.25]\nstatic_camera_start: true\nstatic_camera_candidate: true\nstatic_camera_max_step_rms: 0.3\n"
      << "models:\n  infiller_coarse: c.pt\ncoarse_min_gap: 90\nsamples: 3\ninfill_match:\n  motions: lib\n  split: all\n  samples: 2\n"
      << "trajectory_match:\n  motions: lib2\n  split: train+val\n  window: 40\n  matches: 3\n"
      << "stage4:\n  optimize_focal: true\n  focal_scale_min: 1.5\n  focal_scale_max: 2.5\n  weights:\n    focal_prior: 3\n";
  }
  const PipelineConfig d = LoadPipelineConfig(dir + "/d.yaml");
  EXPECT_TRUE(d.stage4.optimize_focal);
  EXPECT_EQ(d.stage4.focal_scale_min, 1.5);
  EXPECT_EQ(d.stage4.focal_scale_max, 2.5);
  EXPECT_EQ(d.stage4.weights.focal_prior, 3.0);
  EXPECT_EQ(d.trajpred_speed_scales, (std::vector<double>{0.8, 1.25}));
  EXPECT_TRUE(d.static_camera_start);
  EXPECT_TRUE(d.static_camera_candidate);
  EXPECT_EQ(d.static_camera_max_step_rms, 0.3);
  EXPECT_EQ(d.infiller_coarse_path, "c.pt");
  EXPECT_EQ(d.coarse_min_gap, 90);
  EXPECT_EQ(d.match_motions, "lib");
  EXPECT_EQ(d.match_split, "all");
  EXPECT_EQ(d.match_samples, 2);
  EXPECT_EQ(PipelineConfig{}.match_samples, 0);  // off unless asked for
  EXPECT_EQ(d.traj_match_motions, "lib2");
  EXPECT_EQ(d.traj_match_split, "train+val");
  EXPECT_EQ(d.traj_match_window, 40);
  EXPECT_EQ(d.traj_match_matches, 3);
  EXPECT_EQ(d.traj_match_weight, 1.0);  // the block's weight defaults to 1
  EXPECT_EQ(PipelineConfig{}.traj_match_weight, 0.0);
}

TEST(RunCommand, MissingWeightsAreNamed) {
  const std::string bin = test::GlamrBinary();
  if (bin.empty() || !std::filesystem::exists(bin)) GTEST_SKIP() << "glamr binary not built";
  const test::Scene s = test::MakeScene({});
  const std::string dir = test::TempDir("run-noweights");
  test::WriteObsNpz(s, dir + "/seq/obs.npz");
  {
    std::ofstream f(dir + "/cfg.yaml");
    f << "models:\n  infiller: " << dir << "/none/infiller.pt\n  trajpred: " << dir << "/none/trajpred.pt\n";
  }
  std::string out;
  const int rc = test::RunCommand(bin + " run " + dir + "/seq --out " + dir + "/res --config " + dir + "/cfg.yaml", &out);
  EXPECT_NE(rc, 0);
  EXPECT_NE(out.find(dir + "/none/infiller.pt"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/res/result.npz"));
}

TEST(RunCommand, WritesResultWithCheckpoints) {
  const std::string bin = test::GlamrBinary();
  if (bin.empty() || !std::filesystem::exists(bin)) GTEST_SKIP() << "glamr binary not built";
  test::SceneOptions so;
  so.frames = 45;
  const test::Scene s = test::MakeScene(so);
  const std::string dir = test::TempDir("run-ckpt");
  test::WriteObsNpz(s, dir + "/seq/obs.npz");
  // Untrained checkpoints: the command's plumbing, not the networks, is under test here.
  nn::Infiller(nn::InfillerConfig{}, 5).Save(dir + "/infiller.pt");
  nn::TrajPredictor(nn::TrajPredConfig{}, 6).Save(dir + "/trajpred.pt");
  {
    std::ofstream f(dir + "/cfg.yaml");
    f << "models:\n  infiller: " << dir << "/infiller.pt\n  trajpred: " << dir << "/trajpred.pt\nstage4:\n  max_iterations: 5\n";
  }
  std::string out;
  const int rc = test::RunCommand(bin + " run " + dir + "/seq --out " + dir + "/res --samples 2 --config " + dir + "/cfg.yaml", &out);
  ASSERT_EQ(rc, 0) << out;
  const NpzMap m = ReadNpz(dir + "/res/result.npz");
  EXPECT_EQ(m.at("root_orient").shape, (std::vector<int64_t>{1, 45, 3}));
  EXPECT_EQ(m.at("pose_body_samples").shape, (std::vector<int64_t>{2, 1, 45, 69}));
  EXPECT_NE(m.at("timing_stages").AsString().find("load"), std::string::npos);
  EXPECT_NE(out.find("optimize"), std::string::npos) << out;
}

}  // namespace
}  // namespace glamr

#include "src/glamr/pipeline.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "src/core/config.h"
#include "src/core/mask.h"
#include "src/core/error.h"
#include "src/core/npy.h"
#include "src/core/rotation.h"
#include "src/core/validate.h"
#include "src/motion/ego_trajectory.h"
#include "src/motion/library.h"
#include "src/motion/motion_match.h"
#include "src/motion/resample.h"
#include "src/nn/infiller.h"
#include "src/nn/trajpred.h"

namespace glamr {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); }

NdArray BoolArray(const std::vector<std::vector<bool>>& v) {
  std::vector<bool> flat;
  for (const auto& row : v) flat.insert(flat.end(), row.begin(), row.end());
  return NdArray::From<bool>({static_cast<int64_t>(v.size()), static_cast<int64_t>(v.empty() ? 0 : v[0].size())}, flat);
}

// Stacks per-person T x C matrices into (P, T, C) (or (P, T, C / 3, 3) when split3).
NdArray Stack(const std::vector<const Eigen::MatrixXd*>& m, bool split3 = false) {
  const int64_t P = static_cast<int64_t>(m.size()), T = m.empty() ? 0 : m[0]->rows(), C = m.empty() ? 0 : m[0]->cols();
  std::vector<double> v;
  v.reserve(P * T * C);
  for (const Eigen::MatrixXd* x : m)
    for (int64_t t = 0; t < T; ++t)
      for (int64_t c = 0; c < C; ++c) v.push_back((*x)(t, c));
  if (split3) return NdArray::From<double>({P, T, C / 3, 3}, v);
  return NdArray::From<double>({P, T, C}, v);
}

NdArray Cameras(const std::vector<Eigen::Matrix4d>& cams) {
  std::vector<double> v;
  for (const Eigen::Matrix4d& C : cams)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) v.push_back(C(r, c));
  return NdArray::From<double>({static_cast<int64_t>(cams.size()), 4, 4}, v);
}

NdArray Scalar(double x) { return NdArray::From<double>({}, {x}); }

}  // namespace

PipelineConfig LoadPipelineConfig(const std::string& path) {
  const YAML::Node root = LoadYamlFile(path);
  PipelineConfig c;
  if (!root || root.IsNull()) return c;
  CheckYamlKeys(root,
                {"models", "samples", "seed", "prior_mean", "infill_sample", "use_trajpred", "trajpred_candidates", "trajpred_speed_scales", "static_camera_start", "static_camera_candidate", "static_camera_max_step_rms", "static_camera_min_step_ratio",
                 "oracle_trajectory", "oracle_pose",
                 "heading_from_estimates", "fixed_travel_heading", "background_cameras", "background_camera_smooth", "coarse_min_gap", "infill_match", "trajectory_match", "cleanup", "stage4"},
                path, "");
  if (const YAML::Node m = root["models"]) {
    CheckYamlKeys(m, {"infiller", "infiller_coarse", "trajpred"}, path, "models");
    c.infiller_path = YamlGet<std::string>(m, "infiller", c.infiller_path, path, "models");
    c.infiller_coarse_path = YamlGet<std::string>(m, "infiller_coarse", c.infiller_coarse_path, path, "models");
    c.trajpred_path = YamlGet<std::string>(m, "trajpred", c.trajpred_path, path, "models");
  }
  c.num_samples = YamlGet<int>(root, "samples", c.num_samples, path, "");
  if (c.num_samples < 1 || c.num_samples > kMaxPipelineSamples)
    throw MakeError(YamlWhere(path, root["samples"], "samples"), ": ", c.num_samples, " is not in [1, ", kMaxPipelineSamples, "]");
  c.coarse_min_gap = YamlGet<int>(root, "coarse_min_gap", c.coarse_min_gap, path, "");
  if (c.coarse_min_gap < 1)
    throw MakeError(YamlWhere(path, root["coarse_min_gap"], "coarse_min_gap"), ": ", c.coarse_min_gap, " must be at least 1 (frames)");
  // A motion library split named in a matching block.
  auto check_split = [&](const YAML::Node& block, const std::string& name, const std::string& split) {
    try {
      LibrarySplitSet(split);
    } catch (const Error& e) {
      throw MakeError(YamlWhere(path, block["split"], name + ".split"), ": ", e.what());
    }
  };
  if (const YAML::Node m = root["infill_match"]) {
    CheckYamlKeys(m, {"motions", "split", "samples"}, path, "infill_match");
    c.match_motions = YamlGet<std::string>(m, "motions", c.match_motions, path, "infill_match");
    c.match_split = YamlGet<std::string>(m, "split", c.match_split, path, "infill_match");
    c.match_samples = YamlGet<int>(m, "samples", 1, path, "infill_match");
    if (c.match_samples < 0 || c.match_samples > c.num_samples)
      throw MakeError(YamlWhere(path, m["samples"], "infill_match.samples"), ": ", c.match_samples, " is not in [0, samples = ", c.num_samples, "]");
    if (c.match_samples > 0 && c.match_motions.empty())
      throw MakeError(YamlWhere(path, m, "infill_match"), ": give infill_match.motions (a motion library folder)");
    check_split(m, "infill_match", c.match_split);
  }
  if (const YAML::Node m = root["trajectory_match"]) {
    CheckYamlKeys(m, {"motions", "split", "window", "matches", "weight", "occluded_weight"}, path, "trajectory_match");
    c.traj_match_motions = YamlGet<std::string>(m, "motions", c.traj_match_motions, path, "trajectory_match");
    c.traj_match_split = YamlGet<std::string>(m, "split", c.traj_match_split, path, "trajectory_match");
    c.traj_match_window = YamlGet<int>(m, "window", c.traj_match_window, path, "trajectory_match");
    c.traj_match_matches = YamlGet<int>(m, "matches", c.traj_match_matches, path, "trajectory_match");
    c.traj_match_weight = YamlGet<double>(m, "weight", 1.0, path, "trajectory_match");
    if (!(c.traj_match_weight >= 0 && c.traj_match_weight <= 1))
      throw MakeError(YamlWhere(path, m["weight"], "trajectory_match.weight"), ": ", c.traj_match_weight, " is not in [0, 1]");
    c.traj_match_occluded_weight = YamlGet<double>(m, "occluded_weight", c.traj_match_weight, path, "trajectory_match");
    if (!(c.traj_match_occluded_weight >= 0 && c.traj_match_occluded_weight <= 1))
      throw MakeError(YamlWhere(path, m["occluded_weight"], "trajectory_match.occluded_weight"), ": ", c.traj_match_occluded_weight,
                      " is not in [0, 1]");
    if (c.traj_match_window < 2 || c.traj_match_window > 1000)
      throw MakeError(YamlWhere(path, m["window"], "trajectory_match.window"), ": ", c.traj_match_window, " is not in [2, 1000] (frames)");
    if (c.traj_match_matches < 1 || c.traj_match_matches > 100)
      throw MakeError(YamlWhere(path, m["matches"], "trajectory_match.matches"), ": ", c.traj_match_matches, " is not in [1, 100]");
    if (c.TrajMatchOn() && c.traj_match_motions.empty())
      throw MakeError(YamlWhere(path, m, "trajectory_match"), ": give trajectory_match.motions (a motion library folder)");
    check_split(m, "trajectory_match", c.traj_match_split);
  }
  c.seed = YamlGet<uint64_t>(root, "seed", c.seed, path, "");
  c.prior_mean = YamlGet<bool>(root, "prior_mean", c.prior_mean, path, "");
  c.infill_sample = YamlGet<bool>(root, "infill_sample", c.infill_sample, path, "");
  c.use_trajpred = YamlGet<bool>(root, "use_trajpred", c.use_trajpred, path, "");
  c.trajpred_candidates = YamlGet<int>(root, "trajpred_candidates", c.trajpred_candidates, path, "");
  c.oracle_trajectory = YamlGet<std::string>(root, "oracle_trajectory", c.oracle_trajectory, path, "");
  c.oracle_pose = YamlGet<std::string>(root, "oracle_pose", c.oracle_pose, path, "");
  c.heading_from_estimates = YamlGet<bool>(root, "heading_from_estimates", c.heading_from_estimates, path, "");
  c.fixed_travel_heading = YamlGet<bool>(root, "fixed_travel_heading", c.fixed_travel_heading, path, "");
  c.background_cameras = YamlGet<bool>(root, "background_cameras", c.background_cameras, path, "");
  c.background_camera_smooth = YamlGet<double>(root, "background_camera_smooth", c.background_camera_smooth, path, "");
  if (!(c.background_camera_smooth >= 1 && c.background_camera_smooth <= 1e12))
    throw MakeError(YamlWhere(path, root["background_camera_smooth"], "background_camera_smooth"), ": ",
                    ShortNumber(c.background_camera_smooth), " is not in [1, 1e12]");
  c.static_camera_start = YamlGet<bool>(root, "static_camera_start", c.static_camera_start, path, "");
  c.static_camera_candidate = YamlGet<bool>(root, "static_camera_candidate", c.static_camera_candidate, path, "");
  c.static_camera_max_step_rms = YamlGet<double>(root, "static_camera_max_step_rms", c.static_camera_max_step_rms, path, "");
  if (!(c.static_camera_max_step_rms >= 0 && c.static_camera_max_step_rms <= 10))
    throw MakeError(YamlWhere(path, root["static_camera_max_step_rms"], "static_camera_max_step_rms"), ": ",
                    ShortNumber(c.static_camera_max_step_rms), " is not in [0, 10] (m/s)");
  c.static_camera_min_step_ratio = YamlGet<double>(root, "static_camera_min_step_ratio", c.static_camera_min_step_ratio, path, "");
  if (!(c.static_camera_min_step_ratio >= 0 && c.static_camera_min_step_ratio <= 100))
    throw MakeError(YamlWhere(path, root["static_camera_min_step_ratio"], "static_camera_min_step_ratio"), ": ",
                    ShortNumber(c.static_camera_min_step_ratio), " is not in [0, 100]");
  if (c.trajpred_candidates < 1 || c.trajpred_candidates > kMaxTrajCandidates)
    throw MakeError(YamlWhere(path, root["trajpred_candidates"], "trajpred_candidates"), ": ", c.trajpred_candidates,
                    " is not in [1, ", kMaxTrajCandidates, "] (each candidate is a Stage IV run)");
  c.trajpred_speed_scales = YamlGet<std::vector<double>>(root, "trajpred_speed_scales", c.trajpred_speed_scales, path, "");
  if (c.trajpred_speed_scales.size() > static_cast<size_t>(kMaxTrajCandidates))
    throw MakeError(YamlWhere(path, root["trajpred_speed_scales"], "trajpred_speed_scales"), ": more than ", kMaxTrajCandidates,
                    " factors (each is a Stage IV run per candidate)");
  if (c.trajpred_speed_scales.empty())
    throw MakeError(YamlWhere(path, root["trajpred_speed_scales"], "trajpred_speed_scales"), ": must hold at least one factor");
  for (double f : c.trajpred_speed_scales)
    if (!std::isfinite(f) || f <= 0 || f > 10)
      throw MakeError(YamlWhere(path, root["trajpred_speed_scales"], "trajpred_speed_scales"), ": factor ", f,
                      " is not in (0, 10]");
  if (const YAML::Node cl = root["cleanup"]) {
    CheckYamlKeys(cl, {"max_orientation_jump_rad"}, path, "cleanup");
    c.flip_threshold_rad = YamlGet<double>(cl, "max_orientation_jump_rad", c.flip_threshold_rad, path, "cleanup");
    if (!(c.flip_threshold_rad > 0) || c.flip_threshold_rad > M_PI)
      throw MakeError(YamlWhere(path, cl["max_orientation_jump_rad"], "cleanup.max_orientation_jump_rad"), ": ",
                      ShortNumber(c.flip_threshold_rad), " is not in (0, pi]");
  }
  if (const YAML::Node s = root["stage4"]) {
    CheckYamlKeys(s,
                  {"max_iterations", "num_threads", "linear_solver", "optimize_cameras", "optimize_focal", "focal_scale_min",
                   "focal_scale_max", "weights"},
                  path, "stage4");
    GlobalOptOptions& o = c.stage4;
    o.max_iterations = YamlGet<int>(s, "max_iterations", o.max_iterations, path, "stage4");
    o.num_threads = YamlGet<int>(s, "num_threads", o.num_threads, path, "stage4");
    o.linear_solver = YamlGet<std::string>(s, "linear_solver", o.linear_solver, path, "stage4");
    o.optimize_cameras = YamlGet<bool>(s, "optimize_cameras", o.optimize_cameras, path, "stage4");
    o.optimize_focal = YamlGet<bool>(s, "optimize_focal", o.optimize_focal, path, "stage4");
    o.focal_scale_min = YamlGet<double>(s, "focal_scale_min", o.focal_scale_min, path, "stage4");
    o.focal_scale_max = YamlGet<double>(s, "focal_scale_max", o.focal_scale_max, path, "stage4");
    const std::string bad_focal = FocalScaleBoundsError(o.focal_scale_min, o.focal_scale_max);
    if (!bad_focal.empty()) {
      // Name the bound that was given and is at fault: the maximum when it alone is out of range
      // or the minimum was not given.
      const char* key = !(o.focal_scale_max <= 100) || !s["focal_scale_min"] ? "focal_scale_max" : "focal_scale_min";
      throw MakeError(YamlWhere(path, s[key], std::string("stage4.") + key), ": ", bad_focal);
    }
    if (o.max_iterations < 1) throw MakeError(YamlWhere(path, s["max_iterations"], "stage4.max_iterations"), ": must be >= 1");
    const std::vector<std::string> solvers = {"sparse_normal_cholesky", "sparse_schur", "iterative_schur", "dense_qr"};
    if (std::find(solvers.begin(), solvers.end(), o.linear_solver) == solvers.end())
      throw MakeError(YamlWhere(path, s["linear_solver"], "stage4.linear_solver"), ": unknown solver '", o.linear_solver,
                      "' (sparse_normal_cholesky, sparse_schur, iterative_schur, dense_qr)");
    if (const YAML::Node w = s["weights"]) {
      GlobalOptWeights& W = o.weights;
      const std::vector<std::pair<std::string, double*>> fields = {
          {"kp2d", &W.kp2d},
          {"kp2d_sigma_px", &W.kp2d_sigma_px},
          {"kp2d_min_conf", &W.kp2d_min_conf},
          {"traj_orient", &W.traj_orient},
          {"traj_trans", &W.traj_trans},
          {"reg_dxy", &W.reg_dxy},
          {"reg_z", &W.reg_z},
          {"reg_eta", &W.reg_eta},
          {"reg_dphi", &W.reg_dphi},
          {"reg_dxy_visible_scale", &W.reg_dxy_visible_scale},
          {"root_smooth", &W.root_smooth},
          {"root_smooth_visible", &W.root_smooth_visible},
          {"cam_rot_smooth", &W.cam_rot_smooth},
          {"cam_rot_smooth_unseen_scale", &W.cam_rot_smooth_unseen_scale},
          {"cam_rot_accel", &W.cam_rot_accel},
          {"cam_centre_smooth", &W.cam_centre_smooth},
          {"cam_up", &W.cam_up},
          {"pen", &W.pen},
          {"pen_radius_m", &W.pen_radius_m},
          {"focal_prior", &W.focal_prior}};
      std::vector<std::string> keys = {"scale_by_fps"};
      for (const auto& f : fields) keys.push_back(f.first);
      CheckYamlKeys(w, keys, path, "stage4.weights");
      for (const auto& f : fields) {
        *f.second = YamlGet<double>(w, f.first, *f.second, path, "stage4.weights");
        if (!(*f.second >= 0) || !std::isfinite(*f.second))
          throw MakeError(YamlWhere(path, w[f.first], "stage4.weights." + f.first), ": must be a finite number >= 0");
      }
      W.scale_by_fps = YamlGet<bool>(w, "scale_by_fps", W.scale_by_fps, path, "stage4.weights");
      if (!(W.kp2d_sigma_px > 0)) throw MakeError(YamlWhere(path, w["kp2d_sigma_px"], "stage4.weights.kp2d_sigma_px"), ": must be > 0");
      if (W.kp2d_min_conf > 1)  // confidences are in [0, 1]: above 1 every keypoint would be dropped
        throw MakeError(YamlWhere(path, w["kp2d_min_conf"], "stage4.weights.kp2d_min_conf"), ": ", ShortNumber(W.kp2d_min_conf),
                        " is above 1, which would drop every keypoint (confidences are in [0, 1])");
    }
  }
  return c;
}

std::vector<Eigen::Matrix4d> InitialCameras(const Eigen::MatrixXd& root_world, const Eigen::MatrixXd& orient_world,
                                            const Eigen::MatrixXd& est_root_cam, const Eigen::MatrixXd& est_orient_cam,
                                            const std::vector<bool>& visible) {
  const int T = static_cast<int>(visible.size());
  std::vector<int> idx;
  for (int t = 0; t < T; ++t)
    if (visible[t]) idx.push_back(t);
  if (idx.empty()) throw Error("camera initialisation: the anchor person has no visible frame");
  std::vector<Eigen::Matrix4d> cams(T);
  std::vector<Quat> q(T);
  std::vector<Eigen::Vector3d> centre(T);
  for (int t : idx) {
    cams[t] = CameraFromPersonPose(root_world.row(t).transpose(), orient_world.row(t).transpose(), est_root_cam.row(t).transpose(),
                                   est_orient_cam.row(t).transpose());
    const Mat3 R = cams[t].topLeftCorner<3, 3>();
    q[t] = rot::MatrixToQuat<double>(R);
    centre[t] = -R.transpose() * cams[t].topRightCorner<3, 1>();
  }
  size_t k = 0;
  for (int t = 0; t < T; ++t) {
    if (visible[t]) continue;
    while (k < idx.size() && idx[k] < t) ++k;
    Quat qt;
    Eigen::Vector3d ct;
    if (k == 0) {
      qt = q[idx.front()], ct = centre[idx.front()];
    } else if (k == idx.size()) {
      qt = q[idx.back()], ct = centre[idx.back()];
    } else {
      const int a = idx[k - 1], b = idx[k];
      const double u = double(t - a) / (b - a);
      qt = rot::Slerp<double>(q[a], q[b], u);
      ct = (1 - u) * centre[a] + u * centre[b];
    }
    const Mat3 R = rot::QuatToMatrix<double>(qt);
    cams[t] = Eigen::Matrix4d::Identity();
    cams[t].topLeftCorner<3, 3>() = R;
    cams[t].topRightCorner<3, 1>() = -R * ct;
  }
  return cams;
}

Eigen::MatrixXd InterpolateOrientationSeparateHeading(const Eigen::MatrixXd& orient_world, const std::vector<bool>& visible) {
  const int T = static_cast<int>(visible.size());
  if (orient_world.rows() != T || orient_world.cols() != 3)
    throw MakeError("InterpolateOrientationSeparateHeading: orientations are ", orient_world.rows(), " x ", orient_world.cols(),
                    ", expected ", T, " x 3");
  const Quat cb = rot::QuatConj<double>(BaseOrientation());
  std::vector<double> phi(T, 0.0);
  std::vector<Quat> eta(T);
  bool any = false;
  for (int t = 0; t < T; ++t) {
    if (!visible[t]) continue;
    any = true;
    const Quat qp = rot::QuatMul<double>(rot::AxisAngleToQuat<double>(orient_world.row(t).transpose()), cb);
    phi[t] = rot::HeadingAngle<double>(qp);
    eta[t] = rot::RemoveHeading<double>(qp);
  }
  if (!any) throw Error("InterpolateOrientationSeparateHeading: no visible frame");
  Eigen::MatrixXd out = orient_world;
  auto compose = [&](double h, const Quat& e) {
    return rot::QuatToAxisAngle<double>(rot::QuatMul<double>(rot::QuatMul<double>(rot::QuatFromHeading<double>(h), e), BaseOrientation()));
  };
  for (const auto& [a, b] : FalseRuns(visible)) {  // gap [a, b)
    const int l = a - 1, r = b;
    for (int t = a; t < b; ++t) {
      if (l < 0) {
        out.row(t) = orient_world.row(r);
      } else if (r >= T) {
        out.row(t) = orient_world.row(l);
      } else {
        const double u = double(t - l) / (r - l);
        const double h = phi[l] + u * rot::WrapAngle<double>(phi[r] - phi[l]);
        out.row(t) = compose(h, rot::Slerp<double>(eta[l], eta[r], u)).transpose();
      }
    }
  }
  return out;
}

Eigen::MatrixXd EgoWithEstimatedHeading(const Eigen::MatrixXd& ego, const Eigen::Matrix4d& static_cam_from_world,
                                        const Eigen::MatrixXd& est_root_cam, const Eigen::MatrixXd& est_orient_cam,
                                        const std::vector<bool>& visible) {
  const int T = static_cast<int>(visible.size());
  if (ego.rows() != T || ego.cols() != kEgoDim)
    throw MakeError("EgoWithEstimatedHeading: ego is ", ego.rows(), " x ", ego.cols(), ", expected ", T, " x ", kEgoDim);
  Eigen::MatrixXd p, q;
  StaticCameraTrajectory(static_cam_from_world, est_root_cam, est_orient_cam, visible, false, &p, &q);
  const Eigen::MatrixXd cam_ego = GlobalToEgo(p, InterpolateOrientationSeparateHeading(q, visible));
  Eigen::MatrixXd out = ego;
  out.middleCols<2>(kEgoDphi) = cam_ego.middleCols<2>(kEgoDphi);
  return out;
}

void PlaceTrajectory(int f, const Eigen::Vector2d& xy_target, double heading_target, Eigen::MatrixXd* root_world,
                     Eigen::MatrixXd* orient_world) {
  const double yaw = heading_target - RootHeading(rot::AxisAngleToQuat<double>(orient_world->row(f).transpose()));
  const Mat3 G = rot::AxisAngleToMatrix<double>(Vec3(0, 0, yaw));
  const Eigen::Vector3d pf = root_world->row(f).transpose();
  for (int t = 0; t < root_world->rows(); ++t) {
    Eigen::Vector3d p = root_world->row(t).transpose() - Eigen::Vector3d(pf.x(), pf.y(), 0);
    p = G * p;
    p.x() += xy_target.x();
    p.y() += xy_target.y();
    root_world->row(t) = p.transpose();
    orient_world->row(t) = rot::MatrixToAxisAngle<double>(G * rot::AxisAngleToMatrix<double>(orient_world->row(t).transpose())).transpose();
  }
}

Observations WithBackgroundShift(const Observations& obs) {
  Observations out = obs;
  const int T = obs.num_frames;
  if (obs.background_shift_px.rows() != T || obs.background_shift_px.cols() != 2)
    throw MakeError(obs.path, ": the background shift is ", obs.background_shift_px.rows(), " x ", obs.background_shift_px.cols(),
                    ", expected ", T, " x 2");
  for (int t = 0; t < T; ++t) {
    const Eigen::Matrix3d& K0 = obs.K[t];
    Eigen::Matrix3d K = K0;
    K(0, 2) += obs.background_shift_px(t, 0);
    K(1, 2) += obs.background_shift_px(t, 1);
    out.K[t] = K;
    // The estimator read each position through K0: the same pixel and depth through K.
    const Eigen::Matrix3d K_inv_K0 = K.inverse() * K0;
    for (int i = 0; i < obs.num_people; ++i) {
      if (!obs.visible[i][t]) continue;
      const Eigen::Vector3d X = obs.est_root_cam[i].row(t).transpose();
      out.est_root_cam[i].row(t) = (X.z() * (K_inv_K0 * (X / X.z()))).transpose();
    }
  }
  return out;
}

PipelineResult RunPipeline(const BodyModel& body, const Observations& obs_in, const nn::Infiller& infiller,
                           const nn::TrajPredictor& predictor, const PipelineConfig& config,
                           const nn::Infiller* coarse_infiller, const MotionMatchDatabase* match,
                           const MotionMatchDatabase* traj_match) {
  CheckObservations(obs_in);  // the entry point: observations from any caller, checked once
  // Cameras from the background: the shift goes into every frame's intrinsics (not with given
  // per-frame cameras, the SfM ablation's, which hold the camera's turn already).
  const bool background = config.background_cameras && obs_in.background_shift_px.rows() == obs_in.num_frames &&
                          config.fixed_cam_from_world.empty();
  const Observations obs_shifted = background ? WithBackgroundShift(obs_in) : Observations();
  const Observations& obs = background ? obs_shifted : obs_in;
  if (config.match_samples > 0 && !match)
    throw MakeError("RunPipeline: infill_match.samples is ", config.match_samples, " but no motion-matching database was given");
  if (config.TrajMatchUsed() && !traj_match)
    throw MakeError("RunPipeline: trajectory_match is on (weight ", config.traj_match_weight, ", occluded_weight ",
                    config.traj_match_occluded_weight, ") but no motion-matching database was given");
  if (!config.infiller_coarse_path.empty() && !coarse_infiller)
    throw MakeError("RunPipeline: models.infiller_coarse is '", config.infiller_coarse_path, "' but no coarse infiller was given");
  if (coarse_infiller && nn::TrainedFrameStep(*coarse_infiller) < 2)  // Stage II takes the step it records
    throw MakeError("RunPipeline: the coarse infiller '", config.infiller_coarse_path, "' records frame step ",
                    nn::TrainedFrameStep(*coarse_infiller), " (train it with `glamr train infiller --frame-step 4`)");
  const int P = obs.num_people, T = obs.num_frames;
  if (!obs.est_betas.empty() && obs.est_betas[0].cols() > body.num_betas())
    throw MakeError(obs.path, ": field 'est_betas' holds ", obs.est_betas[0].cols(), " shape coefficients a frame; the body model '",
                    body.name, "' has ", body.num_betas(), " (pass fewer, or that body's own)");
  PipelineResult res;
  res.fps = obs.fps;
  res.people.resize(P);

  // Clean-up.
  auto t0 = Clock::now();
  for (int i = 0; i < P; ++i) {
    PersonResult& pr = res.people[i];
    pr.visible_used = DropOrientationFlips(obs.est_orient_cam[i], obs.visible[i], config.flip_threshold_rad, &pr.dropped);
    if (std::none_of(pr.visible_used.begin(), pr.visible_used.end(), [](bool b) { return b; }))
      throw MakeError(obs.path, ": person ", i, " has no visible frame (after dropping orientation flips)");
  }
  res.timings_s.emplace_back("cleanup", Seconds(t0));

  // Stage II: body motion and shape of every frame.
  t0 = Clock::now();
  for (int i = 0; i < P; ++i) {
    PersonResult& pr = res.people[i];
    nn::InfillOptions io;
    io.seed = config.seed + 1000 * static_cast<uint64_t>(i);
    io.num_samples = config.num_samples;
    io.coarse = coarse_infiller;
    io.coarse_min_gap = config.coarse_min_gap;
    io.match = config.match_samples > 0 ? match : nullptr;
    io.match_samples = config.match_samples;
    if (config.prior_mean && !config.infill_sample) {
      nn::InfillOptions mean = io;
      mean.prior_mean = true;
      mean.num_samples = 1;
      pr.pose_body = nn::Infill(infiller, obs.est_pose_body[i], pr.visible_used, mean).samples.at(0);
      // One sample asked for: the prior mean is it (saves a second pass of the network).
      pr.pose_body_samples = config.num_samples == 1 ? std::vector<Eigen::MatrixXd>{pr.pose_body}
                                                     : nn::Infill(infiller, obs.est_pose_body[i], pr.visible_used, io).samples;
    } else {
      pr.pose_body_samples = nn::Infill(infiller, obs.est_pose_body[i], pr.visible_used, io).samples;
      pr.pose_body = pr.pose_body_samples.at(0);
    }
    pr.betas = InterpolateRows(obs.est_betas[i], pr.visible_used);
  }
  if (!config.oracle_pose.empty()) {
    const NpzMap gt = ReadNpz(config.oracle_pose);
    const auto it = gt.find("pose_body");
    if (it == gt.end()) throw MakeError(config.oracle_pose, ": oracle pose has no 'pose_body' array");
    const std::vector<Eigen::MatrixXd> m = it->second.ToMatricesXd();
    if (static_cast<int>(m.size()) != P || m[0].rows() != T || m[0].cols() != 69)
      throw MakeError(config.oracle_pose, ": 'pose_body' is ", it->second.ShapeString(), ", expected (", P, ", ", T, ", 69)");
    for (int i = 0; i < P; ++i) {
      PersonResult& pr = res.people[i];
      for (int t = 0; t < T; ++t)
        if (!pr.visible_used[t]) {
          pr.pose_body.row(t) = m[i].row(t);
          for (Eigen::MatrixXd& s : pr.pose_body_samples) s.row(t) = m[i].row(t);
        }
    }
  }
  res.timings_s.emplace_back("infill", Seconds(t0));

  // Stage III: each person's global trajectory, in its own frame (start at the origin).
  // Candidate 0 is the prior mean (or the first sample); with trajpred_candidates K > 1,
  // candidates 1..K-1 are samples, every person taking the same candidate index, and the
  // candidate whose Stage IV optimum has the lowest energy is kept.
  t0 = Clock::now();
  int anchor = 0, best = -1;
  for (int i = 0; i < P; ++i) {
    const int n = static_cast<int>(std::count(res.people[i].visible_used.begin(), res.people[i].visible_used.end(), true));
    if (n > best) best = n, anchor = i;
  }
  res.anchor_person = anchor;
  // With cameras from the background Stage IV runs once, on candidate 0: no other candidate.
  const int K = config.use_trajpred && config.oracle_trajectory.empty() && !background ? std::max(1, config.trajpred_candidates) : 1;
  std::vector<std::vector<nn::TrajSample>> cand(K, std::vector<nn::TrajSample>(P));  // [candidate][person]
  std::vector<Eigen::Matrix4d> static_cams;
  if (config.use_trajpred && !config.oracle_trajectory.empty()) {
    const NpzMap gt = ReadNpz(config.oracle_trajectory);
    auto get = [&](const char* key) {
      const auto it = gt.find(key);
      if (it == gt.end()) throw MakeError(config.oracle_trajectory, ": oracle trajectory has no '", key, "' array");
      const std::vector<Eigen::MatrixXd> m = it->second.ToMatricesXd();
      if (static_cast<int>(m.size()) != P || m[0].rows() != T || m[0].cols() != 3)
        throw MakeError(config.oracle_trajectory, ": '", key, "' is ", it->second.ShapeString(), ", expected (", P, ", ", T, ", 3)");
      return m;
    };
    const std::vector<Eigen::MatrixXd> trans = get("trans"), orient = get("root_orient");
    for (int i = 0; i < P; ++i) {
      nn::TrajSample& ts = cand[0][i];
      ts.trans = trans[i];
      ts.root_orient = orient[i];
      ts.ego = GlobalToEgo(ts.trans, ts.root_orient);
    }
  } else if (config.use_trajpred) {
    for (int i = 0; i < P; ++i) {
      nn::TrajPredictOptions to;
      to.prior_mean = config.prior_mean;
      to.seed = config.seed + 1000 * static_cast<uint64_t>(i);
      to.visible = res.people[i].visible_used;
      cand[0][i] = nn::PredictTrajectory(predictor, res.people[i].pose_body, to).at(0);
      if (K > 1) {
        nn::TrajPredictOptions so;
        so.num_samples = K - 1;
        so.seed = config.seed + 1000 * static_cast<uint64_t>(i) + 500;
        so.visible = res.people[i].visible_used;
        const std::vector<nn::TrajSample> samples = nn::PredictTrajectory(predictor, res.people[i].pose_body, so);
        for (int k = 1; k < K; ++k) cand[k][i] = samples.at(k - 1);
      }
    }
  } else {
    // Ablation: a level static camera from the anchor's estimates sees everyone.
    const PersonResult& a = res.people[anchor];
    const Eigen::Matrix4d C = LevelStaticCamera(body, obs.est_root_cam[anchor], obs.est_orient_cam[anchor], a.pose_body, a.betas,
                                                a.visible_used);
    for (int i = 0; i < P; ++i) {
      nn::TrajSample& ts = cand[0][i];
      StaticCameraTrajectory(C, obs.est_root_cam[i], obs.est_orient_cam[i], res.people[i].visible_used, false, &ts.trans,
                             &ts.root_orient);
      ts.ego = GlobalToEgo(ts.trans, ts.root_orient);
    }
    static_cams.assign(T, C);
  }
  if (!config.use_trajpred && !config.fixed_cam_from_world.empty()) {
    // The ablation with given per-frame cameras (SfM) instead of the static one.
    if (static_cast<int>(config.fixed_cam_from_world.size()) != T)
      throw MakeError("RunPipeline: ", config.fixed_cam_from_world.size(), " fixed cameras for ", T, " frames");
    for (int i = 0; i < P; ++i) {
      nn::TrajSample& ts = cand[0][i];
      CameraPathTrajectory(config.fixed_cam_from_world, obs.est_root_cam[i], obs.est_orient_cam[i], res.people[i].visible_used,
                           &ts.trans, &ts.root_orient);
      ts.ego = GlobalToEgo(ts.trans, ts.root_orient);
    }
    static_cams = config.fixed_cam_from_world;
  }
  if (config.TrajMatchUsed()) {
    // Stage III's steps moved towards those of the library motion that moves like each person.
    MotionMatchTrajectoryOptions mo;
    mo.window = config.traj_match_window;
    mo.match.num_samples = config.traj_match_matches;
    const double w_vis = config.traj_match_weight, w_occ = config.traj_match_occluded_weight;
    for (int i = 0; i < P; ++i) {
      const Eigen::MatrixXd steps = MotionMatchTrajectory(*traj_match, res.people[i].pose_body, mo);
      const std::vector<bool>& vis = res.people[i].visible_used;
      for (auto& c : cand) {
        nn::TrajSample& ts = c[i];
        for (int t = 1; t < ts.ego.rows(); ++t) {
          const double w = vis[static_cast<size_t>(t)] && vis[static_cast<size_t>(t) - 1] ? w_vis : w_occ;
          ts.ego.block<1, 2>(t, kEgoDxy) = (1 - w) * ts.ego.block<1, 2>(t, kEgoDxy) + w * steps.block<1, 2>(t, 0);
        }
        EgoToGlobal(ts.ego, &ts.trans, &ts.root_orient);
      }
    }
  }
  if (config.use_trajpred && config.oracle_trajectory.empty() && !background &&
      !(config.trajpred_speed_scales.size() == 1 && config.trajpred_speed_scales[0] == 1.0)) {
    // Every candidate once per speed factor: its steps scaled, rebuilt into a trajectory.
    std::vector<std::vector<nn::TrajSample>> scaled;
    for (const auto& c : cand)
      for (double f : config.trajpred_speed_scales) {
        std::vector<nn::TrajSample> s = c;
        for (nn::TrajSample& ts : s) {
          for (int t = 1; t < ts.ego.rows(); ++t) ts.ego.block(t, kEgoDxy, 1, 2) *= f;
          EgoToGlobal(ts.ego, &ts.trans, &ts.root_orient);
        }
        scaled.push_back(std::move(s));
      }
    cand = std::move(scaled);
  }
  const int KS = static_cast<int>(cand.size());  // Stage III candidates; one more: the static-camera start
  // With cameras from the background, one run only: from the level static camera (through the
  // shifted intrinsics), the camera held still by its smoothness weights.
  const bool background_run = background && config.use_trajpred;
  const bool static_start = background_run || (config.static_camera_start && config.use_trajpred && config.oracle_trajectory.empty());
  // One more run with every camera held at the level static camera (static_camera_candidate).
  // Not for the ablation without the ego trajectory: its E_reg has no steps to test.
  const bool held_static = !background_run && config.static_camera_candidate && config.use_trajpred &&
                           config.oracle_trajectory.empty() && !config.stage4.world_trajectory_reg;
  const int KF = KS + (static_start ? 1 : 0);  // free-camera runs
  const int KC = KF + (held_static ? 1 : 0);
  res.timings_s.emplace_back("trajpred", Seconds(t0));

  GlobalOptOptions stage4 = config.stage4;
  if (!config.use_trajpred) {
    GlobalOptWeights& W = stage4.weights;
    W.reg_dxy = W.reg_z = W.reg_eta = W.reg_dphi = 0.0;
    stage4.optimize_cameras = false;  // the given (static) cameras, as the paper's SLAM cameras
  }
  // Person order in Stage IV: the anchor first, so that the gauge sits on the person the
  // cameras came from.
  std::vector<int> order = {anchor};
  for (int i = 0; i < P; ++i)
    if (i != anchor) order.push_back(i);

  const bool heading_from_estimates = config.heading_from_estimates && config.use_trajpred && config.oracle_trajectory.empty();
  // The heading slots of the E_reg target are then the estimates seen through one static
  // camera, which a panning camera makes wrong by its pan: no dphi residual (the authors mask
  // dphi on every frame, `dheading_mask`); the body's heading is held by E_traj through the
  // camera and, across occlusions, by root_smooth.
  if (heading_from_estimates) stage4.weights.reg_dphi = 0.0;
  double t_cam = 0, t_opt = 0;
  int chosen = -1;
  GlobalOptResult best_opt;
  std::vector<Eigen::Matrix4d> best_init_cams;
  std::vector<Eigen::MatrixXd> best_init_root(P), best_init_orient(P);
  for (int k = background_run ? KS : 0; k < KC; ++k) {
    // Cameras from the anchor person, then everyone else placed where the cameras see them.
    auto tc = Clock::now();
    std::vector<Eigen::MatrixXd> init_root(P), init_orient(P), ego(P);
    const int kc = k < KS ? k : 0;  // the static-camera runs keep candidate 0's E_reg target
    const bool from_static = k >= KS;  // the static-camera start, free (k < KF) or held (k == KF)
    const bool held = k >= KF;
    for (int i = 0; i < P; ++i) init_root[i] = cand[kc][i].trans, init_orient[i] = cand[kc][i].root_orient, ego[i] = cand[kc][i].ego;
    const PersonResult& a = res.people[anchor];
    if (heading_from_estimates) {
      // The authors' order: a static camera from the anchor's first visible frame, every
      // person's heading from the estimates seen through it; the per-frame cameras follow.
      const int t0 = static_cast<int>(std::find(a.visible_used.begin(), a.visible_used.end(), true) - a.visible_used.begin());
      const Eigen::Matrix4d C0 =
          CameraFromPersonPose(init_root[anchor].row(t0).transpose(), init_orient[anchor].row(t0).transpose(),
                               obs.est_root_cam[anchor].row(t0).transpose(), obs.est_orient_cam[anchor].row(t0).transpose());
      for (int i = 0; i < P; ++i) {
        ego[i] = EgoWithEstimatedHeading(ego[i], C0, obs.est_root_cam[i], obs.est_orient_cam[i], res.people[i].visible_used);
        EgoToGlobal(ego[i], &init_root[i], &init_orient[i]);
      }
    }
    std::vector<Eigen::Matrix4d> init_cams;
    if (from_static) {
      const Eigen::Matrix4d C = LevelStaticCamera(body, obs.est_root_cam[anchor], obs.est_orient_cam[anchor], a.pose_body,
                                                  a.betas, a.visible_used);
      init_cams.assign(T, C);
      for (int i = 0; i < P; ++i)
        StaticCameraTrajectory(C, obs.est_root_cam[i], obs.est_orient_cam[i], res.people[i].visible_used, false, &init_root[i],
                               &init_orient[i]);
    } else {
      init_cams = config.use_trajpred ? InitialCameras(init_root[anchor], init_orient[anchor], obs.est_root_cam[anchor],
                                                       obs.est_orient_cam[anchor], a.visible_used)
                                      : static_cams;
    }
    for (int i = 0; i < P && config.use_trajpred && !from_static; ++i) {
      if (i == anchor) continue;
      const PersonResult& pr = res.people[i];
      int f = -1;
      for (int t = 0; t < T && f < 0; ++t)
        if (pr.visible_used[t] && a.visible_used[t]) f = t;
      for (int t = 0; t < T && f < 0; ++t)
        if (pr.visible_used[t]) f = t;
      const Eigen::Matrix4d& C = init_cams[f];
      const Mat3 Rt = C.topLeftCorner<3, 3>().transpose();
      const Eigen::Vector3d p_world = Rt * (obs.est_root_cam[i].row(f).transpose() - C.topRightCorner<3, 1>());
      const Mat3 R_world = Rt * rot::AxisAngleToMatrix<double>(obs.est_orient_cam[i].row(f).transpose());
      PlaceTrajectory(f, p_world.head<2>(), RootHeading(rot::MatrixToQuat<double>(R_world)), &init_root[i], &init_orient[i]);
    }
    t_cam += Seconds(tc);

    // Stage IV.
    tc = Clock::now();
    GlobalOptInput in;
    in.fps = obs.fps;
    in.K = obs.K;
    in.init_cam_from_world = init_cams;
    for (int i : order) {
      const PersonResult& pr = res.people[i];
      GlobalOptPerson gp;
      gp.pose_body = pr.pose_body;
      gp.betas = pr.betas;
      gp.init_root_world = init_root[i];
      gp.init_orient_world = init_orient[i];
      gp.ego_pred = ego[i];
      if (heading_from_estimates && config.fixed_travel_heading) {
        gp.travel_heading.resize(T);
        for (int t = 0; t < T; ++t)
          gp.travel_heading(t) = RootHeading(rot::AxisAngleToQuat<double>(init_orient[i].row(t).transpose()));
      }
      gp.visible = pr.visible_used;
      gp.est_root_cam = obs.est_root_cam[i];
      gp.est_orient_cam = obs.est_orient_cam[i];
      gp.keypoints_px = obs.keypoints_px[i];
      in.people.push_back(std::move(gp));
    }
    GlobalOptOptions stage4_k = stage4;
    if (held) stage4_k.optimize_cameras = false;
    if (background_run) stage4_k.weights.cam_rot_smooth = stage4_k.weights.cam_centre_smooth = config.background_camera_smooth;
    GlobalOptResult opt = OptimizeGlobal(body, in, stage4_k);
    t_opt += Seconds(tc);
    res.stage4_candidate_costs.push_back(opt.final_cost);
    res.stage4_candidate_step_rms.push_back(opt.visible_step_rms);
    // Free-camera runs: the lowest energy. The held static camera replaces that winner when
    // its world trajectory walks as Stage III says on the visible steps (the energies of a
    // held and a free camera are not comparable: the free one is never higher).
    const bool take = held ? opt.visible_step_rms > 0 && opt.visible_step_rms <= config.static_camera_max_step_rms &&
                                 opt.visible_step_rms >= config.static_camera_min_step_ratio * best_opt.visible_step_rms
                           : chosen < 0 || opt.final_cost < best_opt.final_cost;
    if (take) {
      chosen = k;
      best_opt = std::move(opt);
      best_init_cams = init_cams;
      best_init_root = init_root;
      best_init_orient = init_orient;
    }
  }
  res.timings_s.emplace_back("camera_init", t_cam);
  res.stage4_candidate = chosen;
  res.init_cam_from_world = best_init_cams;
  res.cam_from_world = best_opt.cam_from_world;
  res.stage4_initial_cost = best_opt.initial_cost;
  res.stage4_final_cost = best_opt.final_cost;
  res.stage4_iterations = best_opt.iterations;
  res.stage4_focal_scale = best_opt.focal_scale;
  if (background) res.background_shift_px = obs_in.background_shift_px;
  for (int i = 0; i < P; ++i) {
    res.people[i].init_root_world = best_init_root[i];
    res.people[i].init_root_orient = best_init_orient[i];
  }
  for (size_t k = 0; k < order.size(); ++k) {
    PersonResult& pr = res.people[order[k]];
    pr.root_world = best_opt.root_world[k];
    pr.root_orient = best_opt.orient_world[k];
  }
  res.timings_s.emplace_back("optimize", t_opt);

  // SMPL translation and world joints of the result.
  t0 = Clock::now();
  for (PersonResult& pr : res.people)
    pr.joints_world = WorldJoints(body, pr.root_world, pr.root_orient, pr.pose_body, pr.betas, &pr.trans);
  res.timings_s.emplace_back("output", Seconds(t0));
  return res;
}

Eigen::MatrixXd WorldJoints(const BodyModel& body, const Eigen::MatrixXd& root_world, const Eigen::MatrixXd& orient_world,
                            const Eigen::MatrixXd& pose_body, const Eigen::MatrixXd& betas, Eigen::MatrixXd* smpl_trans) {
  const int T = static_cast<int>(root_world.rows());
  if (orient_world.rows() != T || pose_body.rows() != T || betas.rows() != T || pose_body.cols() != 3 * (kNumJoints - 1))
    throw MakeError("WorldJoints: inconsistent rows (root ", T, ", orientation ", orient_world.rows(), ", pose ", pose_body.rows(),
                    " x ", pose_body.cols(), ", betas ", betas.rows(), ")");
  Eigen::MatrixXd joints(T, 3 * kNumJoints);
  if (smpl_trans) smpl_trans->resize(T, 3);
  JointMat rest;
  Eigen::VectorXd last_betas;
  for (int t = 0; t < T; ++t) {
    const Eigen::VectorXd b = betas.row(t).transpose();
    if (t == 0 || b != last_betas) rest = RestJoints(body, b), last_betas = b;
    JointMat pose = JointMat::Zero();
    pose.row(0) = orient_world.row(t);
    for (int j = 1; j < kNumJoints; ++j) pose.row(j) = pose_body.row(t).segment<3>(3 * (j - 1));
    const Eigen::Vector3d trans = root_world.row(t).transpose() - rest.row(0).transpose();
    const JointMat X = ForwardKinematics(rest, body.parents, pose, trans);
    if (smpl_trans) smpl_trans->row(t) = trans.transpose();
    for (int j = 0; j < kNumJoints; ++j) joints.row(t).segment<3>(3 * j) = X.row(j);
  }
  return joints;
}

Eigen::Matrix4d LevelStaticCamera(const BodyModel& body, const Eigen::MatrixXd& est_root_cam, const Eigen::MatrixXd& est_orient_cam,
                                  const Eigen::MatrixXd& pose_body, const Eigen::MatrixXd& betas, const std::vector<bool>& visible) {
  std::vector<int> idx;
  for (int t = 0; t < static_cast<int>(visible.size()); ++t)
    if (visible[t]) idx.push_back(t);
  if (idx.empty()) throw Error("LevelStaticCamera: no visible frame");
  const int n = std::min<int>(60, static_cast<int>(idx.size()));
  std::vector<double> lowest;  // camera y (down) of the lowest joint
  for (int k = 0; k < n; ++k) {
    const int t = idx[static_cast<size_t>(k) * idx.size() / n];
    const JointMat off = PelvisRelativeJoints(body, betas.row(t).transpose(), pose_body.row(t).transpose());
    const Mat3 R = rot::AxisAngleToMatrix<double>(est_orient_cam.row(t).transpose());
    double y = -1e30;
    for (int j = 0; j < kNumJoints; ++j) y = std::max(y, (R * off.row(j).transpose() + est_root_cam.row(t).transpose()).y());
    lowest.push_back(y);
  }
  std::nth_element(lowest.begin(), lowest.begin() + lowest.size() / 2, lowest.end());
  const double h = lowest[lowest.size() / 2];
  Eigen::Matrix4d C = Eigen::Matrix4d::Identity();
  C.topLeftCorner<3, 3>() << 0, -1, 0, 0, 0, -1, 1, 0, 0;  // rows: camera x, y, z in world coordinates
  C.topRightCorner<3, 1>() = -C.topLeftCorner<3, 3>() * Eigen::Vector3d(0, 0, h);
  return C;
}

void StaticCameraTrajectory(const Eigen::Matrix4d& cam_from_world, const Eigen::MatrixXd& est_root_cam,
                            const Eigen::MatrixXd& est_orient_cam, const std::vector<bool>& visible, bool hold_last,
                            Eigen::MatrixXd* root_world, Eigen::MatrixXd* orient_world) {
  const int T = static_cast<int>(visible.size());
  if (est_root_cam.rows() != T || est_orient_cam.rows() != T)
    throw MakeError("StaticCameraTrajectory: ", est_root_cam.rows(), " / ", est_orient_cam.rows(), " estimate rows for ", T, " frames");
  const Mat3 Rt = cam_from_world.topLeftCorner<3, 3>().transpose();
  const Eigen::Vector3d tcw = cam_from_world.topRightCorner<3, 1>();
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(T, 3), q = Eigen::MatrixXd::Zero(T, 3);
  for (int t = 0; t < T; ++t) {
    if (!visible[t]) continue;
    p.row(t) = (Rt * (est_root_cam.row(t).transpose() - tcw)).transpose();
    q.row(t) = rot::MatrixToAxisAngle<double>(Rt * rot::AxisAngleToMatrix<double>(est_orient_cam.row(t).transpose())).transpose();
  }
  *root_world = hold_last ? LastPoseInfill(p, visible) : InterpolateRows(p, visible);
  *orient_world = hold_last ? LastPoseInfill(q, visible) : SlerpInfill(q, visible);
}

void CameraPathTrajectory(const std::vector<Eigen::Matrix4d>& cam_from_world, const Eigen::MatrixXd& est_root_cam,
                          const Eigen::MatrixXd& est_orient_cam, const std::vector<bool>& visible, Eigen::MatrixXd* root_world,
                          Eigen::MatrixXd* orient_world) {
  const int T = static_cast<int>(visible.size());
  if (est_root_cam.rows() != T || est_orient_cam.rows() != T || static_cast<int>(cam_from_world.size()) != T)
    throw MakeError("CameraPathTrajectory: ", est_root_cam.rows(), " / ", est_orient_cam.rows(), " estimate rows and ",
                    cam_from_world.size(), " cameras for ", T, " frames");
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(T, 3), q = Eigen::MatrixXd::Zero(T, 3);
  for (int t = 0; t < T; ++t) {
    if (!visible[t]) continue;
    const Mat3 Rt = cam_from_world[t].topLeftCorner<3, 3>().transpose();
    p.row(t) = (Rt * (est_root_cam.row(t).transpose() - cam_from_world[t].topRightCorner<3, 1>())).transpose();
    q.row(t) = rot::MatrixToAxisAngle<double>(Rt * rot::AxisAngleToMatrix<double>(est_orient_cam.row(t).transpose())).transpose();
  }
  *root_world = InterpolateRows(p, visible);
  *orient_world = SlerpInfill(q, visible);
}

void WriteResultNpz(const std::string& path, const PipelineResult& r) {
  const int P = static_cast<int>(r.people.size());
  NpzMap m;
  auto collect = [&](auto member) {
    std::vector<const Eigen::MatrixXd*> v;
    for (const PersonResult& p : r.people) v.push_back(&(p.*member));
    return v;
  };
  m["fps"] = Scalar(r.fps);
  m["trans"] = Stack(collect(&PersonResult::trans));
  m["root_world"] = Stack(collect(&PersonResult::root_world));
  m["root_orient"] = Stack(collect(&PersonResult::root_orient));
  m["pose_body"] = Stack(collect(&PersonResult::pose_body));
  m["betas_per_frame"] = Stack(collect(&PersonResult::betas));
  m["joints_world"] = Stack(collect(&PersonResult::joints_world), true);
  m["init_root_world"] = Stack(collect(&PersonResult::init_root_world));
  m["init_root_orient"] = Stack(collect(&PersonResult::init_root_orient));
  // One shape per person: the mean of the interpolated per-frame shapes.
  Eigen::MatrixXd betas_mean(P, P ? r.people[0].betas.cols() : 0);
  for (int i = 0; i < P; ++i) betas_mean.row(i) = r.people[i].betas.colwise().mean();
  m["betas"] = NdArray::FromMatrix<double>(betas_mean);
  m["cam_from_world"] = Cameras(r.cam_from_world);
  m["init_cam_from_world"] = Cameras(r.init_cam_from_world);
  std::vector<std::vector<bool>> infilled, visible, dropped;
  for (const PersonResult& p : r.people) {
    std::vector<bool> f(p.visible_used.size());
    for (size_t t = 0; t < f.size(); ++t) f[t] = !p.visible_used[t];
    infilled.push_back(f);
    visible.push_back(p.visible_used);
    dropped.push_back(p.dropped);
  }
  m["infilled"] = BoolArray(infilled);
  m["visible_used"] = BoolArray(visible);
  m["dropped_flips"] = BoolArray(dropped);
  if (P > 0 && !r.people[0].pose_body_samples.empty()) {
    const int64_t S = static_cast<int64_t>(r.people[0].pose_body_samples.size());
    const int64_t T = r.people[0].pose_body.rows();
    std::vector<double> v;
    v.reserve(S * P * T * 69);
    for (int64_t s = 0; s < S; ++s)
      for (const PersonResult& p : r.people)
        for (int64_t t = 0; t < T; ++t)
          for (int c = 0; c < 69; ++c) v.push_back(p.pose_body_samples.at(s)(t, c));
    m["pose_body_samples"] = NdArray::From<double>({S, static_cast<int64_t>(P), T, 69}, v);
  }
  m["anchor_person"] = NdArray::From<int32_t>({}, {r.anchor_person});
  m["stage4_initial_cost"] = Scalar(r.stage4_initial_cost);
  m["stage4_final_cost"] = Scalar(r.stage4_final_cost);
  m["stage4_iterations"] = NdArray::From<int32_t>({}, {r.stage4_iterations});
  m["stage4_focal_scale"] = Scalar(r.stage4_focal_scale);
  if (r.background_shift_px.size() > 0) {
    m["background_shift_px"] = NdArray::FromMatrix<double>(r.background_shift_px);
  }
  m["stage4_candidate"] = NdArray::From<int32_t>({}, {r.stage4_candidate});
  m["stage4_candidate_costs"] = NdArray::From<double>({static_cast<int64_t>(r.stage4_candidate_costs.size())}, r.stage4_candidate_costs);
  m["stage4_candidate_step_rms"] =
      NdArray::From<double>({static_cast<int64_t>(r.stage4_candidate_step_rms.size())}, r.stage4_candidate_step_rms);
  std::string names;
  std::vector<double> secs;
  for (const auto& [name, s] : r.timings_s) {
    names += (names.empty() ? "" : ",") + name;
    secs.push_back(s);
    m["time_" + name + "_s"] = Scalar(s);
  }
  m["timing_stages"] = NdArray::FromString(names);
  m["timings_s"] = NdArray::From<double>({static_cast<int64_t>(secs.size())}, secs);
  WriteNpz(path, m);
}

}  // namespace glamr

// Stage IV of GLAMR (paper section 3.3): joint optimisation of every person's global root
// trajectory and every frame's camera against the video evidence, with Ceres.
//
// Variables: per person and frame the world pelvis position p (3) and root orientation q (unit
// quaternion w x y z, base orientation included); per frame the camera cam_from_world
// (quaternion + translation). The body pose and shape are fixed (they come from Stage II).
//
// Energy (each term a mean over its elements, as in equations 9-14 of the paper):
//   E_2D   Geman-McClure-robust reprojection of the 24 joints against the 2D keypoints;
//          keypoints with confidence below min_conf are dropped.
//   E_traj camera-frame root orientation (geodesic angle) and pelvis position against the
//          estimator's camera-frame estimates.
//   E_reg  the egocentric trajectory psi (src/motion/ego_trajectory.h) of the variables against
//          the predictor's, with per-element weights; frame 0's xy and heading are free. Each
//          psi_t depends only on the global states at t-1 and t, so the residuals are written
//          between consecutive states: the energy is the ego one, the Jacobian stays banded.
//   E_cam  camera rotation and centre smoothness plus the up-vector term <C_t^y, Y>.
//   E_pen  inter-person penetration of sphere proxies on the joints (off by default).
// Per-frame differences (ego dxy and dphi, camera and root smoothness) are multiplied by the
// frame rate, so that the weights are per second and do not depend on fps.
//
// Gauge: the energy is invariant to moving the whole scene in world xy and turning it about
// world z. Person 0's frame-0 x, y (a subset manifold) and world yaw (an orientation manifold
// without the world-z direction) are held at their initial values. With a fixed heading path
// (GlobalOptPerson::travel_heading) person 0's path fixes the yaw instead and its frame-0
// orientation is free.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "src/body/body_model.h"

namespace glamr {

// Weights of the energy terms. Defaults are the paper's (../shared/notes/glamr-reference.md,
// Stage IV, dynamic-camera config) unless marked otherwise.
struct GlobalOptWeights {
  double kp2d = 1.0;
  double kp2d_sigma_px = 100.0;  // Geman-McClure scale
  double kp2d_min_conf = 0.3;    // keypoints below this confidence are dropped
  double traj_orient = 1e5;      // camera-frame root orientation, per rad^2
  double traj_trans = 1e2;       // camera-frame pelvis position, per m^2 (ours: the paper's w_t has no value)
  double reg_dxy = 3e2;          // ego step (per (m/s)^2 after fps scaling)
  double reg_z = 1e2;            // ego root height
  double reg_eta = 5e3;          // ego tilt (6D)
  double reg_dphi = 3e3;         // ego heading change (cos, sin; per (rad/s)^2 after fps scaling)
  // reg_dxy is multiplied by this on steps between two visible frames (ours; 1: the paper's
  // E_reg everywhere). Below 1 the keypoints and camera-frame estimates, not Stage III's speed,
  // set the steps where the person is seen, and Stage III fills the gaps.
  double reg_dxy_visible_scale = 1.0;
  double root_smooth = 1e2;      // world root-orientation smoothness across occluded frames (ours; the implementation has 1e3 everywhere)
  double root_smooth_visible = 0.0;  // the same between two visible frames (0: E_traj alone holds them)
  double cam_rot_smooth = 1e1;   // camera rotation smoothness
  // cam_rot_smooth is multiplied by this on steps where no person is seen on both frames
  // (ours; 1: the paper's prior everywhere). No evidence holds the camera there, and a camera
  // that turns across a gap moves every person seen after it (docs/pipeline.md, "What limits
  // the presets").
  double cam_rot_smooth_unseen_scale = 1.0;
  // Camera angular acceleration (ours, 0 in the paper): w Log(R_t+1 R_t^T) - Log(R_t R_t-1^T),
  // times fps^2, per (rad/s^2)^2. Unlike cam_rot_smooth it does not penalise a steady pan.
  double cam_rot_accel = 0.0;
  double cam_centre_smooth = 1e1;  // camera centre smoothness (ours; the paper's 1e3 holds the camera still, docs/pipeline.md)
  double cam_up = 1e6;           // camera up-vector term
  double pen = 0.0;              // inter-person penetration (off by default, as in the implementation)
  double pen_radius_m = 0.12;    // sphere proxy radius around each joint
  bool scale_by_fps = true;      // multiply per-frame differences by fps
  // E_reg of the ablation "w/o Opt Ego Trajectory" (GlobalOptOptions::world_trajectory_reg;
  // ours, the paper gives no values): world pelvis position per m^2, root orientation per rad^2.
  double reg_world_pos = 1e2;
  double reg_world_orient = 5e3;
  // Prior on the log of the focal-length scale, w (log s)^2 (GlobalOptOptions::optimize_focal; ours).
  double focal_prior = 10.0;
};

struct GlobalOptOptions {
  GlobalOptWeights weights;
  int max_iterations = 50;  // 3000 frames of exact input converge in 35 (build/bench/pipeline_bench)
  int num_threads = 1;
  // "sparse_normal_cholesky", "sparse_schur", "iterative_schur" or "dense_qr" (tiny problems).
  std::string linear_solver = "sparse_normal_cholesky";
  bool optimize_cameras = true;  // false: cameras held at their initial values
  // Optimise each camera as cam_from_anchor (relative to person 0's pose in that frame) instead
  // of cam_from_world: the same energy and optimum, but the solver can move the anchor's world
  // trajectory without fighting the camera-frame evidence (on 1000 frames of exact input the
  // world-parameterised solve stops 10 m from the truth; docs/pipeline.md). Only with
  // optimize_cameras.
  bool cameras_relative_to_anchor = true;
  bool verbose = false;          // print Ceres' per-iteration log
  // The ablation "Ours w/o Opt Ego Trajectory" (paper Table 5): E_reg holds the 6-DoF world root
  // trajectory (position and orientation of every frame) to the initial one, i.e. Stage III's
  // trajectory placed in the world, instead of the egocentric psi to ego_pred; weights
  // reg_world_pos and reg_world_orient replace reg_dxy, reg_z, reg_eta, reg_dphi.
  bool world_trajectory_reg = false;
  // Optimise one focal-length scale s for all frames (ours, not in the paper): fx, fy and skew
  // of every K are multiplied by s, and the estimator's camera-frame depths (read through the
  // given K) by s. With approximate intrinsics (the paper's f = 600 for Dynamic Human3.6M crops
  // of a 1150 px camera) the evidence holds people at about half their depth, and a walk along
  // the optical axis at half its pace; E_reg's metric steps can then set the scale. Bounded to
  // [focal_scale_min, focal_scale_max], held by weights.focal_prior.
  bool optimize_focal = false;
  double focal_scale_min = 0.5, focal_scale_max = 4.0;
};

// One person's data for Stage IV, all with the same T rows (frames).
struct GlobalOptPerson {
  Eigen::MatrixXd pose_body;          // T x 69 body pose (infilled), fixed
  Eigen::MatrixXd betas;              // T x B shape per frame (interpolated), fixed
  Eigen::MatrixXd init_root_world;    // T x 3 initial world pelvis position
  Eigen::MatrixXd init_orient_world;  // T x 3 initial world root orientation (axis-angle)
  Eigen::MatrixXd ego_pred;           // T x 11 predicted egocentric trajectory
  std::vector<bool> visible;          // T: camera-frame estimates and keypoints exist
  Eigen::MatrixXd est_root_cam;       // T x 3 estimated camera-frame pelvis position
  Eigen::MatrixXd est_orient_cam;     // T x 3 estimated camera-frame root orientation (axis-angle)
  Eigen::MatrixXd keypoints_px;       // T x 72: x, y, confidence of the 24 joints (rows may be empty: T x 0 = none)
  // Optional fixed heading path (T radians; empty = off). When set, E_reg's steps (dx, dy) are
  // measured in the frame of travel_heading[t-1] + delta (delta one free yaw per person; the
  // first person's is held, it fixes the gauge) instead of the root orientation's own heading,
  // and the dphi residual is dropped: the body's heading is then free per frame, held by E_traj
  // where the person is seen and by root_smooth across occlusions. This is the authors'
  // dheading mask with a per-frame world heading offset (docs/pipeline.md).
  Eigen::VectorXd travel_heading;
};

struct GlobalOptInput {
  double fps = 30.0;
  std::vector<GlobalOptPerson> people;
  std::vector<Eigen::Matrix4d> init_cam_from_world;  // T
  std::vector<Eigen::Matrix3d> K;                    // T intrinsics (or 1, used for every frame)
};

struct GlobalOptResult {
  std::vector<Eigen::MatrixXd> root_world;    // per person T x 3 world pelvis position
  std::vector<Eigen::MatrixXd> orient_world;  // per person T x 3 world root orientation (axis-angle)
  std::vector<Eigen::Matrix4d> cam_from_world;
  double initial_cost = 0, final_cost = 0;
  int iterations = 0;
  double solve_seconds = 0;
  // RMS (m/s) of E_reg's step residual (dx, dy) at the optimum, unweighted, over the steps
  // between two visible frames of every person (the steps where Stage III read observed body
  // poses); 0 when there is no such step or no E_reg. The pipeline's static-camera test
  // (PipelineConfig::static_camera_max_step_rms) reads it.
  double visible_step_rms = 0;
  double focal_scale = 1.0;  // the optimised focal-length scale (1 unless optimize_focal)
  std::string report;  // Ceres' brief report
};

// "" when [min, max] are valid bounds of GlobalOptOptions' focal-length scale (0.01 <= min <=
// max <= 100), else what is wrong (OptimizeGlobal and the pipeline config check with it).
std::string FocalScaleBoundsError(double min, double max);

// Runs Stage IV. Throws glamr::Error naming the field when sizes disagree (people with
// different T, T x 72 keypoints, K count, ...) or when there is nobody.
GlobalOptResult OptimizeGlobal(const BodyModel& body, const GlobalOptInput& input, const GlobalOptOptions& options = {});

// Camera-frame-free pieces shared with the pipeline and the tests.

// Joint positions of a posed body relative to its pelvis, with root orientation identity:
// 24 x 3 for frame t of pose_body (69) and betas (B). world joint j = R_root * offset_j + p.
JointMat PelvisRelativeJoints(const BodyModel& body, const Eigen::VectorXd& betas, const Eigen::VectorXd& pose_body69);

// Rest pelvis position of a shape (J_0): SMPL's trans = pelvis - J_0.
Eigen::Vector3d RestPelvis(const BodyModel& body, const Eigen::VectorXd& betas);

// cam_from_world of frame t from one person's world root pose and its camera-frame estimate:
// the inverse of T_world_person * T_cam_person^-1.
Eigen::Matrix4d CameraFromPersonPose(const Eigen::Vector3d& root_world, const Eigen::Vector3d& orient_world_aa,
                                     const Eigen::Vector3d& root_cam, const Eigen::Vector3d& orient_cam_aa);

}  // namespace glamr

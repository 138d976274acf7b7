// The GLAMR pipeline after Stage I (docs/pipeline.md): clean-up, Stage II (motion infiller),
// Stage III (trajectory predictor), camera initialisation and Stage IV (global optimisation),
// from an observation archive to the world motion of every person and the camera path.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "src/body/body_model.h"
#include "src/glamr/global_opt.h"
#include "src/glamr/observations.h"

namespace glamr {
class MotionMatchDatabase;
namespace nn {
class Infiller;
class TrajPredictor;
}  // namespace nn

// Bounds of the config's counts: Stage II samples kept in memory, Stage IV runs.
constexpr int kMaxPipelineSamples = 1000;
constexpr int kMaxTrajCandidates = 100;

struct PipelineConfig {
  std::string infiller_path = "models/infiller.pt";
  // Optional coarse infiller for long gaps (models.infiller_coarse; nn::InfillOptions::coarse,
  // its frame step from its training metadata), given keyframes in every gap of at least
  // coarse_min_gap frames. "": off.
  std::string infiller_coarse_path;
  int coarse_min_gap = 60;
  // Optional motion matching in Stage II (infill_match; nn::InfillOptions::match): the last
  // match_samples of the samples fill each gap with real motion of the library match_motions
  // (a folder with index.json, `glamr motion import`), split match_split. "" or 0: off.
  std::string match_motions, match_split = "train";
  int match_samples = 0;
  // Optional motion matching in Stage III (trajectory_match; MotionMatchTrajectory): the root
  // steps (dx, dy) of every Stage III candidate become (1 - w) times the network's plus w times
  // those of the library stretches whose body motion best matches each window of
  // traj_match_window frames (traj_match_matches averaged), w = traj_match_weight; the
  // library traj_match_motions, split traj_match_split. Steps into a frame that is not
  // visible, or whose previous frame is not, take w = traj_match_occluded_weight instead (their
  // body motion is Stage II's; the config file's default: traj_match_weight). Both 0: off.
  std::string traj_match_motions, traj_match_split = "train";
  int traj_match_window = 30, traj_match_matches = 5;
  double traj_match_weight = 0.0, traj_match_occluded_weight = 0.0;
  bool TrajMatchOn() const { return traj_match_weight > 0 || traj_match_occluded_weight > 0; }
  // Whether Stage III's steps are matched in a run: the block on, and a Stage III that runs
  // (not the ablation without it, nor an oracle trajectory). Only then is the database needed.
  bool TrajMatchUsed() const { return TrajMatchOn() && use_trajpred && oracle_trajectory.empty(); }
  std::string trajpred_path = "models/trajpred_pipeline.pt";  // Stage III weights trained on infilled input (models/trajpred.md)
  int num_samples = 1;     // Stage II samples; sample 0 goes on through Stages III and IV
  uint64_t seed = 0;
  bool prior_mean = true;  // sample 0 uses the priors' means (deterministic best guess)
  // Stage II's sample 0 is a seeded prior sample even when prior_mean is set (Stage III keeps
  // its prior mean): the prior mean of the infiller is the average of the motions it could
  // fill, which moves at a fraction of the truth's speed (docs/infiller.md).
  bool infill_sample = true;
  // false: the ablation "GLAMR w/o trajectory predictor" (paper Table 5): Stage III is
  // skipped; trajectories come from the camera-frame estimates seen by a level static camera
  // (LevelStaticCamera), interpolated over occlusions, and Stage IV runs without E_reg with the cameras held.
  bool use_trajpred = true;
  // With use_trajpred false: per-frame cameras (T of them, e.g. SfM's, eval/sfm.h) instead of
  // the level static camera, held in Stage IV (the paper's SLAM cameras). Empty: the static camera.
  std::vector<Eigen::Matrix4d> fixed_cam_from_world;
  // Stage III candidates: the prior mean (or first sample) plus trajpred_candidates - 1
  // samples; Stage IV runs from each and the lowest final energy wins (1: the prior mean only).
  int trajpred_candidates = 1;  // at most kMaxTrajCandidates
  // Each Stage III candidate is also tried with its steps (ego dx, dy) scaled by each of these
  // factors, as its own Stage IV run and E_reg target; the lowest energy wins (docs/pipeline.md).
  std::vector<double> trajpred_speed_scales = {1.0};
  // Also start Stage IV from the level static camera with every person where its estimates put
  // them (the w/o-trajpred trajectory), keeping Stage III's E_reg target; the lowest energy wins.
  bool static_camera_start = false;
  // A static-camera candidate (ours; docs/pipeline.md, "What limits the presets"): one more
  // Stage IV run with every camera held at the level static camera (people start where its
  // estimates put them; E_reg keeps candidate 0's target). It replaces the free-camera winner
  // when the RMS of its E_reg step residual (dx, dy) over the steps between two visible frames
  // (GlobalOptResult::visible_step_rms, m/s) is at most static_camera_max_step_rms: where the
  // person is seen, Stage III reads observed body poses, so a static camera whose world
  // trajectory walks as Stage III says there explains the evidence without turning the camera.
  // It must also be at least static_camera_min_step_ratio times the free winner's: a free
  // camera that fits Stage III's steps hardly better than the static one moved for the evidence
  // (an orbit), not to absorb Stage III's error.
  bool static_camera_candidate = true;
  double static_camera_max_step_rms = 0.6;   // m/s, in [0, 10]
  double static_camera_min_step_ratio = 2.0;  // in [0, 100]
  // Diagnostic ablation "oracle Stage III": a glamr synth gt.npz (trans and root_orient,
  // P x T x 3) whose true trajectories replace the predictor's in the initialisation and in
  // E_reg, bounding what a perfect predictor would give. Empty: the predictor.
  std::string oracle_trajectory;
  // Diagnostic ablation "oracle Stage II": a glamr synth gt.npz whose true body pose
  // (pose_body, P x T x 69) replaces Stage II's output on the frames Stage II fills (every
  // frame not visible after the clean-up), bounding what a perfect infiller would give Stages
  // III and IV. Empty: the infiller.
  std::string oracle_pose;
  // Heading initialised as the authors do (docs/pipeline.md, step 4): a static camera from the
  // anchor's first visible frame; every person's heading replaced on all frames by the
  // estimator's seen through it (interpolated over occlusions); cameras then set per frame from
  // that trajectory (Stage IV: fixed_travel_heading below). false: Stage III's own heading, as
  // before December 2026.
  bool heading_from_estimates = true;
  // With heading_from_estimates, E_reg has no dphi residual (the authors' dheading mask), and
  // its steps (dx, dy) are measured in each body's own heading, which E_traj ties to the
  // camera where the person is seen (ours, the default): a camera that pans with the person it
  // follows is then turned by Stage III's forward steps. true: in the frame of that heading
  // path as initialised plus one free yaw per person, with a per-frame heading offset on the
  // body (the authors' parameterisation, the default until 16 December 2026; docs/pipeline.md).
  bool fixed_travel_heading = false;
  // Cameras from the background (ours; docs/pipeline.md, "Cameras from the background"): when
  // the observations carry the background's image shift (Observations::background_shift_px,
  // src/video/background_shift.h), every frame's intrinsics take it as a principal-point shift,
  // the estimates are re-read through them, and Stage IV holds one camera still (its rotation
  // and centre smoothness weights become background_camera_smooth) instead of letting every
  // frame's camera turn, which the keypoints alone cannot tell from people moving sideways.
  // Without a shift (no frames, or a track that failed), or with given cameras
  // (fixed_cam_from_world), the run is as with false. On by
  // default (scenes/glamr-run.yaml): callers that hand the pipeline no shift are unaffected.
  bool background_cameras = true;
  double background_camera_smooth = 1e6;  // in [1, 1e12]
  double flip_threshold_rad = 1.0471975511965976;  // pi / 3
  // Stage IV options. The pipeline's camera smoothness is stronger than GlobalOptWeights'
  // defaults (rotation 3e2 instead of the paper's 1e1, centre 1e4, the authors' Dynamic
  // Human3.6M value, instead of 1e1): chosen on the val-split benchmark with the heading
  // initialisation above, where a weak camera prior lets the camera turn with Stage III's
  // speed error (docs/pipeline.md).
  GlobalOptOptions stage4 = PipelineStage4Defaults();

  static GlobalOptOptions PipelineStage4Defaults() {
    GlobalOptOptions o;
    o.weights.cam_rot_smooth = 3e2;
    o.weights.cam_centre_smooth = 1e4;  // the authors' Dynamic Human3.6M config (docs/pipeline.md)
    return o;
  }
};

// Reads a pipeline config (scenes/glamr-run.yaml); absent keys keep their defaults, unknown
// keys and ill-typed values are errors naming file, line and field. Relative model paths are
// relative to the working directory (the repository root for the shipped config).
PipelineConfig LoadPipelineConfig(const std::string& yaml_path);

struct PersonResult {
  Eigen::MatrixXd trans;        // T x 3 SMPL translation (world pelvis - rest pelvis of betas_t)
  Eigen::MatrixXd root_world;   // T x 3 world pelvis position
  Eigen::MatrixXd root_orient;  // T x 3 world root orientation (axis-angle, base included)
  Eigen::MatrixXd pose_body;    // T x 69 (visible frames: the estimate; others: infilled)
  Eigen::MatrixXd betas;        // T x B interpolated shape
  Eigen::MatrixXd joints_world; // T x 72
  Eigen::MatrixXd init_root_world, init_root_orient;  // T x 3 before Stage IV
  std::vector<bool> visible_used;  // after clean-up
  std::vector<bool> dropped;       // visible frames dropped by the clean-up
  std::vector<Eigen::MatrixXd> pose_body_samples;  // num_samples x (T x 69)
};

struct PipelineResult {
  double fps = 30;
  std::vector<PersonResult> people;
  std::vector<Eigen::Matrix4d> cam_from_world, init_cam_from_world;
  int anchor_person = 0;  // the person whose trajectory initialised the cameras
  double stage4_initial_cost = 0, stage4_final_cost = 0;
  int stage4_iterations = 0;
  int stage4_candidate = 0;                    // the Stage III candidate kept
  std::vector<double> stage4_candidate_costs;  // final Stage IV cost of each candidate
  double stage4_focal_scale = 1.0;  // Stage IV's focal-length scale (GlobalOptOptions::optimize_focal)
  std::vector<double> stage4_candidate_step_rms;  // each candidate's GlobalOptResult::visible_step_rms (m/s)
  std::vector<std::pair<std::string, double>> timings_s;  // (stage, seconds) in order
  // T x 2: the background's image shift the run used (PipelineConfig::background_cameras; every
  // frame's principal point is the observations' plus this); empty when none was used.
  Eigen::MatrixXd background_shift_px;
};

// The observations as seen through the background's image shift (obs.background_shift_px, T x
// 2; PipelineConfig::background_cameras): every frame's principal point moved by it, and every
// visible camera-frame position re-read through the new intrinsics at the same pixel and depth.
// Throws when the shift is missing or of the wrong size.
Observations WithBackgroundShift(const Observations& obs);

// Runs every stage on `obs`. Throws glamr::Error when a person has no visible frame left.
// coarse_infiller: the loaded config.infiller_coarse_path (null: none; required when that path
// is set); match: the database of config.match_motions (required when match_samples > 0);
// traj_match: that of config.traj_match_motions (required when config.TrajMatchOn()).
PipelineResult RunPipeline(const BodyModel& body, const Observations& obs, const nn::Infiller& infiller,
                           const nn::TrajPredictor& predictor, const PipelineConfig& config,
                           const nn::Infiller* coarse_infiller = nullptr, const MotionMatchDatabase* match = nullptr,
                           const MotionMatchDatabase* traj_match = nullptr);

// Camera initialisation: cam_from_world of every frame from the anchor person's world
// trajectory and camera-frame estimates where it is visible; slerped (rotation) and lerped
// (centre) between those frames, held before the first and after the last.
std::vector<Eigen::Matrix4d> InitialCameras(const Eigen::MatrixXd& root_world, const Eigen::MatrixXd& orient_world,
                                            const Eigen::MatrixXd& est_root_cam, const Eigen::MatrixXd& est_orient_cam,
                                            const std::vector<bool>& visible);

// Moves a trajectory (T x 3 pelvis positions and axis-angle orientations) by the world xy shift
// and yaw that put frame f on (xy_target, heading_target); z and tilt are kept.
void PlaceTrajectory(int f, const Eigen::Vector2d& xy_target, double heading_target, Eigen::MatrixXd* root_world,
                     Eigen::MatrixXd* orient_world);

// A level, static camera for sequences whose camera motion is unknown: optical axis along
// world +x, horizontal, centre at (0, 0, h) with h chosen so that the person's lowest joint
// lies on the ground z = 0 (median over up to 60 evenly spaced visible frames of the
// camera-frame estimates with the given body pose and shape, T x 69 and T x B).
// Throws when no frame is visible.
Eigen::Matrix4d LevelStaticCamera(const BodyModel& body, const Eigen::MatrixXd& est_root_cam, const Eigen::MatrixXd& est_orient_cam,
                                  const Eigen::MatrixXd& pose_body, const Eigen::MatrixXd& betas, const std::vector<bool>& visible);

// World root trajectory of a person seen by a static camera: visible frames map the camera-
// frame estimates through cam_from_world; the others interpolate positions linearly and
// orientations by slerp (hold_last: both hold the last visible frame instead), holding at the
// ends. Output T x 3 pelvis positions and axis-angle orientations.
void StaticCameraTrajectory(const Eigen::Matrix4d& cam_from_world, const Eigen::MatrixXd& est_root_cam,
                            const Eigen::MatrixXd& est_orient_cam, const std::vector<bool>& visible, bool hold_last,
                            Eigen::MatrixXd* root_world, Eigen::MatrixXd* orient_world);

// The same through per-frame cameras (T of them): visible frames map the estimates through
// their frame's camera; the others interpolate positions linearly and orientations by slerp.
void CameraPathTrajectory(const std::vector<Eigen::Matrix4d>& cam_from_world, const Eigen::MatrixXd& est_root_cam,
                          const Eigen::MatrixXd& est_orient_cam, const std::vector<bool>& visible, Eigen::MatrixXd* root_world,
                          Eigen::MatrixXd* orient_world);

// Root orientations (T x 3 axis-angle, base included) given on the visible frames, filled in
// between: the heading is interpolated linearly (unwrapped, the shorter way round) and the rest
// (tilt, eta) by slerp, held before the first and after the last visible frame; visible rows
// are returned unchanged. Throws when no frame is visible.
Eigen::MatrixXd InterpolateOrientationSeparateHeading(const Eigen::MatrixXd& orient_world, const std::vector<bool>& visible);

// The authors' heading initialisation (init_traj_heading_from_cam) for one person: the heading
// slots of `ego` (frame 0's absolute heading and every dphi) are replaced by those of the
// person's camera-frame estimates seen through the static camera `static_cam_from_world`
// (orientations interpolated with InterpolateOrientationSeparateHeading). Returns the new ego
// trajectory; its steps, height and tilt are ego's.
Eigen::MatrixXd EgoWithEstimatedHeading(const Eigen::MatrixXd& ego, const Eigen::Matrix4d& static_cam_from_world,
                                        const Eigen::MatrixXd& est_root_cam, const Eigen::MatrixXd& est_orient_cam,
                                        const std::vector<bool>& visible);

// World joints (T x 72) of a trajectory with body pose and per-frame shape (FK).
Eigen::MatrixXd WorldJoints(const BodyModel& body, const Eigen::MatrixXd& root_world, const Eigen::MatrixXd& orient_world,
                            const Eigen::MatrixXd& pose_body, const Eigen::MatrixXd& betas, Eigen::MatrixXd* smpl_trans = nullptr);

// Writes result.npz (docs/pipeline.md lists the arrays) atomically.
void WriteResultNpz(const std::string& path, const PipelineResult& result);

}  // namespace glamr

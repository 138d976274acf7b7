// What `glamr run` reads: the obs.npz of a benchmark sequence (docs/dataset-format.md) or the
// same fields written from another estimator (docs/estimates-format.md).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace glamr {

struct Observations {
  std::string path;  // the file it came from (for messages)
  double fps = 30;
  int num_people = 0, num_frames = 0;
  std::vector<Eigen::Matrix3d> K;               // T intrinsics (a single (3, 3) K is repeated)
  std::vector<std::vector<bool>> visible;       // P x T
  std::vector<Eigen::MatrixXd> keypoints_px;    // per person T x 72 (x, y, confidence per joint)
  std::vector<Eigen::MatrixXd> est_root_cam;    // per person T x 3
  std::vector<Eigen::MatrixXd> est_orient_cam;  // per person T x 3 axis-angle
  std::vector<Eigen::MatrixXd> est_pose_body;   // per person T x 69
  std::vector<Eigen::MatrixXd> est_betas;       // per person T x B
  // Optional, not in obs.npz: T x 2, the image shift of the static background in frame t
  // against frame 0 (pixels; src/video/background_shift.h). Empty: none. The pipeline uses it
  // with PipelineConfig::background_cameras.
  Eigen::MatrixXd background_shift_px;
};

// Reads and checks an observation archive: every required field present with consistent
// shapes (P, T from `visible`), finite values in visible frames, fps > 0. Throws glamr::Error
// naming the file, the field and what is wrong (e.g. "obs.npz: field 'est_betas' is missing").
Observations LoadObservations(const std::string& obs_npz_path);

// The value checks of LoadObservations on observations from anywhere (the pipeline's entry
// calls it): consistent sizes, fps in (0, 1e5], intrinsics finite with fx, fy > 0, and in
// visible frames finite estimates of plausible magnitude (root within 10 km of the camera and
// in front of it, keypoints within 1e6 px, rotations and shapes within 1e3). Throws naming
// o.path, the field, the person and the frame.
void CheckObservations(const Observations& o);

// Clean-up of the camera-frame estimates: a visible frame whose root orientation is more than
// `max_jump_rad` from the last kept visible frame is dropped (a flipped estimate). After
// `reanchor_after` consecutive drops the estimate is trusted again (a real change of view).
// Across an occlusion of more than `max_hidden_frames` frames nothing is compared (the person
// may really have turned meanwhile): the first frame after it starts afresh.
// Returns the kept visibility; `dropped` (may be null) receives the dropped frames.
std::vector<bool> DropOrientationFlips(const Eigen::MatrixXd& orient_cam_aa, const std::vector<bool>& visible,
                                       double max_jump_rad, std::vector<bool>* dropped = nullptr, int reanchor_after = 10,
                                       int max_hidden_frames = 5);

// Linear interpolation of the rows where `valid` holds into the others (held constant before
// the first and after the last valid row). Throws when no row is valid or sizes disagree.
Eigen::MatrixXd InterpolateRows(const Eigen::MatrixXd& rows, const std::vector<bool>& valid);

}  // namespace glamr

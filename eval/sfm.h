// Structure-from-motion cameras for the baselines of the paper's Table 1 ("estimates + ... + SfM
// cameras") and Table 5 ("GLAMR w/o trajectory predictor" with SfM cameras): COLMAP (Debian's
// `colmap`, run as a process) on a benchmark sequence's frames with the people masked out by
// the sequence's instance masks (docs/dataset-format.md, masks/), sequential matching and the
// sequence's intrinsics held fixed. The registered cameras are put on the ground plane of the
// reconstruction (z up) and scaled to metres by the camera height that the estimates' lowest
// joints imply; frames COLMAP did not register are interpolated. When SfM fails (too few frames
// registered, no parallax, no ground plane) the record says why and there are no cameras.
// docs/evaluation.md, "SfM cameras".
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "src/body/body_model.h"
#include "src/glamr/observations.h"

namespace glamr::eval {

struct SfmOptions {
  std::string colmap = "colmap";  // the executable
  // Of each COLMAP step. Beside another COLMAP run, 4 of 9 orbit models on two threads were
  // wrong, 1 of 6 on one (docs/evaluation.md). Matches differ between runs on one thread too.
  int threads = 1;
  int nice = 15;                  // run COLMAP under `nice -n`
  int max_frames = 100;           // longer sequences use every k-th frame (the rest interpolated)
  int max_features = 4000;        // SIFT features per image
  int overlap = 10;               // sequential matching: neighbours each side
  double init_min_tri_angle_deg = 2;  // COLMAP's 16 rejects a slow orbit's every initial pair
  int crop_border_px = 16;        // features this close to a pasted crop's border are masked
  int person_dilate_px = 5;       // the people's masks grow by this much
  double min_registered_fraction = 0.5;
  // Camera-centre spread (RMS about the mean) over the median scene depth; below it the
  // cameras barely move (a static camera, a pure rotation) and the reconstruction is not trusted.
  double min_baseline_ratio = 0.02;
  // Baseline ratio per radian of the cameras' turn (RMS angle to their mean rotation); below it
  // the cameras turn but barely move: a pan, whose small translation is the model's error (a
  // moving crop under assumed intrinsics, as on dynamic-h36m), not a path. An orbit about the
  // scene gives about 1, a camera that only moves sideways more.
  double min_baseline_per_turn = 0.3;  // measured: 0.18 on dynamic-h36m's pan, 0.41-0.8 on the crowd orbit
  double min_ground_inlier_fraction = 0.2;  // of the points, on the dominant plane
  uint64_t seed = 0;  // of the ground-plane RANSAC
  // Runs of COLMAP's mapper (random seeds 0, 1, ...) while its model looks broken: too few frames
  // registered, no ground plane, or no registered frame that gives the scale.
  int mapper_attempts = 3;
};

// What happened on one sequence (record.json in the cache).
struct SfmRecord {
  bool ok = false;
  std::string failure;  // why not ok ("" when ok)
  int frames = 0;       // of the sequence
  int frames_used = 0;  // given to COLMAP
  int registered = 0;   // of frames_used, in the largest model
  double registered_fraction = 0;
  int models = 0;  // reconstructions COLMAP made (more than one: it split)
  int mapper_attempts = 0;  // mapper runs (more than one: an earlier model was broken)
  int points = 0;  // 3D points of the largest model
  double features_per_image = 0;  // SIFT features the extractor kept, mean over the frames used
  double reprojection_error_px = 0;  // mean over its points
  double baseline_ratio = 0;
  double turn_deg = 0;  // RMS angle of the registered cameras to their mean rotation
  double ground_inlier_fraction = 0;
  double metres_per_unit = 0;
  double seconds = 0;      // COLMAP's wall time (as recorded when it ran, also when read from the cache)
  double cpu_seconds = 0;  // COLMAP's CPU time, user + system, all its threads (0 in a cache written before it was recorded)
  bool cached = false;
};

struct SfmCameras {
  SfmRecord record;
  std::vector<Eigen::Matrix4d> cam_from_world;  // T (z-up metres) when record.ok, else empty
};

// SfM cameras of the sequence in `seq_dir` (frames/, masks/, obs.npz loaded as `obs`), cached in
// `cache_dir` (cameras.npz, record.json; a later call with the same options reads them). COLMAP's
// work files go to cache_dir/work and are removed afterwards, except its log (cache_dir/colmap.log). Never throws for a failed
// reconstruction (the record says why); throws glamr::Error when the cache cannot be written.
SfmCameras SequenceSfmCameras(const BodyModel& body, const std::string& seq_dir, const Observations& obs,
                              const std::string& cache_dir, const SfmOptions& options = {});

// Errors of a camera path against the truth, both T cameras: rotation, the angle between the
// estimated and true rotation after the one world rotation that best aligns all of them (the
// chordal mean), and camera centre after the similarity (scale, rotation, translation) that
// best aligns the centres.
struct CameraPathErrors {
  double rot_median_deg = 0, rot_max_deg = 0;
  double centre_median_m = 0, centre_max_m = 0;
  double path_length_m = 0;  // of the true centres
  double scale = 1;          // of the aligning similarity (1: the path is in metres)
};
// One sequence's SfM outcome in an evaluation, with the camera errors of every camera source
// against the benchmark's true cameras (has_truth false: gt.npz had none).
struct SfmSequenceReport {
  std::string sequence;
  SfmRecord record;
  bool has_truth = false;
  std::vector<std::pair<std::string, CameraPathErrors>> cameras;  // ("SfM", ...), ("level static camera", ...), results
};

// The parallax test: the spread of the camera centres (RMS about their mean) over the median
// distance of the points from that mean, in `ratio`; returns why the cameras are not trusted
// ("no parallax: ...", below `min_ratio`: a static camera whose crop moves, a pure rotation) or "".
std::string ParallaxFailure(const std::vector<Eigen::Vector3d>& centres, const std::vector<Eigen::Vector3d>& points, double min_ratio,
                            double* ratio);

// The pan test: `baseline_ratio` (above) against the turn of the cameras `rotations` (RMS angle
// to their chordal mean, in `turn_rad`); returns why the cameras are not trusted ("no parallax:
// a pan ...", a baseline ratio below `min_per_rad` times the turn in radians) or "".
std::string PanFailure(const std::vector<Eigen::Matrix3d>& rotations, double baseline_ratio, double min_per_rad, double* turn_rad);

CameraPathErrors CompareCameraPaths(const std::vector<Eigen::Matrix4d>& cam_from_world,
                                    const std::vector<Eigen::Matrix4d>& true_cam_from_world);

}  // namespace glamr::eval

// Benchmark generation: people driven by motion in a scene, seen by a moving camera through an
// oscillating crop, with occluders and missed detections; ground truth, visibility, 2D
// keypoints and simulated per-frame (stage I) estimates. Output format: docs/dataset-format.md.
#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <string>
#include <vector>

#include "src/body/body_model.h"
#include "src/motion/clip.h"
#include "synth/geometry.h"
#include "synth/spec.h"

namespace glamr::synth {

// The 17 SMPL joints closest to Human3.6M's 17 (pelvis, hips, knees, ankles, spine, thorax,
// neck, head, shoulders, elbows, wrists), used by the Dynamic-Human3.6M visibility rule.
extern const std::array<int, 17> kH36mLikeJoints;

// Errors of the simulated estimates on visible frames, measured against ground truth.
struct EstimateErrors {
  int frames = 0;               // visible person-frames measured
  double mpjpe_mm = 0;          // pelvis-aligned, camera frame
  double pa_mpjpe_mm = 0;
  double root_depth_rel = 0;    // RMS relative depth error of the root
  double root_rot_deg = 0;      // RMS root orientation error
  double joint_rot_axis_deg = 0;  // RMS per-axis body-joint rotation error
  double shape_rms = 0;         // RMS beta error
};

// One generated sequence in memory. Indexing: [person][frame].
struct Sequence {
  int num_people = 0, num_frames = 0;
  double fps = 30;
  uint64_t seed = 0;
  std::vector<MotionClip> motion;                 // world motion per person (num_frames each)
  std::vector<std::vector<JointMat>> joints_world;
  std::vector<Mat34> cam_from_world;
  std::vector<Eigen::Matrix3d> K_full, K_crop, K_assumed;
  std::vector<CropWindow> crops;
  int full_width = 0, full_height = 0;
  // Observations.
  std::vector<std::vector<uint8_t>> visible;      // detected (rule and dropouts)
  std::vector<std::vector<uint8_t>> dropped;      // removed by the missed-detection process
  std::vector<std::vector<std::array<uint8_t, kNumJoints>>> joint_visible;
  std::vector<std::vector<std::array<uint8_t, kNumJoints>>> joint_in_crop;
  std::vector<std::vector<Eigen::Vector4d>> bbox;          // crop pixels
  std::vector<std::vector<Eigen::Matrix<double, kNumJoints, 3>>> keypoints;  // x, y, conf
  std::vector<std::vector<Eigen::Vector3d>> est_root_cam, est_root_orient_cam;
  std::vector<std::vector<Eigen::VectorXd>> est_pose_body, est_betas;
  EstimateErrors errors;
  std::vector<std::string> motion_sources, motion_licences;
};

// Receives each rendered crop frame (BGR, CV_8UC3 passed as an opaque pointer to keep OpenCV
// out of this header: a const cv::Mat*) and, when the spec asks for masks, its instance mask
// (a const cv::Mat*, InstanceMask's encoding; null otherwise).
using FrameSink = std::function<void(int frame, const void* bgr_mat, const void* mask_mat)>;

// Mask values (docs/dataset-format.md): 0 where no person or occluder is seen (background,
// ground, glTF backdrop), 1 + p for person p, kMaskOccluderBase + k for occluder k.
inline constexpr int kMaskOccluderBase = 101;

// The instance mask of a rendered frame: the renderer's CV_32S instance ids mapped to the
// mask values above, as CV_8U when `max_value` < 256, CV_16U otherwise. `instance_mat` and
// the returned matrix are passed as cv::Mat* (OpenCV stays out of this header).
void InstanceMask(const void* instance_mat, int max_value, void* mask_mat);

// Generates sequence `index` of the spec with seed `seed`; renders frames only when `sink`
// is set.
Sequence SimulateSequence(const SynthSpec& spec, int index, uint64_t seed, const FrameSink& sink = nullptr);

// Writes gt.npz and obs.npz of a sequence into `dir` (atomically each).
void WriteSequenceArrays(const Sequence& seq, const std::string& dir);

struct SynthOptions {
  std::string out_dir;
  int sequences = -1;              // -1: the spec's count
  int shard_index = 0, shard_count = 1;
  bool override_seed = false;
  uint64_t seed = 0;
  bool quiet = false;
  // Sequences in out_dir made from another spec or seed (meta.json) are an error unless
  // `force`, which deletes and regenerates them.
  bool force = false;
};

struct SequenceReport {
  int index = 0;
  std::string dir;
  bool skipped = false;  // already complete
  double seconds = 0;
  double visible_fraction = 0;
  EstimateErrors errors;
};

// Builds every sequence of this shard into out_dir/seq_NNNN, skipping complete ones: each is
// written under a temporary name and renamed when complete (COMPLETE written last). Complete
// sequences are only kept when their meta.json records the same spec text and seed (any
// seq_NNNN of out_dir, also beyond this run's count); otherwise it throws naming --force.
std::vector<SequenceReport> RunSynth(const SynthSpec& spec, const SynthOptions& options);

}  // namespace glamr::synth

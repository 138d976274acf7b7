// `glamr eval`: a benchmark's sequences scored with the paper's metrics (Table 1: G-MPJPE,
// G-PVE, FID, PA-MPJPE invisible / visible / all, Accel) and the world-grounded protocol
// (W-MPJPE100, WA-MPJPE100, RTE, jitter, foot sliding), for GLAMR results and for baselines
// the tool computes itself from the benchmark's estimates (docs/evaluation.md).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "eval/fid.h"
#include "eval/report_table.h"
#include "eval/sfm.h"
#include "src/body/body_model.h"
#include "src/glamr/observations.h"

namespace glamr::eval {

// One person's world motion, all matrices with T rows.
struct WorldMotion {
  Eigen::MatrixXd root_world;   // T x 3 world pelvis position
  Eigen::MatrixXd root_orient;  // T x 3 world root orientation, axis-angle (base included)
  Eigen::MatrixXd pose_body;    // T x 69
  Eigen::MatrixXd betas;        // T x B per-frame shape
  std::vector<Eigen::MatrixXd> pose_body_samples;  // optional N x (T x 69): best-of-N on invisible frames
};

// A benchmark sequence (docs/dataset-format.md): gt.npz and the visibility of obs.npz.
struct SequenceTruth {
  std::string name;  // folder name, e.g. "seq_0000"
  std::string dir;
  double fps = 30;
  int num_people = 0, num_frames = 0;
  std::vector<WorldMotion> people;
  std::vector<Eigen::MatrixXd> joints_world;  // per person T x 72, gt.npz joints_world
  std::vector<std::vector<bool>> visible;  // P x T, the benchmark's visibility (what "invisible" means)
  Observations obs;                        // the estimates, for the baselines
};

// Reads SEQ_DIR/gt.npz and SEQ_DIR/obs.npz; throws glamr::Error naming the file and field.
SequenceTruth LoadSequenceTruth(const std::string& seq_dir);

// The sequence folders of a benchmark: BENCH_DIR itself when it holds gt.npz, otherwise its
// sub-folders holding gt.npz, sorted by name. Throws when there is none.
std::vector<std::string> BenchmarkSequences(const std::string& bench_dir);

// A result.npz of `glamr run` (docs/pipeline.md) as world motions; throws when it does not
// have P people and T frames.
// With `fps` given, a result whose own 'fps' differs (it was run on other input) is an error.
std::vector<WorldMotion> LoadResultMotion(const std::string& result_npz, int num_people, int num_frames, double fps = NAN);

// The static-camera baselines: per person, the camera-frame estimates infilled over invisible
// frames by linear interpolation (slerp for rotations) or by holding the last visible frame,
// mapped to the world by glamr::LevelStaticCamera of the person seen longest.
std::vector<WorldMotion> StaticCameraBaseline(const BodyModel& body, const Observations& obs, bool last_pose);

// A body-pose infiller for the baselines: T x 69 pose and visibility in, T x 69 out (rows of
// invisible frames are not to be read).
using PoseInfillFn = std::function<Eigen::MatrixXd(const Eigen::MatrixXd& pose_body, const std::vector<bool>& visible)>;

// The linear baseline with the body pose infilled by `pose_infill` instead of slerp (the
// ConvAE baseline), and with per-frame cameras `cam_from_world` (T of them, e.g. SfM's) instead
// of the level static camera when given: root positions of visible frames mapped to the world
// through their frame's camera, then interpolated linearly, orientations slerped, held at the ends.
std::vector<WorldMotion> EstimatesBaseline(const BodyModel& body, const Observations& obs, const PoseInfillFn& pose_infill,
                                           const std::vector<Eigen::Matrix4d>& cam_from_world = {});

// Names of the baselines, as they appear in the tables.
extern const char* const kBaselineLinear;     // "estimates + linear interp. + static camera"
extern const char* const kBaselineLastPose;   // "estimates + last pose + static camera"
extern const char* const kBaselineNoTrajPred; // "GLAMR w/o trajectory predictor"
extern const char* const kBaselineNoEgo;      // "GLAMR w/o opt. ego trajectory" (glamr run --no-ego)
extern const char* const kBaselineConvAe;     // "estimates + ConvAE + static camera"
extern const char* const kBaselineLinearSfm;  // "estimates + linear interp. + SfM cameras"
extern const char* const kBaselineNoTrajPredSfm;  // "GLAMR w/o trajectory predictor (SfM cameras)"

struct BenchEvalOptions {
  double window_s = 10.0;     // G-MPJPE / G-PVE windows
  int min_fid_segment = 8;    // invisible runs shorter than this give no kinetic feature
  int fid_window = 30;        // longer runs are cut into windows of this many frames ...
  int fid_stride = 15;        // ... starting every fid_stride frames (FidSegments)
  // The fixed real-motion reference that normalises FID (world space); null: FID is n/a.
  std::shared_ptr<const FidReference> fid_reference;
  FidOptions fid;
};

// The frame ranges [begin, end) whose kinetic features enter FID: every invisible run of at
// least min_fid_segment frames (the invisible frames only: with the visible frames beside it,
// the jump with which a held pose rejoins the truth would count as motion); a run longer than
// fid_window frames is cut into windows of fid_window frames every fid_stride frames (the last
// one ending at the run's end). More, shorter motions make the covariance of the features
// better estimated on a benchmark of a few sequences.
std::vector<std::pair<int, int>> FidSegments(const std::vector<bool>& visible, const BenchEvalOptions& options);

// Per-frame curves of one (sequence, method), mean over the people in the frame.
struct FrameSeries {
  std::string sequence, method;
  std::vector<double> g_mpjpe_mm, pa_mpjpe_mm;  // T values
};

struct BenchEvaluation {
  // columns: g_mpjpe, g_pve, fid, fid_raw, pa_mpjpe_invisible, pa_mpjpe_visible, pa_mpjpe_all,
  // accel; its notes say which FID reference normalised FID and when it is n/a or shrunk.
  MetricTable table1;
  MetricTable world;   // columns: w_mpjpe100, wa_mpjpe100, rte, jitter, foot_sliding
  std::vector<FrameSeries> series;
  // Per sequence, frames where at least one person is invisible: [begin, end) ranges for plots.
  std::vector<std::pair<std::string, std::vector<std::pair<int, int>>>> invisible_ranges;
  std::vector<std::string> methods;  // in table order
  std::vector<SfmSequenceReport> sfm;  // per sequence, when SfM baselines were asked for (filled by the caller)
};

// Accumulates sequences, then computes the tables: one row per (sequence, method) and an
// "overall" row per method. Overall values are means over all frames of all sequences and
// people (invisible PA-MPJPE over invisible frames; RTE over people); FID pools the kinetic
// features of the FidSegments of the whole benchmark and is only reported overall: ComputeFid
// of each method's segments against the true ones, normalised by options.fid_reference (the
// benchmark's own ground truth never normalises), and in raw units (fid_raw).
class BenchEvaluator {
 public:
  explicit BenchEvaluator(const BodyModel& body, const BenchEvalOptions& options = {});
  ~BenchEvaluator();
  BenchEvaluator(const BenchEvaluator&) = delete;
  BenchEvaluator& operator=(const BenchEvaluator&) = delete;

  // methods: (name, motions of every person). Throws when a method has the wrong number of
  // people or frames, or when the same method name repeats.
  void AddSequence(const SequenceTruth& truth, const std::vector<std::pair<std::string, std::vector<WorldMotion>>>& methods);
  BenchEvaluation Finish() const;

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace glamr::eval

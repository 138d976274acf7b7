// Benchmark of Stage III (the global trajectory predictor, paper Table 4): given the true body
// motion of a window, how well does a method recover the global root trajectory?
//
// Protocol: every clip is cut into consecutive windows of window_s (10 s, 300 frames at 30 fps);
// a trailing remainder shorter than min_window_s is dropped. Each window is predicted on its
// own from its body pose only (starting at xy 0, heading 0), bodies are posed with the true
// body pose and shape and the predicted root, and scored against the truth with G-MPJPE and
// G-PVE (eval/metrics.h: both re-expressed in their own heading frame of the window's first
// frame) and Accel (pelvis-centred joints). Stochastic methods give num_samples samples (best
// of N: the lowest window mean, per metric) and the prior mean. Means are over frames of all
// windows.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "eval/report_table.h"
#include "src/motion/clip.h"

namespace glamr::eval {

struct RootPrediction {
  Eigen::MatrixXd trans;        // T x 3 world pelvis position
  Eigen::MatrixXd root_orient;  // T x 3 axis-angle, base orientation included
};

// A trajectory method: the window (only its pose_body may be used, except by oracle baselines
// that say so) and num_samples, prior_mean, seed -> predictions (num_samples of them, or one
// when prior_mean).
using TrajectoryPredictFn =
    std::function<std::vector<RootPrediction>(const MotionClip& window, int num_samples, bool prior_mean, uint64_t seed)>;

struct TrajEvalMethod {
  std::string name;
  TrajectoryPredictFn predict;
  bool stochastic = true;  // false: one deterministic prediction serves as sample and mean
};

struct TrajEvalOptions {
  double window_s = 10.0;
  double min_window_s = 1.0;
  int num_samples = 5;
  uint64_t seed = 0;     // window k of the evaluation uses seed + k
  bool vertices = true;  // compute G-PVE (skinning every frame; the slow part)
  bool quiet = false;
};

struct TrajEvalRow {
  std::string method;
  double gmpjpe_best = 0, gmpjpe_mean = 0;  // mm: best of N samples, prior mean
  double gpve_best = 0, gpve_mean = 0;      // mm (NaN without vertices)
  double accel_mean = 0;                    // mm/frame^2 of the prior-mean prediction
  double accel_best = 0;                    // mm/frame^2 of the sample with the best G-MPJPE
  double seconds = 0;                       // prediction time of this method, all windows
};

struct TrajEvalReport {
  int windows = 0;
  int frames = 0;
  std::vector<TrajEvalRow> rows;  // one per method, in the given order
};

// Cuts clips into windows (the protocol above). Clips must be at 30 fps (throws otherwise).
std::vector<MotionClip> CutTrajEvalWindows(const std::vector<MotionClip>& clips, const TrajEvalOptions& options = {});

// Scores every method on the windows. Throws when a method returns the wrong number of
// predictions or frames.
TrajEvalReport EvaluateTrajectoryMethods(const std::vector<MotionClip>& windows, const std::vector<TrajEvalMethod>& methods,
                                         const TrajEvalOptions& options = {});

// The constant-velocity baseline (an oracle start): the true root of the first
// `observed_frames` frames gives the mean xy velocity, kept for the whole window; height and
// orientation stay at their true values of frame 0.
TrajectoryPredictFn ConstantVelocityBaseline(int observed_frames = 30);

// The report as a metric table (sequence "overall", one row per method).
MetricTable TrajEvalTable(const TrajEvalReport& report, const std::string& title);

}  // namespace glamr::eval

// `glamr eval infiller`: the Stage II stress test. Test-split clips are cut into windows with
// one seeded occlusion each; the infilled frames of GLAMR's infiller (best of N samples, and
// the prior mean), spherical linear interpolation and last-pose hold are scored side by side
// with PA-MPJPE, Accel and FID on kinetic features of the body pose (FidSpace::kBody: every
// method shares the true root orientation, so it is left out), normalised by a fixed reference.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "eval/fid.h"
#include "eval/report_table.h"
#include "src/motion/clip.h"
#include "src/motion/resample.h"
#include "src/nn/infiller.h"

namespace glamr::eval {

struct InfillerEvalOptions {
  int window_frames = 300;  // frames per evaluated window (non-overlapping, from frame 0)
  int min_gap = 5, max_gap = 200;  // occlusion length, drawn uniformly per window
  // Visible frames kept on each side of the occlusion; a window grows to gap + 2 margin
  // frames when the gap does not fit otherwise (the 300-frame sweep point).
  int margin = 10;
  int num_samples = 5;
  double temperature = 1.0;  // of the samples (nn::InfillOptions::temperature)
  bool bidirectional = true;  // nn::InfillOptions::bidirectional, for the samples and the prior mean
  nn::InfillOptions::Blend blend = nn::InfillOptions::Blend::kBestMatch;  // how the two passes meet
  // A coarse infiller for long gaps (nn::InfillOptions::coarse, coarse_step, coarse_min_gap), for
  // the samples and the prior mean; null: off.
  std::shared_ptr<const nn::Infiller> coarse;
  int coarse_step = 0, coarse_min_gap = 60;  // 0: the step the coarse weights record
  // Motion matching (nn::InfillOptions::match, match_samples): the last match_samples of the
  // samples are library motion; null or 0: off.
  std::shared_ptr<const MotionMatchDatabase> match;
  int match_samples = 0;
  MotionMatchOptions match_options;
  uint64_t seed = 0;
  int max_windows = 0;  // 0: every window of every clip (counts window-occlusion pairs)
  // Each window is scored this many times, each with its own seeded occlusion (1: the
  // protocol's one occlusion a window; more lowers the variance of a small test split).
  int occlusions_per_window = 1;
  double fps = 30.0;
  // More methods scored after the four (e.g. ConvAE): a name and a function from the window's
  // body pose (T x 69; rows of occluded frames hold the truth and must not be read) and its
  // visibility to the infilled pose.
  using InfillFn = std::function<Eigen::MatrixXd(const Eigen::MatrixXd& pose_body, const std::vector<bool>& visible)>;
  std::vector<std::pair<std::string, InfillFn>> extra_methods;
  // The fixed real-motion reference that normalises FID (body space); null: FID is n/a.
  std::shared_ptr<const FidReference> fid_reference;
  FidOptions fid;
};

// Scores of one method over all windows.
struct InfillerMethodScore {
  std::string method;
  double pa_mpjpe_mm = 0;  // mean over the infilled frames of all windows
  double accel_mm = 0;     // mean Accel error at frames whose second difference touches the gap
  double fid = 0;          // FID of kinetic features of the infilled frames, reference-normalised
  double fid_raw = 0;      // the same distance in raw units
  std::string fid_note;    // ComputeFid's note (n/a reason, shrinkage), "" when none
  // Motion that keeps going: the mean local joint speed (pelvis-centred joints of the default
  // body, frame-to-frame steps inside each gap, m/s) of the infilled frames over the truth's,
  // over all gaps and over gaps of at least kLongGap frames (NaN when there is none). For the
  // sampled method, the mean over the samples.
  double speed_ratio = 0, speed_ratio_long = 0;
  // Sample diversity (sampled method only, NaN otherwise): the average pairwise distance
  // between the N samples, mean over infilled frames and joints of ||a - b||, mm; all gaps
  // and gaps of at least kLongGap frames.
  double apd_mm = 0, apd_long_mm = 0;
  // PA-MPJPE of every sample rather than the best one (its mean over the samples; the method's
  // own for the deterministic ones), all gaps and gaps of at least kLongGap frames. For
  // samples drawn like the truth, APD and this error are about equal: the truth is one more
  // draw (docs/infiller.md).
  double sample_pa_mm = 0, sample_pa_long_mm = 0;
  // Foot sliding of the infilled frames, mm a frame: the world joints (true root orientation and
  // translation, infilled body pose) at the foot points the truth holds still (FootSliding);
  // for the sampled method, the mean over the samples.
  double foot_sliding_mm = 0;
};

// Gaps of at least this many frames count as long in speed_ratio_long and apd_long_mm.
inline constexpr int kLongGap = 60;

struct InfillerEvalResult {
  std::vector<InfillerMethodScore> methods;  // GLAMR best-of-N, GLAMR prior mean, slerp, last pose, extra_methods
  int windows = 0;  // window-occlusion pairs scored
  int infilled_frames = 0;
  int clips_used = 0;
  double infill_seconds = 0;  // wall time in Infill (all samples and the prior mean)
};

// Names of the methods, in the order of InfillerEvalResult::methods.
std::vector<std::string> InfillerEvalMethods(int num_samples);

// Runs the protocol on `clips` with the given infiller. Throws when no clip is long enough.
InfillerEvalResult EvaluateInfiller(const nn::Infiller& infiller, const std::vector<MotionClip>& clips,
                                    const InfillerEvalOptions& options);

// The baselines (slerp, last pose) are glamr::SlerpInfill / LastPoseInfill (src/motion/resample.h).

// The table of one result (sequence label `label`), columns PA-MPJPE, Accel, FID, FID raw; the
// reference and the FID notes as table notes.
MetricTable InfillerEvalTable(const std::vector<std::pair<std::string, InfillerEvalResult>>& labelled,
                              const std::string& title, const FidReference* reference = nullptr);

// A PNG plot of PA-MPJPE against gap length, one line per method.
void WriteGapSweepPlot(const std::vector<std::pair<int, InfillerEvalResult>>& sweep, const std::string& path);
// The same for any per-method value (NaN points are left out), with the plot's title.
void WriteGapSweepPlot(const std::vector<std::pair<int, InfillerEvalResult>>& sweep, const std::string& path,
                       const std::function<double(const InfillerMethodScore&)>& value, const std::string& title);

}  // namespace glamr::eval

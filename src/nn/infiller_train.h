// Training of the motion infiller (paper section 3.1): random 50-frame windows of real mocap,
// a random contiguous occlusion after the context frames, loss = squared 6D pose error +
// kl_weight * KL(q(z | X, C) || p(z | C)), Adam, gradient-norm clipping. Resumable from a
// checkpoint; writes a CSV log and a PNG loss plot as it goes.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "src/motion/clip.h"
#include "src/nn/infiller.h"
#include "src/nn/nn_common.h"  // NormalStream

namespace glamr::nn {

struct InfillerTrainOptions {
  InfillerConfig model;
  int batch_size = 64;
  int max_steps = 20000;
  double time_limit_s = 0.0;  // stop after this much training time in total (0: no limit)
  double lr = 1e-3;
  double lr_final = 1e-4;  // cosine decay from lr after the warm-up to this at max_steps (= lr: constant)
  int warmup_steps = 200;  // linear learning-rate warm-up (post-norm Transformers need it)
  double kl_weight = 1e-3;
  // Free bits (Kingma et al. 2016): each latent dimension's KL (mean over the batch) counts
  // as at least this many nats in the loss, so dimensions below the floor cost nothing to use
  // and nothing is gained by collapsing them onto the prior. 0: the plain KL.
  double free_bits = 0.0;
  // Best of many prior samples (Bhattacharyya et al. 2018): every window is also decoded from
  // `prior_samples` samples of the learned prior p(z | C), and the smallest occluded-frame
  // error among them is added with weight prior_sample_weight. The ELBO trains the decoder on
  // posterior z only; this trains the prior and the decoder so that the samples inference
  // draws cover the possible motions instead of landing where the decoder averages. 0: off.
  int prior_samples = 0;
  double prior_sample_weight = 1.0;
  // Terms on those K prior samples (both need prior_samples > 0; 0: off):
  // - speed_weight: every sample must move at the truth's pace in the occluded frames, whatever
  //   path it takes: per window and sample, (log((S + e) / (S* + e)))^2 with S the mean joint
  //   speed (norm of each joint's 6D change between consecutive occluded frames, summed over
  //   the joints) of the sample and S* the truth's, e = 1e-3. A squared error alone rewards
  //   the slow average of the possible motions; this term does not care which motion is taken.
  // - diversity_weight (needs K >= 2): the samples must differ (Yuan & Kitani, DLow, ECCV
  //   2020): mean over pairs of exp(-D / diversity_scale), D the pair's squared 6D distance
  //   summed over the pose, mean over the occluded frames. Best of K alone pulls all samples
  //   towards the conditional mean (models/infiller.md); this term keeps them apart.
  double speed_weight = 0.0;
  double diversity_weight = 0.0;
  double diversity_scale = 1.0;
  // With model.prior_modes M > 1, prior sample k comes from mode k mod M (k < K), so the best-of-K
  // and diversity terms place the modes at different motions; the ELBO's KL(q || p) is mode 0's.
  // mode_kl_weight: each other mode's KL to mode 0 (gradient stopped at mode 0), mean over the
  // modes, so that the modes stay where mode 0 puts its mass.
  double mode_kl_weight = 0.0;
  // Growing a one-mode init_from to M modes: modes 1.. start as its prior tokens plus Gaussian
  // noise of this many times the tokens' mean magnitude.
  double mode_init_noise = 1.0;
  // Train only the prior (its tokens, layers and output maps); the context encoder, the
  // posterior and the decoder stay as init_from left them, so that sampling terms cannot pull
  // the decoder towards the average motion (models/infiller.md: best of K did).
  bool train_only_prior = false;
  // Which validation number selects the weights written to `out`: the validation loss (the
  // default), or, with select_best_of_prior_samples (needs prior_samples > 0), the occluded
  // frames' error of the best of the prior samples, what best-of-N PA-MPJPE scores: with the
  // pace and diversity terms in the loss, the loss can rise while the samples get closer.
  // Changing it on resume starts the selection over.
  bool select_best_of_prior_samples = false;
  double grad_clip = 5.0;
  int min_occlusion = 10, max_occlusion = 40;  // occlusion length, frames
  // Probability that the occlusion may also cover the context frames, so the first window of
  // a sequence that starts occluded is in the training distribution.
  double start_occlusion_prob = 0.1;
  // Probability that the occlusion runs from a random frame after the context to the window's
  // end (no look-ahead). Inside a long gap every window of the sliding inference is like this,
  // while the length-limited occlusions above leave visible look-ahead frames almost always.
  // Off by default: 0.25 for 5222 more steps made long gaps worse (models/infiller.md).
  double extrapolate_prob = 0.0;
  // Probability that a training window takes the visibility pattern of a window of the sliding
  // inference (InferenceWindowPatterns) instead of the occlusion above: inside a gap longer than
  // the window, inference mostly sees windows occluded from the context to the end, which the
  // U[min, max] occlusions almost never give.
  double inference_mask_prob = 0.0;
  int inference_gap_min = 5, inference_gap_max = 200;  // gap lengths of those patterns, frames
  // Probability that a window whose context the inference would have filled itself (a
  // continuation inside a gap) gets that context from the network: the window one stride
  // earlier is infilled first (no gradient, a prior sample) and its output replaces the
  // occluded context frames, so training sees its own output where inference does.
  double rollout_prob = 0.0;
  // Probability of time-warping a window: the clip is resampled at a rate drawn uniformly from
  // [1 / time_warp_max, time_warp_max] (linear interpolation of the 6D features).
  double time_warp_prob = 0.0;
  double time_warp_max = 1.25;
  // Source frames per window frame, in [1, 8]: 4 trains a coarse infiller that sees a 50-frame
  // window as 197 frames of the clip at 7.5 fps (InfillOptions::coarse, for long gaps).
  double frame_step = 1.0;
  // Probability of playing a window backwards (the two-pass inference feeds the network the
  // time-reversed sequence, InfillOptions::bidirectional).
  double reverse_prob = 0.0;
  std::string init_from;  // start from these weights (same sizes) instead of random ones
  bool mirror = true;  // left-right mirroring augmentation
  uint64_t seed = 1;
  int threads = 1;
  int log_every = 25;         // train-loss rows in the CSV
  int val_every = 250;        // validation (and checkpoint) interval, steps
  int val_windows = 256;      // fixed, seeded validation windows
  std::string out;            // final weights (the best validation checkpoint)
  std::string work_dir;       // checkpoint.pt, log.csv, loss.png; default: out + ".train"
  bool resume = true;         // continue from work_dir/checkpoint.pt when it exists
  std::string sources_note;   // free text stored in the weights' metadata (data sources, licences)
};

struct InfillerTrainReport {
  int steps = 0;
  double train_seconds = 0.0;
  double last_train_loss = 0.0;
  double best_val_loss = 0.0;  // of the selection criterion (the loss, or the best prior sample's error)
  int best_step = 0;
  int train_windows_available = 0;  // distinct window starts in the training clips
  std::string log_csv, plot_png, checkpoint;
};

// One training occlusion (first frame, length) inside a window of o.model.window() frames,
// drawn from the distribution the options describe.
std::pair<int, int> SampleOcclusion(const InfillerTrainOptions& o, NormalStream& rng);

// One window of the sliding inference (src/nn/infiller.h: windows of config.window() frames
// sliding by config.infill) as the network sees it: which frames are known (visible, or
// infilled by an earlier window), and which of the known context frames the inference filled
// itself (gap frames written by the window one stride earlier, whose pattern is `prev`).
struct InferenceWindowPattern {
  std::vector<bool> known;          // window() flags
  std::vector<bool> filled;         // window() flags, true only at context frames inside the gap
  std::vector<bool> prev_known;     // the earlier window's `known` (empty when nothing is filled)
  bool any_filled() const { return !prev_known.empty(); }
};

// The windows the sliding inference runs on 300-frame sequences with one gap of
// U[gap_min, gap_max] frames (at least 10 visible frames on each side, as in `glamr eval
// infiller`), `count` sequences, seeded. Frames past a sequence's end are unknown.
std::vector<InferenceWindowPattern> InferenceWindowPatterns(const InfillerConfig& config, int gap_min, int gap_max, int count,
                                                            uint64_t seed);

// Trains on `train`, selects by the validation loss on `val` (a fixed seeded set of windows),
// writes options.out. Clips shorter than one window are skipped; throws when none is left.
// `log` receives one line per validation.
InfillerTrainReport TrainInfiller(const std::vector<MotionClip>& train, const std::vector<MotionClip>& val,
                                  const InfillerTrainOptions& options,
                                  const std::function<void(const std::string&)>& log = {});


// How much the decoder uses z, measured on `windows` seeded windows of `clips` (the windows
// and occlusions the options describe; inference_mask_prob > 0 for the sliding inference's
// patterns): the occluded-frame error, joint speed and sample diversity when decoding with the
// posterior mean (q(z | X, C) sees the truth), posterior samples, the prior mean, prior
// samples and the posterior mean of another window. When the posterior mean's error is close
// to the prior mean's, z carries little; when it is far lower and the prior samples are not,
// the prior is the problem.
struct LatentDiagnosisRow {
  std::string z;                 // which latent
  double occluded_rec = 0;       // squared 6D error, summed over the pose, mean over occluded frames
  double occluded_angle_deg = 0; // mean joint rotation error of occluded frames, degrees
  double best_occluded_rec = 0;  // per window the best of the samples, weighted by its occluded frames (= occluded_rec for one z)
  double speed_ratio = 0;        // mean joint angular speed inside the gap / the truth's
  double diversity_deg = 0;      // mean pairwise joint angle between samples on occluded frames (0 for one z)
};
struct LatentDiagnosis {
  int windows = 0, samples = 0;
  double kl = 0;                 // KL(q || p), nats, mean over windows
  int active_dims = 0;           // dimensions with KL above 0.05 nats
  double prior_sigma = 0, posterior_sigma = 0;  // mean standard deviations over windows and dimensions
  double posterior_offset = 0;   // RMS over windows and dims of (mu_q - mu_p) / sigma_p
  std::vector<LatentDiagnosisRow> rows;
};
LatentDiagnosis DiagnoseInfillerLatent(const Infiller& model, const std::vector<MotionClip>& clips,
                                       const InfillerTrainOptions& options, int windows, int samples);
std::string LatentDiagnosisText(const LatentDiagnosis& d);

// The learning rate of step `step` (0-based): linear warm-up, then cosine decay to lr_final.
double InfillerLearningRate(const InfillerTrainOptions& o, int step);

}  // namespace glamr::nn

// Training of the trajectory predictor (src/nn/trajpred.h): random 100-frame windows of
// training clips, each re-expressed to start at xy = 0 with heading 0; the CVAE loss of the
// paper's Eq. (8) plus the heading-change term:
//
//   L = mean_t |tau_t - tau'_t|^2 + mean_t angle(gamma_t, gamma'_t)^2 + w_kl KL(q || p)
//       + w_dphi mean_t dphi_t^2
//
// where tau', gamma' are the predicted egocentric trajectory integrated to global translation
// and orientation (EgoToGlobal, differentiable) and dphi the predicted heading changes (the
// no-ego variant has no dphi term). Checkpoints hold weights, optimiser state, iteration and
// the log, so a stopped run resumes where it stopped; the same seed and thread count give the
// same weights.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "src/motion/clip.h"
#include "src/nn/trajpred.h"

namespace glamr::nn {

struct TrajTrainOptions {
  TrajPredConfig config;
  std::string out;          // final model; the checkpoint is out + ".ckpt", log out + ".csv", plot out + ".png"
  int iterations = 3000;
  int batch = 32;
  int seq_len = 100;        // frames per training window
  double lr = 1e-3;         // Adam; cosine decay to lr_final over the run
  double lr_final = 1e-4;
  double kl_weight = 1e-3;
  double dphi_weight = 0.1;
  // > 0: the loss also decodes the prior mean (what `glamr run` uses) and adds this weight times
  // its translation + rotation error, so that the prior mean is trained as a point prediction
  // instead of being whatever the decoder makes of the prior's centre. 0: the paper's loss.
  double prior_recon_weight = 0;
  // With prior_recon_weight: the prior mean's steps are integrated along the true heading (the
  // target's), as `glamr run` integrates Stage III's steps along the heading of the estimates,
  // so that term scores only what the pipeline keeps of Stage III (steps, height, tilt).
  bool prior_recon_true_heading = false;
  double grad_clip = 5.0;   // global gradient norm
  int threads = 1;          // torch intra-op threads
  uint64_t seed = 1;
  int log_every = 25;
  int val_every = 250;
  int checkpoint_every = 250;
  bool mirror = true;       // also train on the left-right mirror of every clip (src/motion/mirror.h)
  // Time-warp augmentation: every training clip (and mirror) is also played at each of these
  // rates (TimeWarpClip: 1.25 is a quarter faster, its steps a quarter longer), so that the
  // network reads the pace from how fast the body moves rather than from which motion it is.
  // Each rate in [0.25, 4]; empty: none.
  std::vector<double> time_warps;
  bool resume = false;      // continue from out + ".ckpt" when it exists
  double max_minutes = 0;   // > 0: checkpoint and stop after this much wall time (resume later)
  std::string data_description;  // free text stored in the model's metadata (sources, licences)
  bool quiet = false;

  // Training on what the pipeline feeds Stage III (docs/trajectory-predictor.md): with an
  // infiller checkpoint, every training clip (and mirror) also gets `occlusion_variants`
  // seeded occlusion masks (RandomOcclusionMask), its body pose infilled by that model (prior
  // mean, as `glamr run` does) and the network input taken from the infilled pose; a window
  // uses the clean clip with probability clean_fraction, else one infilled variant. Validation
  // then uses one infilled variant of every validation clip. Needs config.visibility_input.
  std::string infiller;
  // The infilled variants take a seeded prior sample of the infiller instead of its prior mean
  // (what `glamr run` does with `infill_sample: true`).
  bool infill_sample = false;
  int occlusion_variants = 2;
  double clean_fraction = 0.25;
  int gap_min = 5, gap_max = 200;          // occluded stretches, frames (the benchmarks' range)
  int visible_min = 15, visible_max = 150;  // visible stretches between them
  // Start from these weights (a trajectory predictor of the same sizes; a model without the
  // visibility input is widened with a zero weight column, so it starts as it was). Ignored
  // when resuming from a checkpoint.
  std::string init_from;
};

// The clip played `rate` times as fast (linear resampling at 30 fps: about num_frames / rate
// frames, the same path covered in less time). Throws unless rate is in [0.25, 4].
MotionClip TimeWarpClip(const MotionClip& clip, double rate);

// A per-frame visibility mask (true = seen) of T frames alternating visible stretches of
// [visible_min, visible_max] frames and occluded ones of [gap_min, gap_max], starting
// occluded with probability 0.25; at least one frame is visible. Deterministic in seed.
std::vector<bool> RandomOcclusionMask(int T, int gap_min, int gap_max, int visible_min, int visible_max, uint64_t seed);

struct TrajTrainResult {
  int iterations_done = 0;   // total, including iterations before a resume
  bool finished = false;     // false when stopped by max_minutes
  double train_loss = 0;     // mean over the last log interval
  double val_loss = 0;       // last validation (NaN when there is no validation set)
  double val_trans_m = 0;    // last validation: prior-mean root position error, metres
  double seconds = 0;        // wall time of all runs together
};

// Trains on `train` (clips at 30 fps, at least seq_len frames each are used; shorter ones are
// skipped) and validates on `val` (may be empty). Throws when no training clip is long enough,
// or when a resumed checkpoint belongs to another configuration.
TrajTrainResult TrainTrajPredictor(const std::vector<MotionClip>& train, const std::vector<MotionClip>& val,
                                   const TrajTrainOptions& options);

}  // namespace glamr::nn

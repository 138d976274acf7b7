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
  double grad_clip = 5.0;   // global gradient norm
  int threads = 1;          // torch intra-op threads
  uint64_t seed = 1;
  int log_every = 25;
  int val_every = 250;
  int checkpoint_every = 250;
  bool mirror = true;       // also train on the left-right mirror of every clip (src/motion/mirror.h)
  bool resume = false;      // continue from out + ".ckpt" when it exists
  double max_minutes = 0;   // > 0: checkpoint and stop after this much wall time (resume later)
  std::string data_description;  // free text stored in the model's metadata (sources, licences)
  bool quiet = false;
};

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

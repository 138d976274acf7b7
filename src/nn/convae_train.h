// Training of ConvAE (convae.h) on the infiller's data and occlusions (infiller_batches.h):
// loss = squared 6D pose error over the whole window (mean over frames and windows, summed
// over the pose), Adam with a linear warm-up and a cosine decay, gradient-norm clipping.
// Validation on fixed seeded windows selects the weights; resumable from a checkpoint; writes
// a CSV log as it goes.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "src/motion/clip.h"
#include "src/nn/convae.h"
#include "src/nn/infiller_train.h"

namespace glamr::nn {

struct ConvAeTrainOptions {
  ConvAeConfig model;
  // The data pipeline's settings: occlusion lengths and probabilities, mirroring (the
  // infiller's defaults). Its model window is set from `model` before use.
  InfillerTrainOptions data;
  int batch_size = 32;
  int max_steps = 20000;
  double time_limit_s = 0.0;  // stop after this much training time in total (0: no limit)
  double lr = 1e-3;
  double lr_final = 1e-4;  // cosine decay from lr after the warm-up to this at max_steps
  int warmup_steps = 100;
  double grad_clip = 5.0;
  uint64_t seed = 1;
  int threads = 1;
  int log_every = 25;
  int val_every = 250;
  int val_windows = 256;
  std::string out;       // final weights (the best validation checkpoint)
  std::string work_dir;  // checkpoint.pt and log.csv; default: out + ".train"
  bool resume = true;
  std::string sources_note;
};

struct ConvAeTrainReport {
  int steps = 0;
  double train_seconds = 0.0;
  double last_train_loss = 0.0;
  double best_val_loss = 0.0;
  double best_val_occluded = 0.0;  // the best checkpoint's loss on the occluded frames alone
  int best_step = 0;
  std::string log_csv, checkpoint;
};

// Trains on `train`, selects by the validation loss on `val` (training windows when empty),
// writes options.out. Throws when no clip has a full window. `log` gets a line per validation.
ConvAeTrainReport TrainConvAe(const std::vector<MotionClip>& train, const std::vector<MotionClip>& val,
                              const ConvAeTrainOptions& options, const std::function<void(const std::string&)>& log = {});

}  // namespace glamr::nn

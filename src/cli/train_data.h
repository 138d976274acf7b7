// Training data shared by `glamr train infiller` and `glamr train trajpred`: the train and val
// splits of a motion library, or N procedural clips (for smoke tests), and a description of
// them (clips and minutes per licence and skeleton) for the weights' metadata.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "src/motion/clip.h"

namespace glamr::cli {

struct TrainingData {
  std::vector<MotionClip> train, val;
  // "WHERE: N training clips, M min; [licence skeleton: clips, min] ..."
  std::string description;
};

// Exactly one of motions (a library folder) and procedural (> 0) must be given; `who` names
// the command in errors. Procedural data: N training clips and max(1, N / 10) validation
// clips of 20 s, mixed gaits, seeds 0, 1, ...
TrainingData LoadTrainingData(const std::string& motions, int procedural, const std::string& who);

// The options `glamr train infiller` and `glamr train convae` share: where the data comes
// from, the output, the schedule, validation, logging and resuming. `a` holds motions,
// procedural, out, time_limit_min, no_resume and no_mirror; `o` (the trainer's options)
// max_steps, batch_size, lr, warmup_steps, grad_clip, threads, val_every, val_windows and
// log_every. What differs between the trainers is added by each command.
template <class Args, class Options> void AddSharedTrainOptions(CLI::App* c, Args& a, Options& o) {
  c->add_option("--motions", a.motions, "Motion library folder (index.json; train and val splits)");
  c->add_option("--procedural", a.procedural, "Train on N procedural clips instead (for smoke tests)");
  c->add_option("--out", a.out, "Weights to write (the best validation checkpoint)")->capture_default_str();
  c->add_option("--steps", o.max_steps, "Training steps")->capture_default_str();
  c->add_option("--time-limit-min", a.time_limit_min, "Stop after this many minutes of training in total (0: none)");
  c->add_option("--batch", o.batch_size, "Windows per step")->capture_default_str();
  c->add_option("--lr", o.lr, "Adam learning rate (peak, after the warm-up)")->capture_default_str();
  c->add_option("--warmup", o.warmup_steps, "Linear learning-rate warm-up steps")->capture_default_str();
  c->add_option("--grad-clip", o.grad_clip, "Gradient-norm clipping")->capture_default_str();
  c->add_option("--threads", o.threads, "Torch threads")->capture_default_str();
  c->add_option("--val-every", o.val_every, "Validation and checkpoint interval, steps")->capture_default_str();
  c->add_option("--val-windows", o.val_windows, "Validation windows (fixed, seeded)")->capture_default_str();
  c->add_option("--log-every", o.log_every, "Training-loss rows in log.csv, steps")->capture_default_str();
  c->add_flag("--no-resume", a.no_resume, "Start afresh even when a checkpoint exists");
  c->add_flag("--no-mirror", a.no_mirror, "No left-right mirroring augmentation");
}

}  // namespace glamr::cli

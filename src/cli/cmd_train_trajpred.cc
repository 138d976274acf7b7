// `glamr train trajpred`: trains the Stage III trajectory predictor (or its no-ego variant) on a
// motion library's train split, validating on its val split.
#include <cstdio>
#include <memory>

#include "src/cli/cli_groups.h"
#include "src/cli/registry.h"
#include "src/cli/train_data.h"
#include "src/core/error.h"
#include "src/motion/clip.h"
#include "src/nn/trajpred_train.h"

namespace glamr::cli {
namespace {

struct TrainTrajArgs {
  std::string motions, out = "models/trajpred.pt";
  int procedural = 0;
  bool no_ego = false, no_mirror = false;
  nn::TrajTrainOptions o;
};

int Run(TrainTrajArgs& a) {
  TrainingData data = LoadTrainingData(a.motions, a.procedural, "train trajpred");
  std::vector<MotionClip>& train = data.train;
  std::vector<MotionClip>& val = data.val;
  a.o.out = a.out;
  a.o.config.ego = !a.no_ego;
  a.o.mirror = !a.no_mirror;
  a.o.data_description = data.description;
  std::fprintf(stderr, "%s\n", a.o.data_description.c_str());
  const nn::TrajTrainResult r = nn::TrainTrajPredictor(train, val, a.o);
  std::printf("%s %s: %d iterations, train loss %.4f, val loss %.4f, val prior-mean root error %.3f m, %.0f s\n",
              r.finished ? "trained" : "stopped (resume with --resume)", a.out.c_str(), r.iterations_done, r.train_loss,
              r.val_loss, r.val_trans_m, r.seconds);
  return 0;
}

}  // namespace

void RegisterTrainTrajpredCommands(CLI::App& app);
const CommandRegistrar kRegisterTrainTrajpred(61, RegisterTrainTrajpredCommands);

void RegisterTrainTrajpredCommands(CLI::App& app) {
  CLI::App* train = GetOrAddGroup(app, "train", "Train the networks of the pipeline");
  auto a = std::make_shared<TrainTrajArgs>();
  CLI::App* c = train->add_subcommand("trajpred", "Train the Stage III global trajectory predictor (bidirectional-LSTM CVAE)");
  c->add_option("--motions", a->motions, "Motion library folder (index.json; train and val splits)");
  c->add_option("--procedural", a->procedural, "Train on N procedural clips instead (for smoke tests)");
  c->add_option("--out", a->out, "Model file; the checkpoint, CSV log and PNG plot go beside it (.ckpt/.csv/.png)")->capture_default_str();
  c->add_flag("--no-ego", a->no_ego, "Train the 'no ego' variant (direct global output, paper Table 4)");
  c->add_flag("--resume", a->o.resume, "Continue from OUT.ckpt when it exists");
  c->add_flag("--no-mirror", a->no_mirror, "No left-right mirroring augmentation");
  c->add_option("--time-warps", a->o.time_warps,
                "Also train on every clip played at these rates (comma-separated, each in [0.25, 4], e.g. 0.8,1.25)")
      ->delimiter(',')
      ->check(CLI::Range(0.25, 4.0));
  c->add_flag("--visibility-input", a->o.config.visibility_input,
              "Give the network the per-frame visibility of the body pose as a 70th input (needed by --infiller)");
  c->add_flag("--infill-sample", a->o.infill_sample,
              "The infilled variants take a seeded prior sample of the infiller, not its prior mean (as glamr run with "
              "infill_sample: true)");
  c->add_option("--infiller", a->o.infiller,
                "Also train on infilled input: seeded occlusions of every clip filled by this Stage II model (prior mean), as "
                "glamr run feeds Stage III");
  c->add_option("--occlusion-variants", a->o.occlusion_variants, "Infilled variants (occlusion masks) per clip")->capture_default_str();
  c->add_option("--clean-fraction", a->o.clean_fraction, "Share of training windows that take the clean clip")->capture_default_str();
  c->add_option("--gap-min", a->o.gap_min, "Shortest occlusion of the masks, frames")->capture_default_str();
  c->add_option("--gap-max", a->o.gap_max, "Longest occlusion of the masks, frames")->capture_default_str();
  c->add_option("--init-from", a->o.init_from,
                "Start from this trajectory predictor's weights (same sizes; widened with a zero column for the visibility input)");
  c->add_option("--iterations", a->o.iterations, "Training iterations")->capture_default_str();
  c->add_option("--batch", a->o.batch, "Windows per iteration")->capture_default_str();
  c->add_option("--seq-len", a->o.seq_len, "Frames per training window")->capture_default_str();
  c->add_option("--lr", a->o.lr, "Adam learning rate (cosine decay to --lr-final)")->capture_default_str();
  c->add_option("--lr-final", a->o.lr_final, "Learning rate at the last iteration")->capture_default_str();
  c->add_option("--kl-weight", a->o.kl_weight, "Weight of KL(q || p)")->capture_default_str();
  c->add_option("--dphi-weight", a->o.dphi_weight, "Weight of the mean squared heading change")->capture_default_str();
  c->add_option("--prior-recon-weight", a->o.prior_recon_weight,
                "Also train the prior mean's decoding as a point prediction, with this weight (0: the paper's loss)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  c->add_flag("--prior-recon-true-heading", a->o.prior_recon_true_heading,
              "With --prior-recon-weight: integrate the prior mean's steps along the true heading, as glamr run does along the "
              "estimates' heading");
  c->add_option("--threads", a->o.threads, "LibTorch threads")->capture_default_str();
  c->add_option("--seed", a->o.seed, "Seed of initialisation, windows and noise")->capture_default_str();
  c->add_option("--checkpoint-every", a->o.checkpoint_every, "Iterations between checkpoints")->capture_default_str();
  c->add_option("--val-every", a->o.val_every, "Iterations between validations")->capture_default_str();
  c->add_option("--log-every", a->o.log_every, "Iterations between log rows")->capture_default_str();
  c->add_option("--max-minutes", a->o.max_minutes, "Checkpoint and stop after this many minutes (0: no limit)")->capture_default_str();
  c->add_option("--lstm-hidden", a->o.config.lstm_hidden, "LSTM units per direction")->capture_default_str();
  c->add_option("--latent", a->o.config.latent, "Latent size")->capture_default_str();
  c->add_flag("--quiet", a->o.quiet, "No progress lines");
  c->callback([a] {
    if (Run(*a) != 0) throw CLI::RuntimeError(1);
  });
}

}  // namespace glamr::cli

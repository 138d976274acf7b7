// `glamr train infiller`: trains the Stage II motion infiller on a motion library's train
// split, selecting weights by the loss on its val split.
#include <cstdio>
#include <memory>

#include "src/cli/cli_groups.h"
#include "src/cli/options.h"
#include "src/cli/registry.h"
#include "src/cli/train_data.h"
#include "src/core/error.h"
#include "src/nn/infiller_train.h"

namespace glamr::cli {
namespace {

struct TrainInfillerArgs {
  std::string motions, out = "models/infiller.pt";
  int procedural = 0;
  double time_limit_min = 0;
  bool no_resume = false, no_mirror = false;
  nn::InfillerTrainOptions o;
};

int Run(TrainInfillerArgs& a) {
  TrainingData data = LoadTrainingData(a.motions, a.procedural, "train infiller");
  std::vector<MotionClip>& train = data.train;
  std::vector<MotionClip>& val = data.val;
  a.o.out = a.out;
  a.o.resume = !a.no_resume;
  a.o.mirror = !a.no_mirror;
  a.o.time_limit_s = 60.0 * a.time_limit_min;
  a.o.sources_note = data.description;
  std::fprintf(stderr, "%s\n", a.o.sources_note.c_str());
  const nn::InfillerTrainReport r =
      nn::TrainInfiller(train, val, a.o, [](const std::string& s) { std::fprintf(stderr, "%s\n", s.c_str()); });
  std::printf("trained %s: %d steps in %.0f s, best %s %.4f at step %d (log %s, plot %s)\n", a.out.c_str(), r.steps,
              r.train_seconds, a.o.select_best_of_prior_samples ? "best-of-prior-samples error" : "val loss", r.best_val_loss,
              r.best_step, r.log_csv.c_str(), r.plot_png.c_str());
  return 0;
}

}  // namespace

void RegisterTrainInfillerCommands(CLI::App& app);
const CommandRegistrar kRegisterTrainInfiller(60, RegisterTrainInfillerCommands);

void RegisterTrainInfillerCommands(CLI::App& app) {
  CLI::App* train = GetOrAddGroup(app, "train", "Train the networks of the pipeline");
  auto a = std::make_shared<TrainInfillerArgs>();
  CLI::App* c = train->add_subcommand("infiller", "Train the Stage II motion infiller (Transformer CVAE)");
  nn::InfillerTrainOptions& o = a->o;
  nn::InfillerConfig& m = o.model;
  AddSharedTrainOptions(c, *a, o);
  c->add_option("--work-dir", o.work_dir, "Checkpoint, log.csv and loss.png (default: OUT.train)");
  c->add_option("--lr-final", o.lr_final, "Learning rate at the last step (cosine decay; = --lr for a constant rate)")
      ->capture_default_str();
  c->add_option("--kl-weight", o.kl_weight, "Weight of KL(q || p)")->capture_default_str();
  c->add_option("--free-bits", o.free_bits,
                "KL floor per latent dimension, nats (free bits): dimensions below it cost nothing (0: off)")
      ->capture_default_str()->check(Between(0.0, 10.0));
  c->add_option("--prior-samples", o.prior_samples,
                "Also decode K prior samples per window and add the smallest occluded-frame error (best of many; 0: off)")
      ->capture_default_str()->check(Between(0, 64));
  c->add_option("--prior-sample-weight", o.prior_sample_weight, "Weight of that best-of-K prior-sample term")
      ->capture_default_str()->check(NonNegativeValue());
  c->add_option("--speed-weight", o.speed_weight,
                "Weight of the prior samples' pace term: squared log ratio of their joint speed in occluded frames "
                "to the truth's (needs --prior-samples; 0: off)")
      ->capture_default_str()->check(NonNegativeValue());
  c->add_option("--diversity-weight", o.diversity_weight,
                "Weight of the prior samples' diversity term, mean over pairs of exp(-distance / --diversity-scale) "
                "(DLow; needs --prior-samples >= 2; 0: off)")
      ->capture_default_str()->check(NonNegativeValue());
  c->add_option("--diversity-scale", o.diversity_scale,
                "Distance scale of the diversity term: squared 6D distance summed over the pose")
      ->capture_default_str()->check(CLI::PositiveNumber);
  c->add_option("--prior-modes", m.prior_modes,
                 "Modes of the learned prior (sample i from mode i mod M); more than 1 needs --prior-samples >= M")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  c->add_option("--mode-kl-weight", o.mode_kl_weight, "Weight of the other prior modes' KL to mode 0")->capture_default_str();
  c->add_option("--mode-init-noise", o.mode_init_noise,
                "Growing a one-mode --init-from: noise on the new modes' tokens, times their mean magnitude")
      ->capture_default_str();
  c->add_flag("--train-only-prior", o.train_only_prior,
              "Train only the prior; the encoder, posterior and decoder stay as --init-from left them");
  c->add_flag("--select-best-of-prior-samples", o.select_best_of_prior_samples,
              "Keep the weights whose best prior sample is closest on validation (needs --prior-samples), not the lowest loss");
  c->add_option("--min-occlusion", o.min_occlusion, "Shortest training occlusion, frames")->capture_default_str();
  c->add_option("--max-occlusion", o.max_occlusion, "Longest training occlusion, frames")->capture_default_str();
  c->add_option("--start-occlusion-prob", o.start_occlusion_prob,
                "Probability that an occlusion may cover the context frames too")->capture_default_str();
  c->add_option("--extrapolate-prob", o.extrapolate_prob,
                "Probability that an occlusion runs to the window's end (no look-ahead), as inside long gaps")
      ->capture_default_str()->check(FractionValidator());
  c->add_option("--inference-mask-prob", o.inference_mask_prob,
                "Probability that a window takes the visibility pattern of a sliding-inference window (gaps of "
                "--inference-gap-min..max frames in 300-frame sequences) instead of the occlusion above")
      ->capture_default_str()->check(FractionValidator());
  c->add_option("--inference-gap-min", o.inference_gap_min, "Shortest gap of those patterns, frames")->capture_default_str()
      ->check(AtLeast(1));
  c->add_option("--inference-gap-max", o.inference_gap_max, "Longest gap of those patterns, frames")->capture_default_str()
      ->check(AtLeast(1));
  c->add_option("--rollout-prob", o.rollout_prob,
                "Probability that a continuation window's self-filled context comes from the network's own output one window "
                "earlier (as at inference) instead of the truth")
      ->capture_default_str()->check(FractionValidator());
  c->add_option("--time-warp-prob", o.time_warp_prob, "Probability of resampling a window at a random speed")
      ->capture_default_str()->check(FractionValidator());
  c->add_option("--time-warp-max", o.time_warp_max, "Largest speed factor of the time warp (rates in [1/max, max])")
      ->capture_default_str()->check(Between(1.0, 4.0));
  c->add_option("--frame-step", o.frame_step,
                "Source frames per window frame (4: a coarse infiller for long gaps, the clips at 7.5 fps)")
      ->capture_default_str()->check(Between(1.0, 8.0));
  c->add_option("--reverse-prob", o.reverse_prob, "Probability of playing a window backwards (the two-pass inference does)")
      ->capture_default_str()->check(FractionValidator());
  c->add_option("--init-from", o.init_from, "Start from these infiller weights (same sizes) instead of random ones");
  c->add_option("--seed", o.seed, "Seed of initialisation, data sampling and dropout")->capture_default_str();
  c->add_option("--d-model", m.d_model, "Transformer width")->capture_default_str();
  c->add_option("--heads", m.heads, "Attention heads")->capture_default_str();
  c->add_option("--feedforward", m.feedforward, "Feed-forward width")->capture_default_str();
  c->add_option("--latent", m.latent, "Latent size")->capture_default_str();
  c->add_option("--dropout", m.dropout, "Dropout")->capture_default_str();
  c->add_option("--encoder-layers", m.encoder_layers, "Context-encoder layers")->capture_default_str();
  c->add_option("--decoder-layers", m.decoder_layers, "Decoder layers")->capture_default_str();
  c->callback([a]() { Run(*a); });
}

}  // namespace glamr::cli

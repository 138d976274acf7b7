// `glamr train convae`: trains the ConvAE motion infiller (Kaufmann et al. 2020, the paper's
// ConvAE baseline) on a motion library's train split with the infiller's data and occlusions,
// selecting weights by the loss on its val split (models/convae.md).
#include <cstdio>
#include <memory>

#include "src/cli/cli_groups.h"
#include "src/cli/registry.h"
#include "src/cli/train_data.h"
#include "src/nn/convae_train.h"

namespace glamr::cli {
namespace {

struct TrainConvAeArgs {
  std::string motions, out = "models/convae.pt";
  int procedural = 0;
  double time_limit_min = 0;
  bool no_resume = false, no_mirror = false;
  nn::ConvAeTrainOptions o;
};

void Run(TrainConvAeArgs& a) {
  const TrainingData data = LoadTrainingData(a.motions, a.procedural, "train convae");
  a.o.out = a.out;
  a.o.resume = !a.no_resume;
  a.o.data.mirror = !a.no_mirror;
  a.o.time_limit_s = 60.0 * a.time_limit_min;
  a.o.sources_note = data.description;
  std::fprintf(stderr, "%s\n", a.o.sources_note.c_str());
  const nn::ConvAeTrainReport r =
      nn::TrainConvAe(data.train, data.val, a.o, [](const std::string& s) { std::fprintf(stderr, "%s\n", s.c_str()); });
  std::printf("trained %s: %d steps in %.0f s, best val loss %.4f (occluded frames %.4f) at step %d (log %s)\n", a.out.c_str(),
              r.steps, r.train_seconds, r.best_val_loss, r.best_val_occluded, r.best_step, r.log_csv.c_str());
}

}  // namespace

void RegisterTrainConvAeCommands(CLI::App& app);
const CommandRegistrar kRegisterTrainConvAe(61, RegisterTrainConvAeCommands);

void RegisterTrainConvAeCommands(CLI::App& app) {
  CLI::App* train = GetOrAddGroup(app, "train", "Train the networks of the pipeline");
  auto a = std::make_shared<TrainConvAeArgs>();
  CLI::App* c = train->add_subcommand("convae", "Train the ConvAE motion infiller (Kaufmann et al. 2020), a baseline");
  nn::ConvAeTrainOptions& o = a->o;
  AddSharedTrainOptions(c, *a, o);
  c->add_option("--work-dir", o.work_dir, "Checkpoint and log.csv (default: OUT.train)");
  c->add_option("--lr-final", o.lr_final, "Learning rate at the last step (cosine decay)")->capture_default_str();
  c->add_option("--min-occlusion", o.data.min_occlusion, "Shortest training occlusion, frames")->capture_default_str();
  c->add_option("--max-occlusion", o.data.max_occlusion, "Longest training occlusion, frames")->capture_default_str();
  c->add_option("--seed", o.seed, "Seed of initialisation and data sampling")->capture_default_str();
  c->add_option("--channels", o.model.channels, "Width of the hidden convolutions")->capture_default_str();
  c->add_option("--levels", o.model.levels, "Stride-2 downsamplings")->capture_default_str();
  c->add_option("--kernel", o.model.kernel, "Temporal kernel size (odd)")->capture_default_str();
  c->callback([a]() { Run(*a); });
}

}  // namespace glamr::cli

// `glamr run SEQ_DIR --out RES_DIR [--samples N] [--config cfg.yaml]`: the GLAMR pipeline on
// one sequence (its obs.npz), writing RES_DIR/result.npz.
#include "src/cli/match_options.h"
#include "src/cli/options.h"
#include "src/cli/registry.h"
#include "src/cli/steps.h"

namespace glamr::cli {
namespace {

struct RunArgs {
  std::string seq_dir, out_dir;
  RunOverrides o;
};

}  // namespace

void RegisterRunCommands(CLI::App& app);
const CommandRegistrar kRegisterRun(60, RegisterRunCommands);

void RegisterRunCommands(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* run = app.add_subcommand("run", "Run GLAMR (clean-up, infiller, trajectory predictor, global optimisation) on a sequence");
  run->add_option("SEQ_DIR", a->seq_dir, "Sequence folder with obs.npz (or the obs.npz itself)")->required();
  run->add_option("--out", a->out_dir, "Result folder; result.npz is written there")->required();
  run->add_option("--samples", a->o.samples, "Stage II samples (default: the config's, 1)")->check(Between(1, kMaxPipelineSamples));
  run->add_option("--config", a->o.config, "Pipeline config YAML (default weights: scenes/glamr-run.yaml)");
  run->add_option("--threads", a->o.threads, "Ceres threads (default: the config's)")->check(AtLeast(1));
  run->add_flag("--verbose", a->o.verbose, "Print Ceres' iterations");
  run->add_flag("--no-trajpred", a->o.no_trajpred,
                "Ablation 'GLAMR w/o trajectory predictor': static level camera, trajectories from the estimates, no E_reg");
  run->add_flag("--no-ego", a->o.no_ego,
                "Ablation 'GLAMR w/o opt. ego trajectory': Stage IV holds the world root trajectory to Stage III's, not the egocentric one");
  run->add_option("--oracle-trajectory", a->o.oracle_trajectory,
                  "Diagnostic: a glamr synth gt.npz whose true trajectories replace Stage III's (an upper bound)")
      ->check(CLI::ExistingFile);
  run->add_option("--oracle-pose", a->o.oracle_pose,
                  "Diagnostic: a glamr synth gt.npz whose true body poses replace Stage II's infilled frames (an upper bound)")
      ->check(CLI::ExistingFile);
  AddMatchOverrides(run, &a->o);
  run->callback([a] { RunSequence(a->seq_dir, a->out_dir, ResolveRunConfig(a->o, "glamr run"), true); });
}

}  // namespace glamr::cli

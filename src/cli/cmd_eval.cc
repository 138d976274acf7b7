// `glamr eval RES_DIR... --gt BENCH_DIR [--out DIR]`: the paper's metrics of GLAMR results and
// of the tool's own baselines on a benchmark, as markdown, CSV and JSON (docs/evaluation.md).
#include <cstdio>
#include <filesystem>

#include "src/cli/cli_groups.h"
#include "src/cli/match_options.h"
#include "src/cli/options.h"
#include "src/cli/registry.h"
#include "src/cli/steps.h"
#include "src/core/error.h"

namespace glamr::cli {
namespace {

struct EvalArgs {
  std::vector<std::string> results, names;
  std::string gt, out = "eval";
  std::vector<std::string> baselines = EvalRequest().baselines;
  std::string convae = EvalRequest().convae;
  std::string sfm_cache;
  eval::SfmOptions sfm;
  std::string config, fid_reference = "models/fid_reference.npz";
  double window_s = 10.0;
  bool quiet = false;
  RunOverrides match;  // --match-motions, --match-split
};

void RunEval(const EvalArgs& a) {
  if (!a.names.empty() && a.names.size() != a.results.size())
    throw MakeError("glamr eval: --names has ", a.names.size(), " names for ", a.results.size(), " result folders");
  EvalRequest req;
  req.bench_dir = a.gt;
  for (size_t k = 0; k < a.results.size(); ++k) {
    std::string name = a.names.empty() ? std::filesystem::path(a.results[k]).lexically_normal().filename().string() : a.names[k];
    if (name.empty() || name == ".") name = "result " + std::to_string(k);
    req.results.emplace_back(name, a.results[k]);
  }
  req.baselines = a.baselines == std::vector<std::string>{"none"} ? std::vector<std::string>{} : a.baselines;
  req.no_trajpred_run.config = a.config;
  req.no_trajpred_run.match_motions = a.match.match_motions;
  req.no_trajpred_run.match_split = a.match.match_split;
  req.convae = a.convae;
  req.sfm = a.sfm;
  req.sfm_cache = a.sfm_cache;
  req.options.window_s = a.window_s;
  req.options.fid_reference = LoadFidReferenceFile(a.fid_reference, "glamr eval");
  req.quiet = a.quiet;
  if (req.results.empty() && req.baselines.empty()) throw Error("glamr eval: nothing to evaluate (no RES_DIR and --baselines none)");
  const eval::BenchEvaluation e = EvaluateBenchmark(req);
  WriteEvaluation(e, a.out);
  std::printf("%s\n%s", eval::TableToMarkdown(e.table1.RowsOf("overall")).c_str(),
              eval::TableToMarkdown(e.world.RowsOf("overall")).c_str());
  std::printf("\nwrote %s/table1.{md,csv,json}, world.{md,csv,json}, per_frame.json (per sequence and overall)\n", a.out.c_str());
  if (WriteTrajectoryDiagnostics(req, a.out) > 0)
    std::printf("wrote %s/diagnostics.{md,csv,json} (heading, speed and root error of each result's trajectories)\n", a.out.c_str());
}

}  // namespace

void RegisterEvalCommands(CLI::App& app);
const CommandRegistrar kRegisterEval(69, RegisterEvalCommands);

void RegisterEvalCommands(CLI::App& app) {
  CLI::App* ev = GetOrAddGroup(app, "eval", "Evaluate results on a benchmark, or a stage (eval infiller, eval trajpred)");
  ev->require_subcommand(0, 1);
  auto a = std::make_shared<EvalArgs>();
  ev->add_option("RES_DIR", a->results, "Result folders (RES/<seq>/result.npz, as `glamr run` writes them); one method each");
  ev->add_option("--gt", a->gt, "Benchmark folder (seq_*/gt.npz, obs.npz) or one sequence folder");
  ev->add_option("--out", a->out, "Output folder for the tables")->capture_default_str();
  ev->add_option("--names", a->names, "Method names for the RES_DIRs (default: their folder names)")->delimiter(',');
  ev->add_option("--baselines", a->baselines, "Baselines to compute: linear, last-pose, convae, sfm-linear, no-trajpred, sfm-no-trajpred, no-ego (comma-separated) or none")
      ->delimiter(',')
      ->capture_default_str();
  ev->add_option("--convae", a->convae, "Weights of the convae baseline (`glamr train convae`)")->capture_default_str();
  ev->add_option("--sfm-cache", a->sfm_cache, "Where the SfM baselines cache each sequence's cameras (default: SEQ_DIR/sfm)");
  ev->add_option("--colmap", a->sfm.colmap, "COLMAP executable of the SfM baselines")->capture_default_str();
  ev->add_option("--sfm-threads", a->sfm.threads,
                 "Threads of each COLMAP step (on more than 1 its models were broken more often, docs/evaluation.md)")
      ->capture_default_str()
      ->check(AtLeast(1));
  ev->add_option("--sfm-mapper-attempts", a->sfm.mapper_attempts,
                 "Runs of COLMAP's mapper, each with another seed, while its model looks broken (few frames registered, no "
                 "ground, no scale)")
      ->capture_default_str()
      ->check(AtLeast(1));
  ev->add_option("--sfm-max-frames", a->sfm.max_frames, "Frames given to COLMAP (every k-th frame of longer sequences)")
      ->capture_default_str()
      ->check(AtLeast(1));
  ev->add_option("--config", a->config, "Pipeline config of the no-trajpred and no-ego baselines (default: built-in)");
  AddMatchOverrides(ev, &a->match);
  ev->add_option("--fid-reference", a->fid_reference,
                 "FID reference statistics (`glamr eval fid-reference`); relative paths are also looked up in the source tree")
      ->capture_default_str();
  ev->add_option("--window-s", a->window_s, "G-MPJPE / G-PVE window in seconds")->capture_default_str()->check(PositiveValue());
  ev->add_flag("--quiet", a->quiet, "No progress bar");
  ev->callback([a, ev] {
    if (!ev->get_subcommands().empty()) return;  // `glamr eval infiller` / `trajpred` ran instead
    if (a->gt.empty()) throw CLI::RequiredError("--gt");
    RunEval(*a);
  });
}

}  // namespace glamr::cli

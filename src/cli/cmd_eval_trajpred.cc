// `glamr eval trajpred`: the Stage III benchmark (paper Table 4) on a motion library's test
// split: the trajectory predictor, its no-ego variant and a constant-velocity baseline.
#include <cstdio>
#include <memory>
#include <optional>

#include "eval/report_table.h"
#include "eval/trajpred_eval.h"
#include "src/cli/cli_groups.h"
#include "src/cli/options.h"
#include "src/cli/registry.h"
#include "src/cli/steps.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/motion/library.h"
#include "src/nn/trajpred.h"

namespace glamr::cli {
namespace {

struct EvalTrajArgs {
  std::string motions, split = "test", model = "models/trajpred.pt", noego = "models/trajpred_noego.pt", out = "trajpred_eval";
  int samples = 5, threads = 2, max_windows = 0;
  uint64_t seed = 0;
  bool no_vertices = false, quiet = false;
};

eval::TrajectoryPredictFn Predictor(std::shared_ptr<nn::TrajPredictor> p) {
  return [p](const MotionClip& w, int n, bool prior_mean, uint64_t seed) {
    nn::TrajPredictOptions o;
    o.num_samples = n;
    o.prior_mean = prior_mean;
    o.seed = seed;
    std::vector<eval::RootPrediction> out;
    for (const nn::TrajSample& s : nn::PredictTrajectory(*p, w.pose_body, o)) out.push_back({s.trans, s.root_orient});
    return out;
  };
}

int Run(const EvalTrajArgs& a) {
  if (a.motions.empty()) throw Error("eval trajpred: give --motions DIR (a motion library with index.json)");
  if (a.samples < 1) throw MakeError("eval trajpred: --samples ", a.samples, " must be at least 1");
  nn::SetTrajPredThreads(a.threads);
  eval::TrajEvalOptions o;
  o.num_samples = a.samples;
  o.seed = a.seed;
  o.vertices = !a.no_vertices;
  o.quiet = a.quiet;
  std::vector<MotionClip> windows = eval::CutTrajEvalWindows(LoadLibrarySplit(a.motions, a.split), o);
  if (a.max_windows > 0 && static_cast<int>(windows.size()) > a.max_windows) windows.resize(a.max_windows);
  if (windows.empty()) throw MakeError("eval trajpred: split '", a.split, "' of ", a.motions, " has no window of at least 1 s");
  std::vector<eval::TrajEvalMethod> methods;
  if (!a.model.empty()) methods.push_back({"GLAMR trajectory predictor (ego)", Predictor(std::make_shared<nn::TrajPredictor>(nn::TrajPredictor::Load(ResolveWeightsPath(a.model, "--model", "glamr eval trajpred")))), true});
  if (!a.noego.empty()) methods.push_back({"w/o ego trajectory", Predictor(std::make_shared<nn::TrajPredictor>(nn::TrajPredictor::Load(ResolveWeightsPath(a.noego, "--noego", "glamr eval trajpred")))), true});
  methods.push_back({"constant velocity (true first 1 s)", eval::ConstantVelocityBaseline(30), false});
  const eval::TrajEvalReport rep = eval::EvaluateTrajectoryMethods(windows, methods, o);
  char title[256];
  std::snprintf(title, sizeof(title), "Trajectory predictor, %s split of %s: %d windows of up to 10 s, %d frames, best of %d",
                a.split.c_str(), a.motions.c_str(), rep.windows, rep.frames, a.samples);
  const eval::MetricTable table = eval::TrajEvalTable(rep, title);
  AtomicWriteFile(a.out + ".md", eval::TableToMarkdown(table));
  AtomicWriteFile(a.out + ".csv", eval::TableToCsv(table));
  std::printf("%s", eval::TableToMarkdown(table).c_str());
  if (rep.rows.size() >= 2 && !a.model.empty() && !a.noego.empty())
    std::printf("\nego / no-ego best-of-%d G-MPJPE ratio: %.3f (target <= 0.7)\n", a.samples, rep.rows[0].gmpjpe_best / rep.rows[1].gmpjpe_best);
  std::printf("wrote %s.md and %s.csv\n", a.out.c_str(), a.out.c_str());
  return 0;
}

}  // namespace

void RegisterEvalTrajpredCommands(CLI::App& app);
const CommandRegistrar kRegisterEvalTrajpred(71, RegisterEvalTrajpredCommands);

void RegisterEvalTrajpredCommands(CLI::App& app) {
  CLI::App* ev = GetOrAddGroup(app, "eval", "Evaluate the stages of the pipeline");
  auto a = std::make_shared<EvalTrajArgs>();
  CLI::App* c = ev->add_subcommand("trajpred", "Benchmark the trajectory predictor (G-MPJPE, G-PVE, Accel; paper Table 4)");
  c->add_option("--motions", a->motions, "Motion library folder (index.json)")->required();
  c->add_option("--split", a->split, "Split to evaluate (train, val, test, all)")->capture_default_str();
  c->add_option("--model", a->model, "Ego trajectory predictor ('' to skip)")->capture_default_str();
  c->add_option("--noego", a->noego, "No-ego variant ('' to skip)")->capture_default_str();
  c->add_option("--out", a->out, "Output stem: writes STEM.md and STEM.csv")->capture_default_str();
  c->add_option("--samples", a->samples, "Samples per window for best-of-N")->capture_default_str();
  c->add_option("--seed", a->seed, "Seed; window k uses seed + k")->capture_default_str();
  c->add_option("--threads", a->threads, "LibTorch threads (unused by the predictor, which runs torch-free on one thread)")->capture_default_str()->check(AtLeast(1));
  c->add_option("--max-windows", a->max_windows, "Evaluate only the first N windows (0: all)")->capture_default_str();
  c->add_flag("--no-vertices", a->no_vertices, "Skip G-PVE (no skinning)");
  c->add_flag("--quiet", a->quiet, "No progress lines");
  c->callback([a] {
    if (Run(*a) != 0) throw CLI::RuntimeError(1);
  });
}

}  // namespace glamr::cli

// `glamr run SEQ_DIR --out RES_DIR [--samples N] [--config cfg.yaml]`: the GLAMR pipeline on
// one sequence (its obs.npz), writing RES_DIR/result.npz.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "src/body/default_body.h"
#include "src/cli/registry.h"
#include "src/core/error.h"
#include "src/glamr/observations.h"
#include "src/glamr/pipeline.h"
#include "src/nn/infiller.h"
#include "src/nn/trajpred.h"

namespace glamr::cli {
namespace {

struct RunArgs {
  std::string seq_dir, out_dir, config;
  int samples = 0;  // 0: the config's
  int threads = 0;  // 0: the config's
  bool verbose = false;
};

// No silent fallback to untrained networks: a missing checkpoint stops the run. A relative
// path is looked up in the working directory, then in the source tree's models/ (so that the
// committed weights are found from anywhere).
void RequireModel(std::string& path, const char* key) {
  const std::filesystem::path p(path);
  if (!std::filesystem::exists(p) && p.is_relative()) {
    const std::filesystem::path in_tree = std::filesystem::path(GLAMR_SOURCE_DIR) / p;
    if (std::filesystem::exists(in_tree)) path = in_tree.string();
  }
  if (!std::filesystem::exists(path))
    throw MakeError("glamr run: weights file '", path, "' (models.", key,
                    ") does not exist; train the network or set models.", key, " in --config to a checkpoint");
}

int RunRun(const RunArgs& a) {
  const auto t_start = std::chrono::steady_clock::now();
  PipelineConfig config;
  if (!a.config.empty()) config = LoadPipelineConfig(a.config);
  if (a.samples > 0) config.num_samples = a.samples;
  if (a.threads > 0) config.stage4.num_threads = a.threads;
  if (a.verbose) config.stage4.verbose = true;

  std::string obs_path = a.seq_dir;
  if (std::filesystem::is_directory(obs_path)) obs_path = (std::filesystem::path(a.seq_dir) / "obs.npz").string();
  if (!std::filesystem::exists(obs_path)) throw MakeError("glamr run: '", obs_path, "' does not exist (expected SEQ_DIR/obs.npz)");
  RequireModel(config.infiller_path, "infiller");
  RequireModel(config.trajpred_path, "trajpred");

  const auto t_load = std::chrono::steady_clock::now();
  const Observations obs = LoadObservations(obs_path);
  const nn::Infiller infiller = nn::Infiller::Load(config.infiller_path);
  const nn::TrajPredictor predictor = nn::TrajPredictor::Load(config.trajpred_path);
  const double load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_load).count();

  PipelineResult r = RunPipeline(DefaultBodyModel(), obs, infiller, predictor, config);
  r.timings_s.insert(r.timings_s.begin(), {"load", load_s});
  const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  r.timings_s.emplace_back("total", total_s);
  const std::string out = (std::filesystem::path(a.out_dir) / "result.npz").string();
  WriteResultNpz(out, r);

  std::printf("glamr run: %d people, %d frames at %.0f fps -> %s\n", obs.num_people, obs.num_frames, obs.fps, out.c_str());
  for (const auto& [name, s] : r.timings_s) std::printf("  %-12s %8.3f s\n", name.c_str(), s);
  std::printf("  stage IV cost %.6g -> %.6g in %d iterations\n", r.stage4_initial_cost, r.stage4_final_cost, r.stage4_iterations);
  return 0;
}

}  // namespace

void RegisterRunCommands(CLI::App& app);
const CommandRegistrar kRegisterRun(60, RegisterRunCommands);

void RegisterRunCommands(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* run = app.add_subcommand("run", "Run GLAMR (clean-up, infiller, trajectory predictor, global optimisation) on a sequence");
  run->add_option("SEQ_DIR", args->seq_dir, "Sequence folder with obs.npz (or the obs.npz itself)")->required();
  run->add_option("--out", args->out_dir, "Result folder; result.npz is written there")->required();
  run->add_option("--samples", args->samples, "Stage II samples (default: the config's, 1)")->check(CLI::PositiveNumber);
  run->add_option("--config", args->config, "Pipeline config YAML (default weights: scenes/glamr-run.yaml)");
  run->add_option("--threads", args->threads, "Ceres threads (default: the config's)")->check(CLI::PositiveNumber);
  run->add_flag("--verbose", args->verbose, "Print Ceres' iterations");
  run->callback([args] {
    if (RunRun(*args) != 0) throw CLI::RuntimeError(1);
  });
}

}  // namespace glamr::cli

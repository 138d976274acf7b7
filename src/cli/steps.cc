// The pipeline commands' steps (glamr run, and the pipeline rows of glamr eval): no LibTorch,
// so that glamr-run links only the torch-free networks (src/nn/CMakeLists.txt).
#include "src/cli/steps.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "src/body/default_body.h"
#include "src/core/config.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/motion/library.h"
#include "src/nn/infiller.h"
#include "src/nn/trajpred.h"
#include "src/video/background_shift.h"

namespace glamr::cli {
namespace fs = std::filesystem;
namespace {

std::string InTree(const std::string& path) {
  const fs::path p(path);
  if (!fs::exists(p) && p.is_relative()) {
    const fs::path in_tree = fs::path(GLAMR_SOURCE_DIR) / p;
    if (fs::exists(in_tree)) return in_tree.string();
  }
  return path;
}

void ResolveModel(std::string& path, const char* key, const std::string& who) {
  path = InTree(path);
  if (!fs::exists(path))
    throw MakeError(who, ": weights file '", path, "' (models.", key,
                    ") does not exist; train the network or set models.", key, " in --config to a checkpoint");
}
}  // namespace

// Weights stay loaded between sequences of one process.
const nn::Infiller& CachedInfiller(const std::string& path) {
  static std::map<std::string, std::unique_ptr<nn::Infiller>> cache;
  auto& slot = cache[path];
  if (!slot) slot = std::make_unique<nn::Infiller>(nn::Infiller::Load(path));
  return *slot;
}
const nn::TrajPredictor& CachedPredictor(const std::string& path) {
  static std::map<std::string, std::unique_ptr<nn::TrajPredictor>> cache;
  auto& slot = cache[path];
  if (!slot) slot = std::make_unique<nn::TrajPredictor>(path.empty() ? nn::TrajPredictor::None() : nn::TrajPredictor::Load(path));
  return *slot;
}

namespace {
const MotionMatchDatabase* CachedDatabase(const std::string& motions, const std::string& split) {
  static std::map<std::pair<std::string, std::string>, std::unique_ptr<MotionMatchDatabase>> cache;
  auto& slot = cache[{motions, split}];
  if (!slot) slot = std::make_unique<MotionMatchDatabase>(MotionMatchDatabase::Build(LoadLibrarySplit(motions, split)));
  return slot.get();
}
}  // namespace

const MotionMatchDatabase* CachedMatchDatabase(const PipelineConfig& config) {
  return config.match_samples > 0 ? CachedDatabase(config.match_motions, config.match_split) : nullptr;
}
const MotionMatchDatabase* CachedTrajMatchDatabase(const PipelineConfig& config) {
  return config.TrajMatchUsed() ? CachedDatabase(config.traj_match_motions, config.traj_match_split) : nullptr;
}

void CheckMatchLibraryLeavesOutSequence(const std::string& seq_dir, const PipelineConfig& config, const std::string& who) {
  const fs::path meta_path = fs::path(seq_dir) / "meta.json";
  if (!fs::is_directory(seq_dir) || !fs::exists(meta_path)) return;
  std::vector<std::pair<int, std::string>> keys;  // (person, source key)
  const nlohmann::json meta = ReadJsonFile(meta_path.string());
  if (meta.contains("people") && meta["people"].is_array())
    for (size_t p = 0; p < meta["people"].size(); ++p) {
      const nlohmann::json& person = meta["people"][p];
      if (person.contains("source") && person["source"].is_string())
        for (const std::string& k : LibrarySourceKeys(person["source"].get<std::string>())) keys.emplace_back(static_cast<int>(p), k);
    }
  if (keys.empty()) return;
  auto check = [&](bool used, const std::string& motions, const std::string& split, const char* field) {
    if (!used) return;
    const std::vector<std::string> wanted = LibrarySplitSet(split);
    for (const LibraryEntry& e : ReadLibraryIndex(motions)) {
      if (std::find(wanted.begin(), wanted.end(), e.split) == wanted.end()) continue;
      for (const std::string& k : LibrarySourceKeys(e.source))
        for (const auto& [person, key] : keys)
          if (k == key)
            throw MakeError(who, ": ", meta_path.string(), ": person ", person, " was made from ", key, ", which the ", e.split,
                            " split of the motion library ", motions, " holds (clip ", e.name, "); ", field, " '", split,
                            "' would match the sequence against its own motion: name a split without it");
    }
  };
  check(config.match_samples > 0, config.match_motions, config.match_split, "infill_match.split");
  // The same library and split again would read the same index again.
  const bool same = config.match_samples > 0 && config.traj_match_motions == config.match_motions &&
                    config.traj_match_split == config.match_split;
  check(config.TrajMatchUsed() && !same, config.traj_match_motions, config.traj_match_split, "trajectory_match.split");
}

std::string ResolveWeightsPath(const std::string& path, const std::string& what, const std::string& who) {
  const std::string p = InTree(path);
  if (!fs::exists(p))
    throw MakeError(who, ": weights file '", path, "' (", what, ") does not exist here or in the source tree ", GLAMR_SOURCE_DIR,
                    "; train the network or give ", what, " FILE");
  if (fs::is_directory(p)) throw MakeError(who, ": weights file '", p, "' (", what, ") is a folder");
  return p;
}

PipelineConfig ResolveRunConfig(const RunOverrides& o, const std::string& who) {
  PipelineConfig config;
  if (!o.config.empty()) config = LoadPipelineConfig(o.config);
  if (o.samples > 0) config.num_samples = o.samples;
  if (o.threads > 0) config.stage4.num_threads = o.threads;
  if (o.verbose) config.stage4.verbose = true;
  if (o.no_trajpred) config.use_trajpred = false;
  if (o.no_ego) config.stage4.world_trajectory_reg = true;
  if (!o.oracle_trajectory.empty()) config.oracle_trajectory = o.oracle_trajectory;
  if (!o.oracle_pose.empty()) config.oracle_pose = o.oracle_pose;
  if (!o.match_motions.empty() || !o.match_split.empty()) {
    if (config.match_samples == 0 && !config.TrajMatchOn())
      throw MakeError(who, ": --match-motions / --match-split: the config (", o.config.empty() ? "the built-in defaults" : o.config,
                      ") matches nothing; use one with infill_match or trajectory_match, such as scenes/glamr-run-matched.yaml");
    if (!o.match_split.empty()) {
      try {
        LibrarySplitSet(o.match_split);
      } catch (const Error& e) {
        throw MakeError(who, ": --match-split: ", e.what());
      }
    }
    if (config.match_samples > 0) {
      if (!o.match_motions.empty()) config.match_motions = o.match_motions;
      if (!o.match_split.empty()) config.match_split = o.match_split;
    }
    if (config.TrajMatchOn()) {
      if (!o.match_motions.empty()) config.traj_match_motions = o.match_motions;
      if (!o.match_split.empty()) config.traj_match_split = o.match_split;
    }
  }
  ResolveModel(config.infiller_path, "infiller", who);
  if (!config.infiller_coarse_path.empty()) ResolveModel(config.infiller_coarse_path, "infiller_coarse", who);
  if (config.match_samples > config.num_samples)
    throw MakeError(who, ": infill_match.samples ", config.match_samples, " is more than the ", config.num_samples,
                    " Stage II samples (--samples or samples)");
  auto require_library = [&](bool used, const std::string& dir, const char* field) {
    if (used && !fs::exists(fs::path(dir) / "index.json"))
      throw MakeError(who, ": ", field, " '", dir, "' is not a motion library (no index.json; build one with `glamr motion import`)");
  };
  require_library(config.match_samples > 0, config.match_motions, "infill_match.motions");
  require_library(config.TrajMatchOn(), config.traj_match_motions, "trajectory_match.motions");
  if (config.use_trajpred) ResolveModel(config.trajpred_path, "trajpred", who);
  else config.trajpred_path.clear();
  return config;
}

BackgroundShift AttachBackgroundShift(const std::string& seq_dir, Observations* obs) {
  BackgroundShift bg = TrackSequenceBackground(seq_dir, obs->num_frames, BackgroundShiftOptions{});
  if (bg.ok) obs->background_shift_px = bg.shift_px;
  return bg;
}

PipelineResult RunSequence(const std::string& seq_dir, const std::string& out_dir, const PipelineConfig& config,
                           bool print_summary) {
  const auto t_start = std::chrono::steady_clock::now();
  std::string obs_path = seq_dir;
  if (fs::is_directory(obs_path)) obs_path = (fs::path(seq_dir) / "obs.npz").string();
  if (!fs::exists(obs_path)) throw MakeError("glamr run: '", obs_path, "' does not exist (expected SEQ_DIR/obs.npz)");
  CheckMatchLibraryLeavesOutSequence(seq_dir, config, "glamr run");
  const auto t_load = std::chrono::steady_clock::now();
  Observations obs = LoadObservations(obs_path);
  const nn::Infiller& infiller = CachedInfiller(config.infiller_path);
  const nn::TrajPredictor& predictor = CachedPredictor(config.trajpred_path);
  const double load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_load).count();

  // The default body: read from its cache or built, once per process (0 s for later sequences).
  const auto t_body = std::chrono::steady_clock::now();
  const BodyModel& body = DefaultBodyModel();
  const double body_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_body).count();

  double background_s = 0;
  if (config.background_cameras) {
    const BackgroundShift bg = AttachBackgroundShift(fs::path(obs_path).parent_path().string(), &obs);
    background_s = bg.seconds;
    if (!bg.ok && print_summary) std::printf("glamr run: cameras from the background not used: %s\n", bg.reason.c_str());
  }

  const nn::Infiller* coarse = config.infiller_coarse_path.empty() ? nullptr : &CachedInfiller(config.infiller_coarse_path);
  PipelineResult r = RunPipeline(body, obs, infiller, predictor, config, coarse, CachedMatchDatabase(config),
                                 CachedTrajMatchDatabase(config));
  r.timings_s.insert(r.timings_s.begin(), {{"load", load_s}, {"body", body_s}});
  if (config.background_cameras) r.timings_s.insert(r.timings_s.begin() + 2, {"background", background_s});
  r.timings_s.emplace_back("total", std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count());
  fs::create_directories(out_dir);
  const std::string out = (fs::path(out_dir) / "result.npz").string();
  WriteResultNpz(out, r);
  if (print_summary) {
    std::printf("glamr run: %d people, %d frames at %.0f fps -> %s\n", obs.num_people, obs.num_frames, obs.fps, out.c_str());
    for (const auto& [name, s] : r.timings_s) std::printf("  %-12s %8.3f s\n", name.c_str(), s);
    std::printf("  stage IV cost %.6g -> %.6g in %d iterations\n", r.stage4_initial_cost, r.stage4_final_cost, r.stage4_iterations);
  }
  return r;
}

std::string SourceTreeCommit() {
  FILE* p = popen(("git -C '" + std::string(GLAMR_SOURCE_DIR) + "' rev-parse --short HEAD 2>/dev/null").c_str(), "r");
  if (!p) return "";
  char buf[64] = {0};
  const bool ok = std::fgets(buf, sizeof(buf), p) != nullptr;
  pclose(p);
  std::string s = ok ? buf : "";
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

}  // namespace glamr::cli

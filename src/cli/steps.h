// Steps shared by `glamr run`, `glamr eval` and `glamr bench`: resolving the pipeline config
// and weights, running the pipeline on a sequence, evaluating a benchmark and writing the
// evaluation's files.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "eval/bench_eval.h"
#include "src/glamr/pipeline.h"
#include "src/nn/infiller.h"
#include "src/nn/trajpred.h"
#include "src/video/background_shift.h"

namespace glamr::cli {

struct RunOverrides {
  std::string config;  // YAML; "" = built-in defaults (the same as scenes/glamr-run.yaml)
  int samples = 0;     // 0: the config's
  int threads = 0;     // 0: the config's
  bool verbose = false;
  bool no_trajpred = false;
  bool no_ego = false;  // GlobalOptOptions::world_trajectory_reg
  std::string oracle_trajectory;  // diagnostic: true trajectories (gt.npz) instead of Stage III
  std::string oracle_pose;        // diagnostic: true body poses (gt.npz) instead of Stage II's infilled frames
  // The motion library (and split) of the config's matching blocks (infill_match,
  // trajectory_match) in place of the ones it names; "" keeps the config's. An error when the
  // config matches nothing.
  std::string match_motions, match_split;
};

// The config with overrides applied and model paths resolved: a relative path is looked up in
// the working directory, then in the source tree (so the committed weights are found from
// anywhere). A missing weights file is an error naming it and its config key; the trajectory
// predictor is only required when use_trajpred is on.
PipelineConfig ResolveRunConfig(const RunOverrides& o, const std::string& who);

// The networks of a weights file, loaded once per process and kept for later sequences
// (torch-free: src/nn's glamr_nn_infer). CachedPredictor("") is TrajPredictor::None().
const nn::Infiller& CachedInfiller(const std::string& path);
const nn::TrajPredictor& CachedPredictor(const std::string& path);
// The motion-matching database of config.match_motions / match_split (built once per process),
// or null when config.match_samples is 0.
const MotionMatchDatabase* CachedMatchDatabase(const PipelineConfig& config);
// The same for Stage III's config.traj_match_motions / traj_match_split (null unless
// config.TrajMatchUsed(): not for a run without Stage III); one database when both name the
// same library and split.
const MotionMatchDatabase* CachedTrajMatchDatabase(const PipelineConfig& config);
// Refuses (throws, naming the clip, the library, the split and the config field) to match a
// benchmark sequence against a motion library split that holds a clip it was made from:
// SEQ_DIR/meta.json's people[].source against the library's index (LibrarySourceKeys). A
// sequence without meta.json (imported estimates) is not checked.
void CheckMatchLibraryLeavesOutSequence(const std::string& seq_dir, const PipelineConfig& config, const std::string& who);

// A weights file as every command finds it: a relative path is looked up in the working
// directory, then in the source tree (models/infiller.pt works from any folder). Throws naming
// the file, `what` (e.g. "models.infiller" or "--model") and `who` when it does not exist.
std::string ResolveWeightsPath(const std::string& path, const std::string& what, const std::string& who);

// The short commit hash of the source tree the binary was built from, or "" when it is not a
// git checkout (recorded in provenance: report facts, the FID reference).
std::string SourceTreeCommit();

// Runs the pipeline on SEQ_DIR/obs.npz (or an obs.npz path) and writes OUT_DIR/result.npz.
// Loads the weights named in `config` (cached between calls with the same paths).
// Cameras from the background (PipelineConfig::background_cameras): tracks the sequence folder's
// frames (src/video/background_shift.h) and, when the track holds, gives `obs` its shift.
// Returns the track (its reason says why not, when it does not hold).
BackgroundShift AttachBackgroundShift(const std::string& seq_dir, Observations* obs);

PipelineResult RunSequence(const std::string& seq_dir, const std::string& out_dir, const PipelineConfig& config,
                           bool print_summary);

struct EvalRequest {
  std::vector<std::pair<std::string, std::string>> results;  // (method name, result folder)
  std::string bench_dir;
  std::vector<std::string> baselines = {"linear", "last-pose", "convae", "sfm-linear", "no-trajpred", "sfm-no-trajpred", "no-ego"};
  std::string convae = "models/convae.pt";  // weights of the "convae" baseline
  // The SfM baselines ("sfm-linear", "sfm-no-trajpred"): COLMAP's options and where each
  // sequence's cameras are cached ("": SEQ_DIR/sfm; otherwise SFM_CACHE/<seq>).
  eval::SfmOptions sfm;
  std::string sfm_cache;
  RunOverrides no_trajpred_run;  // pipeline settings of the "GLAMR w/o trajectory predictor" baseline
  eval::BenchEvalOptions options;
  bool quiet = false;
};

// The committed FID reference (models/fid_reference.npz, docs/metrics.md) and its loader: a
// relative path is looked up in the working directory, then in the source tree. Throws naming
// the file (and `who`) when it is missing or malformed.
extern const char* const kDefaultFidReference;
std::shared_ptr<const eval::FidReference> LoadFidReferenceFile(const std::string& path, const std::string& who);

// Scores every sequence of the benchmark: the result folders (RES/<seq>/result.npz, or
// RES/result.npz for a one-sequence benchmark) and the baselines asked for.
eval::BenchEvaluation EvaluateBenchmark(const EvalRequest& request);

// `glamr render result`: the result's meshes over the sequence's frames beside a world view,
// written as OUT/overlay.mp4, overlay_NNNN.png and poster.png (docs/rendering.md).
struct RenderResultArgs {
  std::string res_dir, seq_dir, out_dir, world_size = "640x480", backend = "auto";
  double infilled_alpha = 0.45;
  int png_every = 0, max_frames = 0;  // png_every 0: three frames at 1/4, 1/2, 3/4; max_frames 0: all
  bool no_labels = false, quiet = false;
};
void RenderResult(const RenderResultArgs& args);

// Writes OUT/table1.{md,csv,json}, OUT/world.{md,csv,json}, OUT/per_frame.json and, when SfM
// baselines ran, OUT/sfm.{md,json} (per sequence: the SfM record and camera errors).
void WriteEvaluation(const eval::BenchEvaluation& e, const std::string& out_dir);

// Per-sequence trajectory diagnostics (eval/pipeline_diag.h) of every result folder of the
// request whose result.npz holds the initial trajectory, written as OUT_DIR/diagnostics.{md,csv,json}.
// Returns the number of result files diagnosed (0: nothing written).
int WriteTrajectoryDiagnostics(const EvalRequest& request, const std::string& out_dir);

}  // namespace glamr::cli

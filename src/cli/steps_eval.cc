// The evaluation steps (glamr eval, glamr bench): baselines, SfM, FID.
#include "src/cli/steps.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "eval/pipeline_diag.h"
#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/npy.h"
#include "src/core/progress.h"
#include "src/motion/resample.h"
#include "src/nn/convae.h"
#include "src/nn/infiller.h"
#include "src/nn/trajpred.h"

namespace glamr::cli {
namespace fs = std::filesystem;
namespace {

std::string ResultPath(const std::string& res_dir, const std::string& seq_name, bool single) {
  const fs::path per_seq = fs::path(res_dir) / seq_name / "result.npz";
  if (fs::exists(per_seq) || !single) return per_seq.string();
  return (fs::path(res_dir) / "result.npz").string();
}
// The SfM record of a sequence with the camera errors of SfM, the level static camera of the
// baselines and every result against the true cameras of gt.npz (when it has them).
eval::SfmSequenceReport SfmReport(const BodyModel& body, const eval::SequenceTruth& truth, const eval::SfmCameras& sfm,
                                  const std::vector<std::pair<std::string, std::string>>& results, bool single) {
  eval::SfmSequenceReport r;
  r.sequence = truth.name;
  r.record = sfm.record;
  const NpzMap gt = ReadNpz((fs::path(truth.dir) / "gt.npz").string());
  const auto it = gt.find("cam_from_world");
  if (it == gt.end()) return r;
  auto cams = [](const NdArray& a) {
    std::vector<Eigen::Matrix4d> out;
    for (const Eigen::MatrixXd& M : a.ToMatricesXd()) out.push_back(M);
    return out;
  };
  const std::vector<Eigen::Matrix4d> truth_cams = cams(it->second);
  if (static_cast<int>(truth_cams.size()) != truth.num_frames) return r;
  r.has_truth = true;
  if (sfm.record.ok) r.cameras.emplace_back("SfM (COLMAP)", eval::CompareCameraPaths(sfm.cam_from_world, truth_cams));
  const Observations& obs = truth.obs;
  int anchor = 0, most = -1;
  for (int i = 0; i < obs.num_people; ++i) {
    const int n = static_cast<int>(std::count(obs.visible[i].begin(), obs.visible[i].end(), true));
    if (n > most) most = n, anchor = i;
  }
  const Eigen::Matrix4d C = LevelStaticCamera(body, obs.est_root_cam[anchor], obs.est_orient_cam[anchor],
                                              SlerpInfill(obs.est_pose_body[anchor], obs.visible[anchor]),
                                              InterpolateRows(obs.est_betas[anchor], obs.visible[anchor]), obs.visible[anchor]);
  r.cameras.emplace_back("level static camera", eval::CompareCameraPaths(std::vector<Eigen::Matrix4d>(truth.num_frames, C), truth_cams));
  for (const auto& [name, dir] : results) {
    const NpzMap m = ReadNpz(ResultPath(dir, truth.name, single));
    const auto c = m.find("cam_from_world");
    if (c != m.end() && static_cast<int>(c->second.ToMatricesXd().size()) == truth.num_frames)
      r.cameras.emplace_back(name + " (Stage IV)", eval::CompareCameraPaths(cams(c->second), truth_cams));
  }
  return r;
}

// OUT/sfm.{md,json}: the records and camera errors (nothing when SfM did not run).
void WriteSfmReports(const std::vector<eval::SfmSequenceReport>& reports, const std::string& out_dir) {
  if (reports.empty()) return;
  nlohmann::ordered_json sj = nlohmann::ordered_json::array();
  std::string md =
      "# SfM cameras (COLMAP)\n\n| sequence | ok | failure | frames used | features an image | registered | models | points | reproj. error (px) | "
      "baseline ratio | m per unit | COLMAP wall s | COLMAP CPU s |\n|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  std::string cam_md =
      "\n## Camera errors against the true cameras\n\nRotation: angle to the true rotation after the one world rotation that best "
      "aligns them all (median / max, deg); centre: after the similarity that best aligns the centres (median / max, m).\n\n| sequence | camera | rotation median | rotation max | "
      "centre median | centre max | true path (m) |\n|---|---|---:|---:|---:|---:|---:|\n";
  char b[768];
  for (const eval::SfmSequenceReport& r : reports) {
    const eval::SfmRecord& c = r.record;
    nlohmann::ordered_json o = {{"sequence", r.sequence},
                                {"ok", c.ok},
                                {"failure", c.failure},
                                {"frames", c.frames},
                                {"frames_used", c.frames_used},
                                {"features_per_image", c.features_per_image},
                                {"registered", c.registered},
                                {"registered_fraction", c.registered_fraction},
                                {"models", c.models},
                                {"mapper_attempts", c.mapper_attempts},
                                {"points", c.points},
                                {"reprojection_error_px", c.reprojection_error_px},
                                {"baseline_ratio", c.baseline_ratio},
                                {"turn_deg", c.turn_deg},
                                {"ground_inlier_fraction", c.ground_inlier_fraction},
                                {"metres_per_unit", c.metres_per_unit},
                                {"colmap_seconds", c.seconds},
                                {"colmap_cpu_seconds", c.cpu_seconds},
                                {"cached", c.cached}};
    std::snprintf(b, sizeof(b), "| %s | %s | %s | %d | %.0f | %d | %d | %d | %.2f | %.4f | %.3f | %.0f | %.0f |\n", r.sequence.c_str(),
                  c.ok ? "yes" : "no", c.failure.c_str(), c.frames_used, c.features_per_image, c.registered, c.models, c.points, c.reprojection_error_px,
                  c.baseline_ratio, c.metres_per_unit, c.seconds, c.cpu_seconds);
    md += b;
    nlohmann::ordered_json cj = nlohmann::ordered_json::object();
    for (const auto& [name, err] : r.cameras) {
      cj[name] = {{"rot_median_deg", err.rot_median_deg}, {"rot_max_deg", err.rot_max_deg}, {"centre_median_m", err.centre_median_m},
                  {"centre_max_m", err.centre_max_m},     {"true_path_m", err.path_length_m}, {"scale", err.scale}};
      std::snprintf(b, sizeof(b), "| %s | %s | %.3f | %.3f | %.3f | %.3f | %.2f |\n", r.sequence.c_str(), name.c_str(),
                    err.rot_median_deg, err.rot_max_deg, err.centre_median_m, err.centre_max_m, err.path_length_m);
      cam_md += b;
    }
    o["camera_errors"] = cj;
    sj.push_back(o);
  }
  AtomicWriteFile((fs::path(out_dir) / "sfm.json").string(), sj.dump(1) + "\n");
  AtomicWriteFile((fs::path(out_dir) / "sfm.md").string(), md + cam_md);
}
}  // namespace

const char* const kDefaultFidReference = "models/fid_reference.npz";

std::shared_ptr<const eval::FidReference> LoadFidReferenceFile(const std::string& path, const std::string& who) {
  std::string p = path.empty() ? kDefaultFidReference : path;
  if (!fs::exists(p) && fs::path(p).is_relative()) {
    const fs::path in_tree = fs::path(GLAMR_SOURCE_DIR) / p;
    if (fs::exists(in_tree)) p = in_tree.string();
  }
  if (!fs::exists(p))
    throw MakeError(who, ": FID reference '", p, "' does not exist (make one with `glamr eval fid-reference --motions DIR --out FILE`, "
                    "or pass --fid-reference FILE)");
  return std::make_shared<const eval::FidReference>(eval::LoadFidReference(p));
}

eval::BenchEvaluation EvaluateBenchmark(const EvalRequest& req) {
  const std::vector<std::string> seqs = eval::BenchmarkSequences(req.bench_dir);
  const bool single = seqs.size() == 1;
  for (const std::string& b : req.baselines)
    if (b != "linear" && b != "last-pose" && b != "convae" && b != "sfm-linear" && b != "no-trajpred" && b != "sfm-no-trajpred" &&
        b != "no-ego")
      throw MakeError("glamr eval: unknown baseline '", b,
                      "' (linear, last-pose, convae, sfm-linear, no-trajpred, sfm-no-trajpred, no-ego)");
  auto asked = [&](const char* b) { return std::count(req.baselines.begin(), req.baselines.end(), b) > 0; };
  const bool want_sfm = asked("sfm-linear") || asked("sfm-no-trajpred");
  std::vector<eval::SfmSequenceReport> sfm_reports;
  std::shared_ptr<const nn::ConvAe> convae;
  if (std::count(req.baselines.begin(), req.baselines.end(), "convae") > 0)
    convae = std::make_shared<const nn::ConvAe>(nn::ConvAe::Load(ResolveWeightsPath(req.convae, "baseline 'convae'", "glamr eval")));
  const bool want = [&] {
    for (const std::string& b : req.baselines)
      if (b == "no-trajpred" || b == "sfm-no-trajpred") return true;
    return false;
  }();
  PipelineConfig no_traj;
  if (want) {
    RunOverrides o = req.no_trajpred_run;
    o.no_trajpred = true;
    no_traj = ResolveRunConfig(o, "glamr eval (baseline 'no-trajpred')");
  }
  const bool want_no_ego = std::count(req.baselines.begin(), req.baselines.end(), "no-ego") > 0;
  PipelineConfig no_ego;
  if (want_no_ego) {
    RunOverrides o = req.no_trajpred_run;
    o.no_ego = true;
    no_ego = ResolveRunConfig(o, "glamr eval (baseline 'no-ego')");
  }
  // Every result file must exist before the (slow) scoring starts.
  for (const auto& [name, dir] : req.results) {
    if (!fs::is_directory(dir)) throw MakeError("glamr eval: result folder '", dir, "' (method '", name, "') does not exist");
    for (const std::string& s : seqs) {
      const std::string p = ResultPath(dir, fs::path(s).filename().string(), single);
      if (!fs::exists(p)) throw MakeError("glamr eval: '", p, "' does not exist: method '", name, "' has no result for ", s);
    }
  }
  for (const std::string& s : seqs) {
    if (want) CheckMatchLibraryLeavesOutSequence(s, no_traj, "glamr eval (baselines that run the pipeline)");
    if (want_no_ego) CheckMatchLibraryLeavesOutSequence(s, no_ego, "glamr eval (baseline 'no-ego')");
  }
  const BodyModel& body = DefaultBodyModel();
  eval::BenchEvaluator ev(body, req.options);
  Progress progress("eval", static_cast<int64_t>(seqs.size()), req.quiet);
  for (const std::string& s : seqs) {
    const eval::SequenceTruth truth = eval::LoadSequenceTruth(s);
    std::vector<std::pair<std::string, std::vector<eval::WorldMotion>>> methods;
    for (const auto& [name, dir] : req.results)
      methods.emplace_back(name, eval::LoadResultMotion(ResultPath(dir, truth.name, single), truth.num_people, truth.num_frames, truth.fps));
    // Cameras from the background (the config's background_cameras): tracked once a sequence.
    std::unique_ptr<Observations> shifted_obs;
    auto pipeline_obs = [&](const PipelineConfig& config) -> const Observations& {
      if (!config.background_cameras) return truth.obs;
      if (!shifted_obs) {
        shifted_obs = std::make_unique<Observations>(truth.obs);
        AttachBackgroundShift(s, shifted_obs.get());  // a track that does not hold: the plain observations
      }
      return *shifted_obs;
    };
    auto pipeline_row = [&](const char* name, const PipelineConfig& config) {
      const PipelineResult r =
          RunPipeline(body, pipeline_obs(config), CachedInfiller(config.infiller_path),
                      CachedPredictor(config.use_trajpred ? config.trajpred_path : ""), config,
                      config.infiller_coarse_path.empty() ? nullptr : &CachedInfiller(config.infiller_coarse_path),
                      CachedMatchDatabase(config), CachedTrajMatchDatabase(config));
      std::vector<eval::WorldMotion> m(r.people.size());
      for (size_t i = 0; i < r.people.size(); ++i) {
        m[i].root_world = r.people[i].root_world;
        m[i].root_orient = r.people[i].root_orient;
        m[i].pose_body = r.people[i].pose_body;
        m[i].betas = r.people[i].betas;
      }
      methods.emplace_back(name, std::move(m));
    };
    eval::SfmCameras sfm;
    if (want_sfm) {
      const std::string cache = req.sfm_cache.empty() ? (fs::path(s) / "sfm").string() : (fs::path(req.sfm_cache) / truth.name).string();
      sfm = eval::SequenceSfmCameras(body, s, truth.obs, cache, req.sfm);
      sfm_reports.push_back(SfmReport(body, truth, sfm, req.results, single));
    }
    for (const std::string& b : req.baselines) {
      if (b == "sfm-linear") methods.emplace_back(eval::kBaselineLinearSfm, eval::EstimatesBaseline(body, truth.obs, nullptr, sfm.cam_from_world));
      if (b == "sfm-no-trajpred") {
        PipelineConfig c = no_traj;
        c.fixed_cam_from_world = sfm.cam_from_world;  // empty when SfM failed: the static camera
        pipeline_row(eval::kBaselineNoTrajPredSfm, c);
      }
      if (b == "no-ego") pipeline_row(eval::kBaselineNoEgo, no_ego);
      if (b == "convae")
        methods.emplace_back(eval::kBaselineConvAe,
                             eval::EstimatesBaseline(body, truth.obs, [&](const Eigen::MatrixXd& pose, const std::vector<bool>& vis) {
                               return nn::InfillConvAe(*convae, pose, vis);
                             }));
      if (b == "linear") methods.emplace_back(eval::kBaselineLinear, eval::StaticCameraBaseline(body, truth.obs, false));
      if (b == "last-pose") methods.emplace_back(eval::kBaselineLastPose, eval::StaticCameraBaseline(body, truth.obs, true));
      if (b == "no-trajpred") pipeline_row(eval::kBaselineNoTrajPred, no_traj);
    }
    ev.AddSequence(truth, methods);
    progress.Advance();
  }
  progress.Finish();
  eval::BenchEvaluation e = ev.Finish();
  e.sfm = std::move(sfm_reports);
  for (const eval::SfmSequenceReport& r : e.sfm) {
    if (r.record.ok) continue;
    const std::string note = "SfM failed on " + r.sequence + " (" + r.record.failure + "): its rows '" + eval::kBaselineLinearSfm +
                             "' and '" + eval::kBaselineNoTrajPredSfm + "' use the level static camera instead";
    e.table1.notes.push_back(note);
    e.world.notes.push_back(note);
  }
  return e;
}

void WriteEvaluation(const eval::BenchEvaluation& e, const std::string& out_dir) {
  fs::create_directories(out_dir);
  eval::WriteTable(e.table1, (fs::path(out_dir) / "table1").string());
  eval::WriteTable(e.world, (fs::path(out_dir) / "world").string());
  nlohmann::ordered_json j;
  j["methods"] = e.methods;
  nlohmann::ordered_json seqs = nlohmann::ordered_json::object();
  for (const auto& [seq, ranges] : e.invisible_ranges) {
    nlohmann::ordered_json r = nlohmann::ordered_json::array();
    for (const auto& [a, b] : ranges) r.push_back({a, b});
    seqs[seq]["invisible_ranges"] = r;
  }
  auto finite = [](const std::vector<double>& v) {
    nlohmann::ordered_json a = nlohmann::ordered_json::array();
    for (double x : v) a.push_back(std::isfinite(x) ? nlohmann::ordered_json(std::round(x * 100) / 100) : nlohmann::ordered_json());
    return a;
  };
  for (const eval::FrameSeries& s : e.series) {
    seqs[s.sequence]["methods"][s.method]["g_mpjpe_mm"] = finite(s.g_mpjpe_mm);
    seqs[s.sequence]["methods"][s.method]["pa_mpjpe_mm"] = finite(s.pa_mpjpe_mm);
  }
  j["sequences"] = seqs;
  AtomicWriteFile((fs::path(out_dir) / "per_frame.json").string(), j.dump(1) + "\n");
  WriteSfmReports(e.sfm, out_dir);
}

int WriteTrajectoryDiagnostics(const EvalRequest& req, const std::string& out_dir) {
  const std::vector<std::string> seqs = eval::BenchmarkSequences(req.bench_dir);
  const bool single = seqs.size() == 1;
  std::vector<eval::TrajectoryDiagnostic> rows;
  int n = 0;
  for (const std::string& s : seqs) {
    if (req.results.empty()) break;
    const eval::SequenceTruth truth = eval::LoadSequenceTruth(s);
    for (const auto& [name, dir] : req.results) {
      const std::string p = ResultPath(dir, truth.name, single);
      if (!ReadNpz(p).count("init_root_world")) continue;  // not a glamr run result
      const std::vector<eval::TrajectoryDiagnostic> d = eval::DiagnoseTrajectories(truth, p, name);
      rows.insert(rows.end(), d.begin(), d.end());
      ++n;
    }
  }
  if (n > 0) eval::WriteTable(eval::DiagnosticTable(rows), (fs::path(out_dir) / "diagnostics").string());
  return n;
}
}  // namespace glamr::cli

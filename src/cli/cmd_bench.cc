// `glamr bench [SPEC] --out DIR [--compare OLD_DIR]`: synth, run, eval and render in one
// command, writing DIR/report.html (docs/bench.md). With --compare the overall metrics are
// compared with OLD_DIR's and the command fails when one got worse beyond the tolerance.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>

#include "eval/compare.h"
#include "eval/html_report.h"
#include "src/cli/match_options.h"
#include "src/cli/options.h"
#include "src/cli/registry.h"
#include "src/cli/steps.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/progress.h"
#include "synth/spec.h"
#include "synth/synth.h"

namespace glamr::cli {
namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct BenchArgs {
  std::string spec = "scenes/dynamic-h36m.yaml", out, mocap, compare, config, body;
  std::string fid_reference = "models/fid_reference.npz";
  int sequences = -1, frames = 0;
  long long seed = -1;
  double tolerance_pct = 5.0;
  bool no_render = false, quiet = false, force = false;
  RunOverrides match;  // --match-motions, --match-split
};

double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// A relative spec that is not in the working directory is looked up in the source tree (the
// presets in scenes/ work from anywhere).
std::string ResolveSpec(const std::string& spec) {
  if (fs::exists(spec) || fs::path(spec).is_absolute()) return spec;
  const fs::path in_tree = fs::path(GLAMR_SOURCE_DIR) / spec;
  return fs::exists(in_tree) ? in_tree.string() : spec;
}

std::string Fixed(double x, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, x);
  return buf;
}

void RunBench(const BenchArgs& a) {
  const auto t_all = Clock::now();
  const std::string spec_path = ResolveSpec(a.spec);
  synth::SynthSpec spec = synth::LoadSynthSpec(spec_path, a.mocap);
  if (a.frames > 0) spec.frames = a.frames;
  for (synth::PersonSpec& p : spec.people) p.body = a.body.empty() ? p.body : a.body == "default" ? a.body : fs::absolute(a.body).string();
  const fs::path out(a.out);
  const std::string bench_dir = (out / "bench").string(), res_root = (out / "results" / "glamr").string();
  const std::string eval_dir = (out / "eval").string();
  std::vector<std::pair<std::string, double>> timings;

  // The old evaluation is read first: a bad --compare folder fails before any work.
  eval::MetricTable old_t1, old_world;
  if (!a.compare.empty()) {
    old_t1 = eval::ReadTableJson((fs::path(a.compare) / "eval" / "table1.json").string());
    old_world = eval::ReadTableJson((fs::path(a.compare) / "eval" / "world.json").string());
  }
  RunOverrides run_overrides;
  run_overrides.config = a.config;
  run_overrides.match_motions = a.match.match_motions;
  run_overrides.match_split = a.match.match_split;
  const PipelineConfig config = ResolveRunConfig(run_overrides, "glamr bench");
  const auto fid_reference = LoadFidReferenceFile(a.fid_reference, "glamr bench");

  // 1. synth
  auto t0 = Clock::now();
  std::printf("glamr bench [1/5] synth %s -> %s\n", spec_path.c_str(), bench_dir.c_str());
  std::fflush(stdout);
  synth::SynthOptions so;
  so.out_dir = bench_dir;
  so.sequences = a.sequences;
  so.quiet = a.quiet;
  so.force = a.force;
  if (a.seed >= 0) so.override_seed = true, so.seed = static_cast<uint64_t>(a.seed);
  const auto reports = synth::RunSynth(spec, so);
  timings.emplace_back("synth", Since(t0));
  std::vector<std::string> seqs;
  for (const auto& r : reports) seqs.push_back(r.dir);

  // 2. run
  t0 = Clock::now();
  std::printf("glamr bench [2/5] run GLAMR on %zu sequences -> %s\n", seqs.size(), res_root.c_str());
  std::fflush(stdout);
  {
    Progress progress("run", static_cast<int64_t>(seqs.size()), a.quiet);
    for (const std::string& s : seqs) {
      RunSequence(s, (fs::path(res_root) / fs::path(s).filename()).string(), config, false);
      progress.Advance();
    }
  }
  timings.emplace_back("run", Since(t0));

  // 3. eval
  t0 = Clock::now();
  std::printf("glamr bench [3/5] eval (GLAMR and baselines) -> %s\n", eval_dir.c_str());
  std::fflush(stdout);
  EvalRequest req;
  req.results = {{"GLAMR", res_root}};
  req.bench_dir = bench_dir;
  req.no_trajpred_run.config = a.config;
  req.no_trajpred_run.match_motions = a.match.match_motions;
  req.no_trajpred_run.match_split = a.match.match_split;
  req.options.fid_reference = fid_reference;
  req.quiet = a.quiet;
  const eval::BenchEvaluation ev = EvaluateBenchmark(req);
  WriteEvaluation(ev, eval_dir);
  timings.emplace_back("eval", Since(t0));

  // 4. render
  t0 = Clock::now();
  if (!a.no_render) {
    std::printf("glamr bench [4/5] render overlays -> %s\n", (out / "videos").c_str());
    std::fflush(stdout);
    Progress progress("render", static_cast<int64_t>(seqs.size()), a.quiet);
    for (const std::string& s : seqs) {
      const std::string name = fs::path(s).filename().string();
      RenderResultArgs ra;
      ra.res_dir = (fs::path(res_root) / name).string();
      ra.seq_dir = s;
      ra.out_dir = (out / "videos" / name).string();
      ra.quiet = true;
      RenderResult(ra);
      progress.Advance();
    }
  } else {
    std::printf("glamr bench [4/5] render: skipped (--no-render)\n");
  }
  timings.emplace_back("render", Since(t0));

  // 5. compare and report
  std::printf("glamr bench [5/5] report -> %s\n", (out / "report.html").c_str());
  std::vector<eval::MetricDelta> deltas;
  eval::CompareOptions co;
  co.rel_tolerance = a.tolerance_pct / 100.0;
  if (!a.compare.empty()) {
    deltas = eval::CompareTables(old_t1, ev.table1, co);
    const auto w = eval::CompareTables(old_world, ev.world, co);
    deltas.insert(deltas.end(), w.begin(), w.end());
    AtomicWriteFile((out / "compare.md").string(), "# Compared with " + a.compare + "\n\n" + eval::DeltasToMarkdown(deltas, co));
  }
  timings.emplace_back("total", Since(t_all));

  eval::HtmlReport rep;
  rep.title = "GLAMR-Bench: " + fs::path(spec_path).stem().string();
  const std::time_t now = std::time(nullptr);
  char date[64];
  std::strftime(date, sizeof(date), "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  rep.facts = {{"spec", spec_path},
               {"sequences", std::to_string(seqs.size()) + " x " + std::to_string(spec.frames) + " frames at " + Fixed(spec.fps, 0) + " fps"},
               {"seed", std::to_string(a.seed >= 0 ? static_cast<uint64_t>(a.seed) : spec.seed)},
               {"motion", a.mocap.empty() ? "procedural (or as the spec says)" : "motion library " + a.mocap},
               {"infiller", config.infiller_path},
               {"trajectory predictor", config.trajpred_path},
               {"FID reference", fid_reference->path + " (" + std::to_string(fid_reference->num_windows) + " windows of " +
                                     std::to_string(fid_reference->window) + " frames, " + std::to_string(fid_reference->num_clips) +
                                     " clips)"},
               {"commit", SourceTreeCommit()},
               {"date", date}};
  std::string tline;
  for (const auto& [k, s] : timings) tline += (tline.empty() ? "" : ", ") + k + " " + Fixed(s, 1) + " s";
  rep.facts.emplace_back("timings", tline);
  if (!config.infiller_coarse_path.empty())
    rep.facts.emplace_back("coarse infiller", config.infiller_coarse_path + " (keyframes in gaps of " +
                                                  std::to_string(config.coarse_min_gap) + " frames or more)");

  eval::ReportSection overall;
  overall.heading = "Overall";
  overall.text_markdownish =
      "Means over all frames of all sequences and people (docs/evaluation.md). FID pools the invisible runs of the whole "
      "benchmark and is normalised by the fixed real-motion reference named above, never by the benchmark's own ground "
      "truth (docs/metrics.md). Baselines use the benchmark's per-frame estimates with a level static camera or COLMAP's SfM cameras "
      "(eval/sfm.md; a sequence where SfM failed uses the static camera, the notes say which); **GLAMR w/o trajectory "
      "predictor** is the pipeline with Stage III off; **GLAMR w/o opt. ego trajectory** the pipeline whose Stage IV holds the "
      "world root trajectory to Stage III's instead of the egocentric one.";
  overall.tables = {ev.table1.RowsOf("overall"), ev.world.RowsOf("overall")};
  rep.sections.push_back(overall);
  if (!a.compare.empty()) {
    eval::ReportSection cmp;
    cmp.heading = "Change against " + a.compare;
    int n = 0;
    for (const auto& d : deltas) n += d.regression;
    cmp.text_markdownish = std::to_string(n) + " of " + std::to_string(deltas.size()) + " overall metrics are worse by more than " +
                           Fixed(a.tolerance_pct, 1) + " %.";
    cmp.tables = {eval::DeltasToTable(deltas)};
    rep.sections.push_back(cmp);
  }
  for (size_t k = 0; k < seqs.size(); ++k) {
    const std::string name = fs::path(seqs[k]).filename().string();
    eval::ReportSection sec;
    sec.heading = name;
    sec.tables = {ev.table1.RowsOf(name), ev.world.RowsOf(name)};
    sec.tables[0].notes.clear();  // the FID notes belong to the overall table (FID is pooled)
    std::vector<std::pair<int, int>> shaded;
    for (const auto& [s, r] : ev.invisible_ranges)
      if (s == name) shaded = r;
    eval::ReportPlot g, pa;
    g.title = name + ": G-MPJPE per frame (shaded: someone occluded or out of view)";
    g.y_label = "G-MPJPE (mm)";
    pa.title = name + ": PA-MPJPE per frame";
    pa.y_label = "PA-MPJPE (mm)";
    g.shaded = pa.shaded = shaded;
    for (const eval::FrameSeries& fsr : ev.series) {
      if (fsr.sequence != name) continue;
      g.series.push_back({fsr.method, fsr.g_mpjpe_mm});
      pa.series.push_back({fsr.method, fsr.pa_mpjpe_mm});
    }
    sec.plots = {g, pa};
    if (!a.no_render)
      sec.videos = {{name + ": GLAMR over the frames (infilled frames transparent) and the world view",
                     "videos/" + name + "/overlay.mp4", "videos/" + name + "/poster.png"}};
    rep.sections.push_back(sec);
  }
  eval::WriteHtmlReport(rep, (out / "report.html").string());

  std::printf("\n%s\n", eval::TableToMarkdown(ev.table1.RowsOf("overall")).c_str());
  std::printf("%s\n", eval::TableToMarkdown(ev.world.RowsOf("overall")).c_str());
  for (const auto& [k, s] : timings) std::printf("  %-8s %7.1f s\n", k.c_str(), s);
  std::printf("report: %s\n", (out / "report.html").c_str());
  if (!a.compare.empty()) {
    std::printf("\ncompared with %s:\n%s", a.compare.c_str(), eval::DeltasToMarkdown(deltas, co).c_str());
    for (const auto& d : deltas)
      if (d.regression) throw MakeError("glamr bench: regression against ", a.compare, ": ", d.method, " ", d.title, " ",
                                        Fixed(d.old_value, 3), " -> ", Fixed(d.new_value, 3), " (see ", (out / "compare.md").string(), ")");
  }
}

}  // namespace

void RegisterBenchCommands(CLI::App& app);
const CommandRegistrar kRegisterBench(80, RegisterBenchCommands);

void RegisterBenchCommands(CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  CLI::App* c = app.add_subcommand("bench", "synth + run + eval + render in one command, with an HTML report and regression checks");
  c->add_option("SPEC", a->spec, "Benchmark spec (YAML)")->capture_default_str();
  c->add_option("--out", a->out, "Output folder: bench/, results/, eval/, videos/, report.html")->required();
  c->add_option("--mocap", a->mocap, "Motion library for people with motion 'auto' (default: procedural motion)");
  c->add_option("--body", a->body, "Body of every person in the benchmark: 'default' or an SMPL-layout .npz (overrides the spec's)");
  c->add_option("--sequences", a->sequences, "Number of sequences (default: the spec's)")->check(AtLeast(1));
  c->add_option("--frames", a->frames, "Frames per sequence (default: the spec's)")->check(AtLeast(1));
  c->add_option("--seed", a->seed, "Override the spec's seed");
  c->add_option("--config", a->config, "Pipeline config YAML (default: built-in, as scenes/glamr-run.yaml)");
  AddMatchOverrides(c, &a->match);
  c->add_option("--fid-reference", a->fid_reference,
                "FID reference statistics (`glamr eval fid-reference`); relative paths are also looked up in the source tree")
      ->capture_default_str();
  c->add_option("--compare", a->compare, "Earlier bench output folder: print metric deltas, fail on a regression");
  c->add_option("--tolerance-pct", a->tolerance_pct, "A metric is a regression when worse by more than this percentage")
      ->capture_default_str();
  c->add_flag("--no-render", a->no_render, "Skip the overlay videos");
  c->add_flag("--force", a->force, "Regenerate sequences of OUT/bench made from another spec, seed or frame count");
  c->add_flag("--quiet", a->quiet, "No progress bars");
  c->callback([a] { RunBench(*a); });
}

}  // namespace glamr::cli

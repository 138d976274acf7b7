// `glamr eval infiller`: the Stage II stress test on a motion library's test split (see
// eval/infiller_eval.h); markdown, CSV and JSON tables, and with --sweep a PNG of error
// against occlusion length.
#include <cstdio>
#include <filesystem>
#include <map>
#include <cmath>
#include <memory>

#include "eval/infiller_eval.h"
#include "src/cli/cli_groups.h"
#include "src/cli/options.h"
#include "src/cli/registry.h"
#include "src/cli/steps.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/motion/library.h"
#include "src/motion/motion_match.h"
#include "src/nn/convae.h"
#include "src/nn/infiller_train.h"
#include "src/nn/nn_common.h"

namespace glamr::cli {
namespace {

namespace fs = std::filesystem;

struct EvalInfillerArgs {
  std::string motions, split = "test", model = "models/infiller.pt", out = "eval_out/infiller";
  std::string fid_reference = "models/fid_reference.npz";
  std::string convae = "models/convae.pt";
  std::string coarse;  // coarse infiller for long gaps, "" none
  std::string match_motions, match_split = "train";  // motion-matching library, "" none
  MotionMatchBuildOptions match_build;
  bool sweep = false;
  int threads = 1;
  int latent_diagnosis = 0;  // windows of the latent diagnosis (0: the stress test)
  eval::InfillerEvalOptions o;
};

void Print(const eval::InfillerEvalResult& r, const std::string& label, int occlusions) {
  std::printf("%s: %d windows%s from %d clips, %d infilled frames, infilling %.1f s\n", label.c_str(), r.windows,
              occlusions > 1 ? (" (" + std::to_string(occlusions) + " occlusions each)").c_str() : "", r.clips_used,
              r.infilled_frames, r.infill_seconds);
  for (const eval::InfillerMethodScore& m : r.methods)
    std::printf("  %-34s PA-MPJPE %7.1f mm  Accel %6.2f  FID %8.2f  (raw units %8.3f)  speed/truth %5.2f (long %5.2f)  each sample %6.1f mm (long %6.1f)  APD %6.1f mm (long %6.1f)  foot sliding %5.2f mm\n",
                m.method.c_str(), m.pa_mpjpe_mm, m.accel_mm, m.fid, m.fid_raw, m.speed_ratio, m.speed_ratio_long, m.sample_pa_mm,
                m.sample_pa_long_mm, m.apd_mm, m.apd_long_mm, m.foot_sliding_mm);
  for (const eval::InfillerMethodScore& m : r.methods)
    if (!m.fid_note.empty()) std::printf("  %s: %s\n", m.method.c_str(), m.fid_note.c_str());
}

int Run(EvalInfillerArgs& a) {
  if (a.motions.empty()) throw Error("eval infiller: give --motions DIR (a motion library with index.json)");
  if (a.threads > 0) nn::SetNumThreads(a.threads);
  a.o.fid_reference = LoadFidReferenceFile(a.fid_reference, "glamr eval infiller");
  const nn::Infiller inf = nn::Infiller::Load(ResolveWeightsPath(a.model, "--model", "glamr eval infiller"));
  if (!a.coarse.empty())
    a.o.coarse = std::make_shared<const nn::Infiller>(
        nn::Infiller::Load(ResolveWeightsPath(a.coarse, "--coarse-model", "glamr eval infiller")));
  if (a.o.match_samples > a.o.num_samples)
    throw MakeError("eval infiller: --match-samples ", a.o.match_samples, " is more than --samples ", a.o.num_samples);
  if (!a.match_motions.empty()) {
    const bool same_library = fs::weakly_canonical(a.match_motions) == fs::weakly_canonical(a.motions);
    if (same_library && LibrarySplitsOverlap(a.match_split, a.split))
      throw MakeError("eval infiller: --match-split ", a.match_split, " of ", a.match_motions, " holds the clips of --split ", a.split,
                      " evaluated; match against another split");
    a.match_build.body_parts = a.o.match_options.body_parts;
    a.o.match = std::make_shared<const MotionMatchDatabase>(MotionMatchDatabase::Build(LoadLibrarySplit(a.match_motions, a.match_split), a.match_build));
    std::printf("motion matching: %d frames of %s (%s split%s)\n", a.o.match->num_frames(), a.match_motions.c_str(),
                a.match_split.c_str(), a.match_build.mirror ? ", with mirrors" : "");
  } else if (a.o.match_samples > 0) {
    throw Error("eval infiller: --match-samples needs --match-motions DIR");
  }
  std::shared_ptr<const nn::ConvAe> convae;
  if (a.convae != "none") {
    convae = std::make_shared<const nn::ConvAe>(nn::ConvAe::Load(ResolveWeightsPath(a.convae, "--convae", "glamr eval infiller")));
    a.o.extra_methods.emplace_back("ConvAE (Kaufmann et al. 2020)", [convae](const Eigen::MatrixXd& pose, const std::vector<bool>& vis) {
      return nn::InfillConvAe(*convae, pose, vis);
    });
  }
  const std::vector<MotionClip> clips = LoadLibrarySplit(a.motions, a.split);
  if (a.latent_diagnosis > 0) {
    // How much the decoder uses z: on the training occlusions and on the windows the sliding
    // inference runs (docs/infiller.md, "Why the samples collapse").
    nn::InfillerTrainOptions to;
    to.seed = a.o.seed;
    std::string text = "# Latent diagnosis of " + a.model + " on the " + a.split + " split\n\n";
    for (int inference : {0, 1}) {
      to.inference_mask_prob = inference;
      const nn::LatentDiagnosis d = nn::DiagnoseInfillerLatent(inf, clips, to, a.latent_diagnosis, a.o.num_samples);
      text += std::string(inference ? "## Windows of the sliding inference (gaps 5-200 frames in 300)\n\n"
                                    : "## Training occlusions (U[10, 40] frames after the context)\n\n") +
              nn::LatentDiagnosisText(d) + "\n";
    }
    std::printf("%s", text.c_str());
    AtomicWriteFile(a.out + "_latent.md", text);
    std::printf("wrote %s_latent.md\n", a.out.c_str());
    return 0;
  }
  std::vector<std::pair<std::string, eval::InfillerEvalResult>> rows;
  if (!a.sweep) {
    const eval::InfillerEvalResult r = eval::EvaluateInfiller(inf, clips, a.o);
    const std::string label = "gap " + std::to_string(a.o.min_gap) + "-" + std::to_string(a.o.max_gap);
    Print(r, label, a.o.occlusions_per_window);
    rows.emplace_back(label, r);
  } else {
    std::vector<std::pair<int, eval::InfillerEvalResult>> sweep;
    for (int gap : {5, 15, 30, 60, 120, 200, 300}) {
      eval::InfillerEvalOptions o = a.o;
      o.min_gap = o.max_gap = gap;
      const eval::InfillerEvalResult r = eval::EvaluateInfiller(inf, clips, o);
      const std::string label = "gap " + std::to_string(gap);
      Print(r, label, a.o.occlusions_per_window);
      rows.emplace_back(label, r);
      sweep.emplace_back(gap, r);
    }
    eval::WriteGapSweepPlot(sweep, a.out + "_sweep.png");
    eval::WriteGapSweepPlot(sweep, a.out + "_sweep_speed.png", [](const eval::InfillerMethodScore& m) { return m.speed_ratio; },
                            "mean joint speed of infilled frames / truth's vs occlusion length (frames)");
    eval::WriteGapSweepPlot(sweep, a.out + "_sweep_apd.png", [](const eval::InfillerMethodScore& m) { return m.apd_mm; },
                            "APD of the samples (mm) vs occlusion length (frames)");
    std::printf("wrote %s_sweep.png, %s_sweep_speed.png, %s_sweep_apd.png\n", a.out.c_str(), a.out.c_str(), a.out.c_str());
  }
  const eval::MetricTable t = eval::InfillerEvalTable(
      rows, "Motion infilling on the " + a.split + " split of " + a.motions + " (model " + a.model + ")", a.o.fid_reference.get());
  eval::WriteTable(t, a.out);
  std::printf("wrote %s.md, %s.csv, %s.json\n", a.out.c_str(), a.out.c_str(), a.out.c_str());
  return 0;
}

}  // namespace

void RegisterEvalInfillerCommands(CLI::App& app);
const CommandRegistrar kRegisterEvalInfiller(70, RegisterEvalInfillerCommands);

void RegisterEvalInfillerCommands(CLI::App& app) {
  CLI::App* ev = GetOrAddGroup(app, "eval", "Evaluate stages and benchmarks");
  auto a = std::make_shared<EvalInfillerArgs>();
  CLI::App* c = ev->add_subcommand("infiller", "Stress-test the motion infiller against slerp and last pose");
  c->add_option("--motions", a->motions, "Motion library folder (index.json)")->required();
  c->add_option("--split", a->split, "Library split to evaluate on")->capture_default_str();
  c->add_option("--model", a->model, "Infiller weights")->capture_default_str();
  c->add_option("--out", a->out, "Output stem: writes STEM.md, STEM.csv, STEM.json (and STEM_sweep.png)")->capture_default_str();
  c->add_option("--window", a->o.window_frames, "Frames per evaluated window")->capture_default_str()->check(AtLeast(2));
  c->add_option("--min-gap", a->o.min_gap, "Shortest occlusion, frames")->capture_default_str()->check(AtLeast(1));
  c->add_option("--max-gap", a->o.max_gap, "Longest occlusion, frames")->capture_default_str()->check(AtLeast(1));
  c->add_option("--samples", a->o.num_samples, "Samples for best-of-N")->capture_default_str()->check(AtLeast(1));
  c->add_option("--seed", a->o.seed, "Seed of occlusions and samples")->capture_default_str();
  c->add_option("--temperature", a->o.temperature, "Scale of the prior's standard deviation when sampling")
      ->capture_default_str()->check(NonNegativeValue());
  c->add_flag("--bidirectional,!--one-way", a->o.bidirectional,
              "Blend a forward and a time-reversed pass across every gap (the default; --one-way: the forward pass only)");
  c->add_option("--blend", a->o.blend, "How the two passes meet in a gap: best-match (switch where they agree) or linear")
      ->transform(CLI::CheckedTransformer(std::map<std::string, nn::InfillOptions::Blend>{
                      {"best-match", nn::InfillOptions::Blend::kBestMatch}, {"linear", nn::InfillOptions::Blend::kLinear}}))
      ->default_str("best-match");
  c->add_option("--coarse-model", a->coarse,
                "Coarse infiller for long gaps (`glamr train infiller --frame-step`): fills the sequence at one frame in "
                "--coarse-step first, and its frames inside gaps of at least --coarse-min-gap frames become keyframes");
  c->add_option("--coarse-step", a->o.coarse_step, "Frame step of --coarse-model (0: the one its training recorded)")
      ->capture_default_str()->check(AtLeast(0));
  c->add_option("--coarse-min-gap", a->o.coarse_min_gap, "Shortest gap given keyframes by --coarse-model, frames")
      ->capture_default_str()->check(AtLeast(1));
  c->add_option("--match-motions", a->match_motions,
                "Motion library to match gaps against (src/motion/motion_match.h): the last --match-samples samples fill "
                "each gap with the library motion whose poses best match its visible ends");
  c->add_option("--match-split", a->match_split, "Split of --match-motions matched against")->capture_default_str();
  c->add_option("--match-samples", a->o.match_samples, "Samples taken from motion matching (of --samples)")
      ->capture_default_str()->check(AtLeast(0));
  c->add_option("--match-feature", a->match_build.feature, "Pose feature matched: joints (positions) or rotations")
      ->transform(CLI::CheckedTransformer(std::map<std::string, MotionMatchBuildOptions::Feature>{
                      {"joints", MotionMatchBuildOptions::Feature::kJoints}, {"rotations", MotionMatchBuildOptions::Feature::kRotations}}))
      ->default_str("joints");
  c->add_option("--match-dims", a->match_build.feature_dims, "Principal components of the matched feature")
      ->capture_default_str()->check(AtLeast(1));
  c->add_option("--match-warps", a->o.match_options.warps, "Speed factors of the library motion tried")
      ->capture_default_str()->check(CLI::PositiveNumber);
  c->add_option("--match-context", a->o.match_options.context_offsets,
                "Context frames matched on each side of a gap, as offsets from the frame next to it")
      ->capture_default_str()->check(AtLeast(0));
  c->add_flag("--match-body-parts", a->o.match_options.body_parts,
              "Match the legs and the rest of the body each on their own (a walk may carry arms from another clip)");
  c->add_option("--match-pool", a->o.match_options.pool,
                "0: the best matches; more: the k-medoids of this many best matches (one sample per kind of motion)")
      ->capture_default_str()->check(AtLeast(0));
  c->add_option("--match-split-min-gap", a->o.match_options.split_min_gap,
                "Gaps of at least this many frames may also be filled in two parts, a continuation of the frames before "
                "and a lead-in to those after, switching where they agree (0: never)")
      ->capture_default_str()->check(AtLeast(0));
  c->add_option("--match-split-candidates", a->o.match_options.split_candidates, "Candidates of each part of a two-part fill")
      ->capture_default_str()->check(AtLeast(1));
  c->add_option("--match-split-weight", a->o.match_options.split_weight,
                "Weight of the squared pose distance at a two-part fill's switch, in context terms")
      ->capture_default_str()->check(NonNegativeValue());
  c->add_option("--match-relative", a->o.match_options.relative_context,
                "More than 0: re-rank matches on the context's motion relative to the frame next to the gap, plus this "
                "weight times the distance there")
      ->capture_default_str()->check(NonNegativeValue());
  c->add_option("--match-separation", a->o.match_options.min_separation,
                "Frames between two matches of one library sequence")->capture_default_str()->check(AtLeast(1));
  c->add_option("--occlusions", a->o.occlusions_per_window,
                "Occlusions per window, each seeded and scored separately (1: the protocol)")
      ->capture_default_str()->check(AtLeast(1));
  c->add_option("--max-windows", a->o.max_windows, "Stop after this many windows (0: all)")->capture_default_str()->check(AtLeast(0));
  c->add_option("--threads", a->threads, "LibTorch threads of the ConvAE baseline (the infiller runs torch-free on one thread)")->capture_default_str()->check(AtLeast(1));
  c->add_option("--fid-reference", a->fid_reference,
                "FID reference statistics (`glamr eval fid-reference`); relative paths are also looked up in the source tree")
      ->capture_default_str();
  c->add_option("--convae", a->convae, "ConvAE weights scored beside the infiller (`glamr train convae`), or none")
      ->capture_default_str();
  c->add_option("--latent-diagnosis", a->latent_diagnosis,
                "Instead of the stress test: decode N seeded windows of the split with the posterior mean, posterior "
                "samples, the prior mean and prior samples (--samples) and compare error, speed and diversity")
      ->capture_default_str()->check(AtLeast(0));
  c->add_flag("--sweep", a->sweep, "Repeat for gap lengths 5, 15, 30, 60, 120, 200, 300 and plot");
  c->callback([a]() { Run(*a); });
}

}  // namespace glamr::cli

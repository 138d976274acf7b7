// `glamr synth SPEC --out DIR`: builds benchmark sequences.
#include <cstdio>
#include <memory>

#include "src/cli/options.h"
#include "src/cli/registry.h"
#include "src/core/error.h"
#include "synth/spec.h"
#include "synth/synth.h"

namespace glamr::cli {
namespace {

struct SynthArgs {
  std::string spec, out, shard, mocap;
  int sequences = -1;
  long long seed = -1;
  bool quiet = false, force = false;
};

void RunSynthCommand(const SynthArgs& a) {
  synth::SynthSpec spec = synth::LoadSynthSpec(a.spec, a.mocap);
  synth::SynthOptions o;
  o.out_dir = a.out;
  o.sequences = a.sequences;
  o.quiet = a.quiet;
  o.force = a.force;
  if (a.seed >= 0) {
    o.override_seed = true;
    o.seed = static_cast<uint64_t>(a.seed);
  }
  if (!a.shard.empty()) {
    const size_t slash = a.shard.find('/');
    char* e1 = nullptr;
    char* e2 = nullptr;
    if (slash != std::string::npos) {
      o.shard_index = static_cast<int>(std::strtol(a.shard.c_str(), &e1, 10));
      o.shard_count = static_cast<int>(std::strtol(a.shard.c_str() + slash + 1, &e2, 10));
    }
    if (slash == std::string::npos || e1 != a.shard.c_str() + slash || *e2 != '\0')
      throw MakeError("--shard '", a.shard, "': expected I/N, e.g. 0/4");
  }
  const auto reports = synth::RunSynth(spec, o);
  const auto& es = spec.estimates;
  std::printf("configured estimate noise: joint rotation %.1f deg/axis, root rotation %.1f deg/axis, depth %.1f%% at %.1f m, shape %.2f\n",
              es.joint_rot_deg, es.root_rot_deg, 100 * es.depth_rel, es.depth_ref_m, es.shape_sigma);
  for (const auto& r : reports) {
    if (r.skipped) {
      std::printf("%s: complete, skipped\n", r.dir.c_str());
      continue;
    }
    const auto& e = r.errors;
    std::printf("%s: %d frames in %.1f s, visible %.0f%%; estimates on %d visible person-frames: MPJPE %.1f mm, "
                "PA-MPJPE %.1f mm, root depth %.1f%% rms, root rotation %.1f deg rms, joint rotation %.1f deg/axis rms\n",
                r.dir.c_str(), spec.frames, r.seconds, 100 * r.visible_fraction, e.frames, e.mpjpe_mm, e.pa_mpjpe_mm,
                100 * e.root_depth_rel, e.root_rot_deg, e.joint_rot_axis_deg);
  }
}

void RegisterSynthCommands(CLI::App& app) {
  auto a = std::make_shared<SynthArgs>();
  CLI::App* c = app.add_subcommand("synth", "Build Dynamic-Human3.6M-style occlusion benchmarks from a YAML spec");
  c->add_option("SPEC", a->spec, "Benchmark spec (YAML; presets in scenes/)")->required();
  c->add_option("--out", a->out, "Output folder (one seq_NNNN folder per sequence)")->required();
  c->add_option("--sequences", a->sequences, "Number of sequences (default: the spec's)")->check(AtLeast(1));
  c->add_option("--shard", a->shard, "Build only sequences i with i % N == I, given as I/N");
  c->add_option("--seed", a->seed, "Override the spec's seed");
  c->add_option("--mocap", a->mocap, "Motion library (glamr motion import output) for people with motion 'auto'");
  c->add_flag("--quiet", a->quiet, "No progress bar");
  c->add_flag("--force", a->force, "Delete and regenerate sequences of --out made from another spec or seed");
  c->callback([a] { RunSynthCommand(*a); });
}

const CommandRegistrar kRegisterSynth(30, RegisterSynthCommands);

}  // namespace
}  // namespace glamr::cli

// `glamr motion import|stats|preview|procedural`.
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>

#include "src/cli/registry.h"
#include "src/core/error.h"
#include "src/motion/asf_amc.h"
#include "src/motion/bvh.h"
#include "src/motion/clip_io.h"
#include "src/motion/import.h"
#include "src/motion/library.h"
#include "src/motion/preview.h"
#include "src/motion/procedural.h"

namespace glamr::cli {
namespace {

struct ImportArgs {
  std::vector<std::string> sources;
  std::string out, mapping, licence;
  uint64_t seed = 0;
  double val = 0.1, test = 0.1;
  bool verbose = false;
};

int RunImport(const ImportArgs& a) {
  ImportOptions o;
  o.sources = a.sources;
  o.out_dir = a.out;
  o.mapping_yaml = a.mapping;
  o.licence = a.licence;
  o.split.seed = a.seed;
  o.split.val_fraction = a.val;
  o.split.test_fraction = a.test;
  o.verbose = a.verbose;
  const ImportSummary s = ImportMotionLibrary(o);
  PrintImportSummary(s);
  std::printf("wrote %s/index.json and %s/quality.tsv\n", a.out.c_str(), a.out.c_str());
  if (s.failures() > 0) {
    std::fprintf(stderr, "glamr: error: %d of %zu files failed to import (see the messages above)\n", s.failures(), s.clips.size());
    return 1;
  }
  return 0;
}

int RunStats(const std::string& dir) {
  const std::vector<LibraryEntry> entries = ReadLibraryIndex(dir);
  struct Acc {
    int clips = 0;
    int64_t frames = 0;
    double minutes = 0;
  };
  std::map<std::pair<std::string, std::string>, Acc> by;
  std::map<std::string, Acc> split;
  Acc total;
  for (const LibraryEntry& e : entries) {
    for (Acc* a : {&by[{SourceGroup(e.source), e.licence}], &split[e.split], &total}) {
      ++a->clips;
      a->frames += e.frames;
      a->minutes += e.frames / e.fps / 60.0;
    }
  }
  std::printf("%-14s %-14s %6s %9s %10s\n", "source", "licence", "clips", "minutes", "frames");
  for (const auto& [k, a] : by)
    std::printf("%-14s %-14s %6d %9.1f %10lld\n", k.first.c_str(), k.second.c_str(), a.clips, a.minutes, static_cast<long long>(a.frames));
  std::printf("%-14s %-14s %6d %9.1f %10lld\n", "total", "", total.clips, total.minutes, static_cast<long long>(total.frames));
  for (const auto& [k, a] : split)
    std::printf("split %-8s %6d clips %9.1f minutes %10lld frames\n", k.c_str(), a.clips, a.minutes, static_cast<long long>(a.frames));
  return 0;
}

struct PreviewArgs {
  std::string clip, out, mapping;
  int frames = 8;
};

int RunPreview(const PreviewArgs& a) {
  std::vector<MotionSourceFile> files = FindMotionFiles({a.clip});
  const MotionSourceFile& f = files.at(0);
  if (f.kind == "amass") throw MakeError(a.clip, ": preview needs a source skeleton (a .bvh or .amc file)");
  const SourceMotion m = f.kind == "bvh" ? ReadBvh(f.path) : ReadAsfAmc(f.asf, f.path);
  SkeletonMapping user;
  if (!a.mapping.empty()) user = LoadMappingYaml(a.mapping);
  const SkeletonMapping& map = a.mapping.empty() ? DetectMapping(m) : user;
  const RetargetResult r = Retarget(m, map);
  PreviewOptions po;
  po.frames = a.frames;
  WritePreviewStrip(r, m, a.out, po);
  const std::string flag = RetargetFlag(r.quality);
  std::printf("wrote %s: %d frames of %s (%s), worst-bone p95 %.2f deg, inexact-bone mean %.2f deg (%d bones), foot median "
              "|z| %.1f mm%s%s\n",
              a.out.c_str(), std::min(a.frames, r.clip.num_frames()), a.clip.c_str(), map.skeleton.c_str(),
              r.quality.worst_bone_p95_deg, r.quality.inexact_bone_mean_deg, r.quality.inexact_bones,
              1000 * r.quality.foot_median_abs_m, flag.empty() ? "" : "; FLAGGED: ", flag.c_str());
  return 0;
}

}  // namespace

void RegisterMotionCommands(CLI::App& app);
const CommandRegistrar kRegisterMotion(30, RegisterMotionCommands);

void RegisterMotionCommands(CLI::App& app) {
  CLI::App* motion = app.add_subcommand("motion", "Motion capture: import into a motion library, statistics, previews, procedural clips");
  motion->require_subcommand(1);

  auto ia = std::make_shared<ImportArgs>();
  CLI::App* imp = motion->add_subcommand("import", "Read BVH, ASF/AMC and AMASS files, retarget them onto SMPL and write a motion library");
  imp->add_option("SRC", ia->sources, "Motion files or folders (searched recursively)")->required();
  imp->add_option("--out", ia->out, "Library folder to write")->required();
  imp->add_option("--mapping", ia->mapping, "YAML joint mapping for a skeleton without a built-in table");
  imp->add_option("--licence", ia->licence, "Licence tag for files whose source the importer does not know");
  imp->add_option("--seed", ia->seed, "Seed of the train/val/test split (by source file)")->capture_default_str();
  imp->add_option("--val", ia->val, "Fraction of files in the val split")->capture_default_str();
  imp->add_option("--test", ia->test, "Fraction of files in the test split")->capture_default_str();
  imp->add_flag("-v,--verbose", ia->verbose, "Print one line per clip with its quality numbers");
  imp->callback([ia] {
    if (RunImport(*ia) != 0) throw CLI::RuntimeError(1);
  });

  auto dir = std::make_shared<std::string>();
  CLI::App* st = motion->add_subcommand("stats", "Clips, minutes and frames of a motion library per source, licence and split");
  st->add_option("DIR", *dir, "Library folder (with index.json)")->required();
  st->callback([dir] { RunStats(*dir); });

  auto pa = std::make_shared<PreviewArgs>();
  CLI::App* pv = motion->add_subcommand("preview", "Filmstrip PNG of a source clip's skeleton next to its retargeted SMPL joints");
  pv->add_option("CLIP", pa->clip, "A .bvh(.gz) or .amc(.gz) file")->required();
  pv->add_option("--out", pa->out, "PNG to write")->required();
  pv->add_option("--frames", pa->frames, "Number of panels")->capture_default_str();
  pv->add_option("--mapping", pa->mapping, "YAML joint mapping for a skeleton without a built-in table");
  pv->callback([pa] { RunPreview(*pa); });

  auto po = std::make_shared<ProceduralMotionOptions>();
  auto pout = std::make_shared<std::string>();
  CLI::App* pr = motion->add_subcommand("procedural", "Write a procedural walking/jogging clip (.npz)");
  pr->add_option("--out", *pout, "Clip .npz to write")->required();
  pr->add_option("--seed", po->seed, "Seed")->capture_default_str();
  pr->add_option("--duration", po->duration_s, "Seconds")->capture_default_str();
  pr->add_option("--gait", po->gait, "walk, jog or mixed")->capture_default_str();
  pr->callback([po, pout] {
    const MotionClip c = ProceduralMotion(*po);
    WriteClipNpz(c, *pout);
    std::printf("wrote %s: %d frames at %.0f fps (%s)\n", pout->c_str(), c.num_frames(), c.fps, c.name.c_str());
  });
}

}  // namespace glamr::cli

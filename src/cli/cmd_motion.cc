// `glamr motion import|stats|procedural|stitch|index` (`motion preview`, which needs OpenCV, is in
// cmd_motion_preview.cc so that the launcher can serve these without it).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>

#include "src/body/default_body.h"
#include "src/cli/options.h"
#include "src/cli/cli_groups.h"
#include "src/cli/registry.h"
#include "src/core/error.h"
#include "src/core/npy.h"
#include "src/motion/clip_io.h"
#include "src/motion/gait_stats.h"
#include "src/motion/import.h"
#include "src/motion/library.h"
#include "src/motion/procedural.h"
#include "src/motion/stitch.h"

namespace glamr::cli {
namespace {

struct ImportArgs {
  std::vector<std::string> sources;
  std::string out, mapping, licence;
  uint64_t seed = 0;
  double val = 0.1, test = 0.1;
  bool verbose = false, merge = false, force = false;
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
  if (a.merge && a.force) throw Error("motion import: --merge and --force exclude each other");
  if (a.merge) o.existing = ImportOptions::Existing::kMerge;
  if (a.force) o.existing = ImportOptions::Existing::kReplace;
  const ImportSummary s = ImportMotionLibrary(o);
  PrintImportSummary(s);
  std::printf("wrote %s/index.json and %s/quality.tsv\n", a.out.c_str(), a.out.c_str());
  if (s.failures() > 0) {
    std::fprintf(stderr, "glamr: error: %d of %zu files failed to import (see the messages above)\n", s.failures(), s.clips.size());
    return 1;
  }
  return 0;
}

void PrintGaitHeader() {
  std::printf("%-44s %6s %7s %8s %9s %9s %9s %6s %7s\n", "clip", "frames", "speed", "ankle", "turn", "turn p99", "heading", "steps",
              "step");
  std::printf("%-44s %6s %7s %8s %9s %9s %9s %6s %7s\n", "", "", "m/s", "m/s", "deg/s", "deg/s", "deg", "", "m");
}

void PrintGaitRow(const std::string& name, const GaitStats& g) {
  std::printf("%-44s %6d %7.2f %8.3f %9.1f %9.1f %9.0f %6d %7.2f\n", name.c_str(), g.frames, g.root_speed_mean_mps,
              g.lower_ankle_speed_median_mps, g.turn_rate_mean_deg_s, g.turn_rate_p99_deg_s, g.heading_change_deg, g.steps,
              g.step_length_median_m);
}

// Medians over clips of each gait number (the row of a group).
GaitStats MedianGait(std::vector<GaitStats> v) {
  GaitStats m;
  if (v.empty()) return m;
  auto med = [&](auto field) {
    std::vector<double> x;
    for (const GaitStats& g : v) x.push_back(static_cast<double>(g.*field));
    std::sort(x.begin(), x.end());
    return x[x.size() / 2];
  };
  m.frames = static_cast<int>(med(&GaitStats::frames));
  m.root_speed_mean_mps = med(&GaitStats::root_speed_mean_mps);
  m.lower_ankle_speed_median_mps = med(&GaitStats::lower_ankle_speed_median_mps);
  m.turn_rate_mean_deg_s = med(&GaitStats::turn_rate_mean_deg_s);
  m.turn_rate_p99_deg_s = med(&GaitStats::turn_rate_p99_deg_s);
  m.heading_change_deg = med(&GaitStats::heading_change_deg);
  m.steps = static_cast<int>(med(&GaitStats::steps));
  m.step_length_median_m = med(&GaitStats::step_length_median_m);
  return m;
}

void RunLibraryStats(const std::string& dir, bool per_clip) {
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
  if (!per_clip) return;
  // Gait numbers per clip and, per source group and split, their medians over clips.
  std::printf("\n");
  PrintGaitHeader();
  std::map<std::string, std::vector<GaitStats>> groups;
  for (const LibraryEntry& e : entries) {
    const GaitStats g = MeasureGait(ReadClipNpz((std::filesystem::path(dir) / e.file).string()), DefaultBodyModel());
    PrintGaitRow(e.name, g);
    groups["median " + SourceGroup(e.source) + " " + e.split].push_back(g);
  }
  for (const auto& [k, v] : groups) PrintGaitRow(k + " (" + std::to_string(v.size()) + ")", MedianGait(v));
}

// Gait numbers of every person of a benchmark sequence (gt.npz joints_world).
void SequenceGait(const std::string& seq_dir, const std::string& label) {
  const std::string gt = (std::filesystem::path(seq_dir) / "gt.npz").string();
  NpzReader r(gt);
  const NdArray j = r.Get("joints_world");
  if (j.ndim() != 4 || j.shape[2] != kNumJoints || j.shape[3] != 3)
    throw MakeError(gt, ": joints_world has shape ", j.ShapeString(), ", expected (P, T, 24, 3)");
  const double fps = r.Has("fps") ? r.Get("fps").As<double>().at(0) : 30.0;
  const std::vector<double> v = j.As<double>();
  const int64_t P = j.shape[0], T = j.shape[1];
  for (int64_t p = 0; p < P; ++p) {
    std::vector<JointMat> frames(static_cast<size_t>(T));
    for (int64_t t = 0; t < T; ++t)
      for (int k = 0; k < kNumJoints; ++k)
        for (int c = 0; c < 3; ++c) frames[t](k, c) = v[static_cast<size_t>(((p * T + t) * kNumJoints + k) * 3 + c)];
    PrintGaitRow(label + (P > 1 ? " person " + std::to_string(p) : ""), MeasureGait(frames, fps));
  }
}

int RunStats(const std::vector<std::string>& paths, bool per_clip) {
  namespace fs = std::filesystem;
  bool header = false;  // one gait table header for all clips and benchmarks
  auto print_header = [&] {
    if (!header) PrintGaitHeader();
    header = true;
  };
  for (const std::string& path : paths) {
    if (!fs::exists(path)) throw MakeError(path, ": no such file or folder");
    if (fs::is_directory(path) && fs::exists(fs::path(path) / "index.json")) {
      RunLibraryStats(path, per_clip);
    } else if (fs::is_directory(path) && fs::exists(fs::path(path) / "gt.npz")) {
      print_header();
      SequenceGait(path, fs::path(path).filename().string());
    } else if (fs::is_directory(path)) {
      std::vector<std::string> seqs;
      for (const auto& e : fs::directory_iterator(path))
        if (e.is_directory() && fs::exists(e.path() / "gt.npz")) seqs.push_back(e.path().string());
      if (seqs.empty()) throw MakeError(path, ": neither a motion library (index.json) nor a benchmark (seq_*/gt.npz)");
      std::sort(seqs.begin(), seqs.end());
      print_header();
      for (const std::string& s : seqs) SequenceGait(s, fs::path(s).filename().string());
    } else {
      const MotionClip c = ReadClipNpz(path);
      print_header();
      PrintGaitRow(c.name.empty() ? path : c.name, MeasureGait(c, DefaultBodyModel()));
    }
  }
  return 0;
}

struct StitchArgs {
  std::vector<std::string> clips;
  std::string out, turns;
  StitchOptions options;
};

int RunStitch(const StitchArgs& a) {
  std::vector<MotionClip> parts;
  for (const std::string& c : a.clips) parts.push_back(ReadClipNpz(c));
  StitchOptions o = a.options;
  for (size_t p = 0; !a.turns.empty() && p != std::string::npos;) {
    const size_t q = a.turns.find(',', p);
    const std::string item = a.turns.substr(p, q == std::string::npos ? std::string::npos : q - p);
    try {
      o.turns_deg.push_back(std::stod(item));
    } catch (const std::exception&) {
      throw MakeError("--turns: '", item, "' is not a number of degrees");
    }
    p = q == std::string::npos ? q : q + 1;
  }
  const MotionClip c = StitchClips(parts, o);
  WriteClipNpz(c, a.out);
  std::printf("wrote %s: %d frames (%.1f s) from %zu clips (%s, licence %s)\n", a.out.c_str(), c.num_frames(), c.duration_s(), parts.size(),
              c.name.c_str(), c.licence.c_str());
  return 0;
}

// index.json for a folder of clip files (all in one split), e.g. scenes/motion.
int RunIndex(const std::string& dir, const std::string& split) {
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".npz") files.push_back(fs::relative(e.path(), dir).generic_string());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw MakeError(dir, ": no clip .npz files");
  std::vector<LibraryEntry> entries;
  for (const std::string& f : files) {
    const MotionClip c = ReadClipNpz((fs::path(dir) / f).string());
    LibraryEntry e;
    e.file = f, e.name = c.name, e.source = c.source, e.licence = c.licence, e.skeleton = c.skeleton, e.split = split;
    e.frames = c.num_frames(), e.fps = c.fps;
    entries.push_back(e);
  }
  WriteLibraryIndex(dir, entries, 0);
  std::printf("wrote %s/index.json: %zu clips in split %s\n", dir.c_str(), entries.size(), split.c_str());
  return 0;
}

}  // namespace

void RegisterMotionCommands(CLI::App& app);
const CommandRegistrar kRegisterMotion(30, RegisterMotionCommands);

void RegisterMotionCommands(CLI::App& app) {
  CLI::App* motion = GetOrAddGroup(app, "motion", "Motion capture: import into a motion library, statistics, previews, procedural clips");

  auto ia = std::make_shared<ImportArgs>();
  CLI::App* imp = motion->add_subcommand("import", "Read BVH, ASF/AMC and AMASS files, retarget them onto SMPL and write a motion library");
  imp->add_option("SRC", ia->sources, "Motion files or folders (searched recursively)")->required();
  imp->add_option("--out", ia->out, "Library folder to write")->required();
  imp->add_option("--mapping", ia->mapping, "YAML joint mapping for a skeleton without a built-in table");
  imp->add_option("--licence", ia->licence, "Licence tag for files whose source the importer does not know");
  imp->add_option("--seed", ia->seed, "Seed of the train/val/test split (by source file)")->capture_default_str();
  imp->add_option("--val", ia->val, "Fraction of files in the val split")->capture_default_str()->check(FractionValidator());
  imp->add_option("--test", ia->test, "Fraction of files in the test split")->capture_default_str()->check(FractionValidator());
  imp->add_flag("--merge", ia->merge, "Add to the library already in --out (same --seed) instead of refusing");
  imp->add_flag("--force", ia->force, "Replace the library already in --out (its clips are deleted)");
  imp->add_flag("-v,--verbose", ia->verbose, "Print one line per clip with its quality numbers");
  imp->callback([ia] {
    if (RunImport(*ia) != 0) throw CLI::RuntimeError(1);
  });

  auto paths = std::make_shared<std::vector<std::string>>();
  auto per_clip = std::make_shared<bool>(false);
  CLI::App* st = motion->add_subcommand(
      "stats", "A motion library's clips, minutes and frames per source, licence and split; gait numbers (speed, foot sliding, turn rate, "
               "steps) of clips and benchmarks");
  st->add_option("PATH", *paths, "Library folder (index.json), clip .npz, benchmark folder (seq_*/gt.npz) or sequence folder")->required();
  st->add_flag("--gait", *per_clip, "Libraries: also the gait numbers of every clip and their medians per source and split");
  st->callback([paths, per_clip] { RunStats(*paths, *per_clip); });

  auto sa = std::make_shared<StitchArgs>();
  CLI::App* sc = motion->add_subcommand("stitch", "Join clips into one: each continues where the previous ends, turned, cross-faded where the legs agree");
  sc->add_option("CLIP", sa->clips, "Clip .npz files, in order")->required();
  sc->add_option("--out", sa->out, "Clip .npz to write")->required();
  sc->add_option("--turns", sa->turns, "Heading change at each joint, degrees (comma-separated, one fewer than clips; + = left)");
  sc->add_option("--blend", sa->options.blend_s, "Cross-fade seconds")->capture_default_str();
  sc->add_option("--search", sa->options.search_s, "How far into each next clip the cross-fade may start, seconds")->capture_default_str();
  sc->add_option("--name", sa->options.name, "Name of the result");
  sc->add_option("--source", sa->options.source, "Source of the result (e.g. the files it was made from)");
  sc->add_option("--licence", sa->options.licence, "Licence tag of the result");
  sc->callback([sa] { RunStitch(*sa); });

  auto idir = std::make_shared<std::string>();
  auto isplit = std::make_shared<std::string>("test");
  CLI::App* ix = motion->add_subcommand("index", "Write index.json for a folder of clip .npz files (a motion library in one split)");
  ix->add_option("DIR", *idir, "Folder of clips")->required();
  ix->add_option("--split", *isplit, "Split of every clip")->capture_default_str();
  ix->callback([idir, isplit] { RunIndex(*idir, *isplit); });

  auto po = std::make_shared<ProceduralMotionOptions>();
  auto pout = std::make_shared<std::string>();
  CLI::App* pr = motion->add_subcommand("procedural", "Write a procedural walking/jogging clip (.npz)");
  pr->add_option("--out", *pout, "Clip .npz to write")->required();
  pr->add_option("--seed", po->seed, "Seed")->capture_default_str();
  pr->add_option("--duration", po->duration_s, "Seconds")->capture_default_str()->check(Between(0.001, 3600));
  pr->add_option("--gait", po->gait, "walk, jog or mixed")->capture_default_str();
  pr->add_option("--speed-scale", po->speed_scale, "Scales the preferred speed")->capture_default_str()->check(PositiveValue());
  pr->add_option("--max-turn-rate", po->max_turn_rate_deg_s, "Peak turn rate, deg/s")->capture_default_str()->check(PositiveValue());
  pr->add_option("--area-radius", po->area_radius_m, "Stay inside a circle of this radius (m) around the start (0 = unbounded)")
      ->capture_default_str()
      ->check(NonNegativeValue());
  pr->callback([po, pout] {
    po->area_x_m = po->start_x_m, po->area_y_m = po->start_y_m;
    const MotionClip c = ProceduralMotion(*po);
    WriteClipNpz(c, *pout);
    std::printf("wrote %s: %d frames at %.0f fps (%s)\n", pout->c_str(), c.num_frames(), c.fps, c.name.c_str());
  });
}

}  // namespace glamr::cli

#include "src/motion/import.h"

#include "src/core/config.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/npy.h"
#include "src/core/progress.h"
#include "src/motion/amass.h"
#include "src/motion/asf_amc.h"
#include "src/motion/bvh.h"
#include "src/body/default_body.h"
#include "src/motion/foot_ground.h"

namespace glamr {
namespace fs = std::filesystem;

namespace {

bool EndsWith(const std::string& s, const std::string& e) { return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0; }

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string KindOf(const std::string& name) {
  const std::string n = Lower(name);
  if (EndsWith(n, ".bvh") || EndsWith(n, ".bvh.gz")) return "bvh";
  if (EndsWith(n, ".amc") || EndsWith(n, ".amc.gz")) return "amc";
  if (EndsWith(n, ".npz")) return "amass";
  return "";
}

std::string StripExt(const std::string& rel) {
  std::string s = rel;
  for (const char* e : {".gz", ".bvh", ".amc", ".npz", ".BVH", ".AMC"})
    if (EndsWith(s, e)) s.resize(s.size() - std::string(e).size());
  return s;
}

std::string PairAsf(const fs::path& amc) {
  std::vector<fs::path> asfs;
  for (const auto& e : fs::directory_iterator(amc.parent_path())) {
    const std::string n = Lower(e.path().filename().string());
    if (e.is_regular_file() && (EndsWith(n, ".asf") || EndsWith(n, ".asf.gz"))) asfs.push_back(e.path());
  }
  std::sort(asfs.begin(), asfs.end());
  if (asfs.size() == 1) return asfs[0].string();
  const std::string stem = amc.filename().string();
  std::string best;
  size_t best_len = 0;
  for (const fs::path& a : asfs) {
    std::string s = a.filename().string();
    for (const char* e : {".gz", ".asf", ".ASF"})
      if (EndsWith(s, e)) s.resize(s.size() - std::string(e).size());
    if (s.size() > best_len && stem.compare(0, s.size(), s) == 0) {
      best = a.string();
      best_len = s.size();
    }
  }
  // No match: point at the skeleton the AMC would need, so the reader reports it missing.
  return best.empty() ? (amc.parent_path() / (StripExt(stem) + ".asf")).string() : best;
}

}  // namespace

std::vector<MotionSourceFile> FindMotionFiles(const std::vector<std::string>& sources) {
  std::vector<MotionSourceFile> out;
  for (const std::string& src : sources) {
    const fs::path root(src);
    if (!fs::exists(root)) throw MakeError(src, ": no such file or folder");
    if (fs::is_regular_file(root)) {
      MotionSourceFile f{root.string(), root.filename().string(), KindOf(root.filename().string()), ""};
      if (f.kind.empty()) throw MakeError(src, ": not a motion file (.bvh, .bvh.gz, .amc, .amc.gz or AMASS .npz)");
      if (f.kind == "amc") f.asf = PairAsf(root);
      out.push_back(f);
      continue;
    }
    std::string prefix = fs::weakly_canonical(root).filename().string();
    std::vector<MotionSourceFile> found;
    for (const auto& e : fs::recursive_directory_iterator(root)) {
      if (!e.is_regular_file()) continue;
      const std::string kind = KindOf(e.path().filename().string());
      if (kind.empty()) continue;
      MotionSourceFile f{e.path().string(), prefix + "/" + fs::relative(e.path(), root).generic_string(), kind, ""};
      if (kind == "amc") f.asf = PairAsf(e.path());
      found.push_back(f);
    }
    std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.rel < b.rel; });
    out.insert(out.end(), found.begin(), found.end());
  }
  return out;
}

std::string SourceGroup(const std::string& rel) {
  std::vector<std::string> parts;
  std::stringstream ss(rel);
  for (std::string p; std::getline(ss, p, '/');) parts.push_back(p);
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    const std::string l = Lower(parts[i]);
    if (l == "cmu" && i + 2 < parts.size()) return "cmu/" + parts[i + 1];
    if (l == "hdm05" || l == "bandai") return l;
  }
  return parts.size() > 2 ? parts[1] : (parts.empty() ? "" : parts[0]);
}

std::string SourceLicence(const std::string& rel) {
  const std::string g = SourceGroup(rel);
  if (g.rfind("cmu/", 0) == 0) return "CMU";
  if (g == "hdm05") return "CC-BY-SA-3.0";
  if (g == "bandai") return "CC-BY-NC-4.0";
  return "unknown";
}

RetargetResult ImportMotionFile(const MotionSourceFile& f, const SkeletonMapping* user, double fps) {
  const std::string name = StripExt(f.rel);
  RetargetResult r;
  if (f.kind == "amass") {
    r.clip = ReadAmassNpz(f.path, fps);
    r.quality.frames = r.clip.num_frames();
    const FootGround feet(DefaultBodyModel());
    r.quality.foot_median_abs_m = MedianAbs(feet.LowestZ(r.clip));
  } else {
    const SourceMotion m = f.kind == "bvh" ? ReadBvh(f.path) : ReadAsfAmc(f.asf, f.path);
    const SkeletonMapping& map = user ? *user : DetectMapping(m);
    RetargetOptions o;
    o.fps = fps;
    r = Retarget(m, map, o);
    if (SourceGroup(f.rel) == "hdm05" && !user) r.clip.skeleton = "hdm05";
  }
  r.clip.name = name;
  r.clip.source = f.rel;
  r.clip.licence = SourceLicence(f.rel);
  return r;
}

int ImportSummary::failures() const {
  int n = 0;
  for (const ImportedClip& c : clips) n += !c.error.empty();
  return n;
}

int ImportSummary::flagged() const {
  int n = 0;
  for (const ImportedClip& c : clips) n += c.error.empty() && !c.flag.empty();
  return n;
}

ImportSummary ImportMotionLibrary(const ImportOptions& o) {
  if (o.out_dir.empty()) throw Error("motion import: give --out DIR");
  const auto start = std::chrono::steady_clock::now();
  const std::vector<MotionSourceFile> files = FindMotionFiles(o.sources);
  if (files.empty()) {
    std::string names;
    for (const auto& src : o.sources) names += std::string(names.empty() ? "'" : ", '") + src + "'";
    throw MakeError("motion import: no motion files (.bvh, .amc, AMASS .npz) under ", names.empty() ? "the given sources" : names);
  }
  SkeletonMapping user;
  const bool have_user = !o.mapping_yaml.empty();
  if (have_user) user = LoadMappingYaml(o.mapping_yaml);
  // An existing library is never silently orphaned: its index would be replaced and its clips
  // left behind, unlisted.
  std::vector<LibraryEntry> old_entries;
  const fs::path old_index = fs::path(o.out_dir) / "index.json";
  if (fs::exists(old_index)) {
    old_entries = ReadLibraryIndex(o.out_dir);
    if (o.existing == ImportOptions::Existing::kRefuse)
      throw MakeError("motion import: ", o.out_dir, " already holds a motion library (", old_entries.size(),
                      " clips in index.json); pass --merge to add these files to it, --force to replace it, or choose another --out");
    if (o.existing == ImportOptions::Existing::kMerge) {
      const nlohmann::json j = ReadJsonFile(old_index.string());
      const uint64_t old_seed = j.value("split_seed", uint64_t(0));
      if (old_seed != o.split.seed)
        throw MakeError("motion import --merge: ", old_index.string(), " was split with seed ", old_seed, ", this import uses ",
                        o.split.seed, "; give --seed ", old_seed);
    } else {
      for (const LibraryEntry& e : old_entries) fs::remove(fs::path(o.out_dir) / e.file);
      fs::remove(old_index);
      old_entries.clear();
    }
  }
  fs::create_directories(o.out_dir);
  ImportSummary s;
  std::vector<LibraryEntry> entries;
  Progress progress("motion import", static_cast<int64_t>(files.size()), o.verbose);
  for (const MotionSourceFile& f : files) {
    ImportedClip ic;
    ic.name = StripExt(f.rel);
    ic.group = SourceGroup(f.rel);
    ic.source = f.rel;
    try {
      RetargetResult r = ImportMotionFile(f, have_user ? &user : nullptr, o.fps);
      if (r.clip.licence == "unknown" && !o.licence.empty()) r.clip.licence = o.licence;
      const LibraryEntry e = WriteLibraryClip(o.out_dir, r.clip, o.split);
      entries.push_back(e);
      ic.licence = r.clip.licence;
      ic.skeleton = r.clip.skeleton;
      ic.split = e.split;
      ic.frames = r.clip.num_frames();
      ic.quality = r.quality;
      ic.flag = RetargetFlag(r.quality);
    } catch (const std::exception& ex) {
      ic.error = ex.what();
      std::fprintf(stderr, "glamr: motion import: FAILED %s: %s\n", f.rel.c_str(), ex.what());
    }
    if (o.verbose) {
      int worst = 0;
      for (int j = 1; j < kNumJoints; ++j)
        if (ic.quality.bone_mean_by_joint_deg[j] > ic.quality.bone_mean_by_joint_deg[worst]) worst = j;
      if (ic.error.empty())
        std::printf("%-50s %-10s %6d frames  bones %2d worst-bone p95 %5.2f inexact %2d mean %5.2f max %6.2f deg (worst %s %.1f)  "
                    "foot |z| %5.1f mm  leg x%.4f  %s%s%s\n",
                    ic.name.c_str(), ic.skeleton.c_str(), ic.frames, ic.quality.bones, ic.quality.worst_bone_p95_deg,
                    ic.quality.inexact_bones, ic.quality.inexact_bone_mean_deg, ic.quality.bone_max_deg, kSmplJointNames[worst],
                    ic.quality.bone_mean_by_joint_deg[worst], 1000 * ic.quality.foot_median_abs_m, ic.quality.leg_scale,
                    ic.split.c_str(), ic.flag.empty() ? "" : "  FLAGGED: ", ic.flag.c_str());
      else
        std::printf("%-60s FAILED: %s\n", ic.name.c_str(), ic.error.c_str());
    }
    s.clips.push_back(ic);
    progress.Advance();
  }
  progress.Finish();
  if (!old_entries.empty()) {
    // Merge: the old clips first, those re-imported under the same file replaced by the new.
    std::vector<LibraryEntry> merged;
    for (const LibraryEntry& e : old_entries) {
      bool replaced = false;
      for (const LibraryEntry& n : entries) replaced |= n.file == e.file;
      if (!replaced) merged.push_back(e);
    }
    std::printf("motion import: merged into %s: %zu clips kept, %zu imported\n", o.out_dir.c_str(), merged.size(), entries.size());
    merged.insert(merged.end(), entries.begin(), entries.end());
    entries = std::move(merged);
  }
  WriteLibraryIndex(o.out_dir, entries, o.split.seed);
  std::ostringstream tsv;
  tsv << "name\tgroup\tskeleton\tlicence\tsplit\tframes\tbones\tbone_mean_deg\tbone_max_deg\tworst_bone_p95_deg\t"
         "inexact_bones\tinexact_bone_mean_deg\tdegenerate_bones\tfoot_median_abs_m\tleg_scale\tflag\terror\n";
  for (const ImportedClip& c : s.clips)
    tsv << c.name << '\t' << c.group << '\t' << c.skeleton << '\t' << c.licence << '\t' << c.split << '\t' << c.frames << '\t'
        << c.quality.bones << '\t' << c.quality.bone_mean_deg << '\t' << c.quality.bone_max_deg << '\t'
        << c.quality.worst_bone_p95_deg << '\t' << c.quality.inexact_bones << '\t' << c.quality.inexact_bone_mean_deg << '\t'
        << c.quality.degenerate_bones << '\t' << c.quality.foot_median_abs_m << '\t' << c.quality.leg_scale << '\t' << c.flag
        << '\t' << c.error << '\n';
  AtomicWriteFile((fs::path(o.out_dir) / "quality.tsv").string(), tsv.str());
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

void PrintImportSummary(const ImportSummary& s) {
  struct Acc {
    int clips = 0, failed = 0, over = 0;
    int64_t frames = 0;
    std::vector<double> p95, inexact, foot;
  };
  std::map<std::string, Acc> by;
  int64_t frames = 0;
  for (const ImportedClip& c : s.clips) {
    Acc& a = by[c.group];
    if (!c.error.empty()) {
      ++a.failed;
      continue;
    }
    ++a.clips;
    a.frames += c.frames;
    frames += c.frames;
    a.p95.push_back(c.quality.worst_bone_p95_deg);
    a.inexact.push_back(c.quality.inexact_bone_mean_deg);
    a.foot.push_back(c.quality.foot_median_abs_m);
    a.over += !c.flag.empty();
  }
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  auto maxv = [](const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); };
  std::printf("%-12s %6s %8s %9s %6s %12s %12s %12s %12s %11s %7s\n", "source", "clips", "minutes", "frames", "failed",
              "worst p95 med", "worst p95 max", "inexact med", "inexact max", "foot |z| med", "flagged");
  for (const auto& [g, a] : by)
    std::printf("%-12s %6d %8.1f %9lld %6d %11.2f° %11.2f° %11.2f° %11.2f° %9.1f mm %7d\n", g.c_str(), a.clips, a.frames / 30.0 / 60.0,
                static_cast<long long>(a.frames), a.failed, median(a.p95), maxv(a.p95), median(a.inexact), maxv(a.inexact),
                1000 * median(a.foot), a.over);
  std::printf("total: %zu clips (%d failed), %d flagged, %.1f minutes, %lld frames at 30 fps, %.1f s, %.0f output frames/s\n",
              s.clips.size(), s.failures(), s.flagged(), frames / 30.0 / 60.0, static_cast<long long>(frames), s.seconds,
              s.seconds > 0 ? frames / s.seconds : 0.0);
  const RetargetThresholds th;
  std::printf("('worst p95': 95th percentile over frames of each frame's worst bone angle; 'inexact': mean angle of the bones "
              "not solved exactly; flagged: worst p95 >= %.0f deg, inexact mean >= %.0f deg, a zero-length mapped bone or foot "
              "median |z| >= %.0f mm)\n",
              th.worst_bone_p95_deg, th.inexact_bone_mean_deg, 1000 * th.foot_median_abs_m);
  for (const ImportedClip& c : s.clips)
    if (c.error.empty() && !c.flag.empty()) std::printf("FLAGGED %s: %s\n", c.name.c_str(), c.flag.c_str());
}

}  // namespace glamr

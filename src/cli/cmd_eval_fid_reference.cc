// `glamr eval fid-reference --motions DIR --out FILE`: the fixed real-motion reference that
// normalises FID (eval/fid.h, docs/metrics.md): kinetic-feature statistics over windows of a
// motion library's train split, with its provenance, and a self-check on the val split.
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "eval/fid.h"
#include "src/body/default_body.h"
#include "src/cli/cli_groups.h"
#include "src/cli/options.h"
#include "src/cli/registry.h"
#include "src/cli/steps.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/motion/import.h"
#include "src/motion/library.h"

namespace glamr::cli {
namespace {
namespace fs = std::filesystem;

struct FidReferenceArgs {
  std::string motions, out, split = "train", check_split = "val";
  std::vector<std::string> licences;
  eval::FidReferenceOptions o;
};

// Windows of every clip held at their first frame until the last one, which snaps back: what
// a last-pose infill looks like to the features.
std::vector<MotionClip> Frozen(const std::vector<MotionClip>& clips, int window, int stride) {
  std::vector<MotionClip> out;
  for (const MotionClip& c : clips)
    for (int s = 0; s + window <= c.num_frames(); s += stride) {
      MotionClip w = c;
      w.trans = c.trans.middleRows(s, window);
      w.root_orient = c.root_orient.middleRows(s, window);
      w.pose_body = c.pose_body.middleRows(s, window);
      for (int t = 1; t + 1 < window; ++t) {
        w.root_orient.row(t) = w.root_orient.row(0);
        w.pose_body.row(t) = w.pose_body.row(0);
      }
      out.push_back(std::move(w));
    }
  return out;
}

void Run(const FidReferenceArgs& a) {
  if (a.out.empty()) throw Error("glamr eval fid-reference: give --out FILE");
  std::vector<MotionClip> clips = LoadLibrarySplit(a.motions, a.split);
  if (!a.licences.empty()) {
    const std::set<std::string> keep(a.licences.begin(), a.licences.end());
    std::vector<MotionClip> kept;
    for (MotionClip& c : clips)
      if (keep.count(c.licence)) kept.push_back(std::move(c));
    clips = std::move(kept);
  }
  if (clips.empty()) throw MakeError("glamr eval fid-reference: ", a.motions, " has no ", a.split, " clips (of the licences asked for)");
  const BodyModel& body = DefaultBodyModel();
  eval::FidReference ref = eval::ComputeFidReference(clips, a.o, body);

  // Provenance: where the numbers come from, per licence and per source.
  nlohmann::ordered_json prov;
  prov["what"] = "kinetic-feature reference of GLAMR-Bench's FID (docs/metrics.md)";
  prov["motions"] = a.motions;
  prov["split"] = a.split;
  const std::string index_path = (fs::path(a.motions) / "index.json").string();
  try {
    const nlohmann::json idx = nlohmann::json::parse(ReadFileText(index_path));
    if (idx.contains("split_seed")) prov["split_seed"] = idx["split_seed"];
  } catch (const std::exception&) {
    // LoadLibrarySplit has already read the index; a missing seed is not fatal here.
  }
  std::ostringstream cmd;
  cmd << "glamr eval fid-reference --motions " << a.motions << " --split " << a.split << " --window " << a.o.window
      << " --stride " << a.o.stride;
  if (!a.licences.empty()) {
    cmd << " --licences ";
    for (size_t k = 0; k < a.licences.size(); ++k) cmd << (k ? "," : "") << a.licences[k];
  }
  cmd << " --out " << a.out;
  prov["command"] = cmd.str();
  prov["commit"] = SourceTreeCommit();
  const std::time_t now = std::time(nullptr);
  char date[32];
  std::strftime(date, sizeof(date), "%Y-%m-%d", std::gmtime(&now));
  prov["date"] = date;
  prov["window"] = ref.window;
  prov["stride"] = ref.stride;
  prov["fps"] = ref.fps;
  prov["clips"] = ref.num_clips;
  prov["windows"] = ref.num_windows;
  prov["frames"] = ref.num_frames;
  std::map<std::string, std::pair<int, int>> by_licence, by_source;  // clips, windows
  for (const MotionClip& c : clips) {
    const int w = c.num_frames() >= a.o.window ? (c.num_frames() - a.o.window) / a.o.stride + 1 : 0;
    if (w == 0) continue;
    for (auto* m : {&by_licence[c.licence.empty() ? "unknown" : c.licence], &by_source[SourceGroup(c.name)]}) {
      ++m->first;
      m->second += w;
    }
  }
  for (const auto& [k, v] : by_licence) prov["licences"][k] = {{"clips", v.first}, {"windows", v.second}};
  for (const auto& [k, v] : by_source) prov["sources"][k] = {{"clips", v.first}, {"windows", v.second}};
  ref.provenance = prov.dump(1);
  eval::WriteFidReference(ref, a.out);

  std::printf("glamr eval fid-reference: %d windows of %d frames (every %d) from %d %s clips of %s (%.1f min at %.0f fps)\n",
              ref.num_windows, ref.window, ref.stride, ref.num_clips, a.split.c_str(), a.motions.c_str(),
              ref.num_frames / ref.fps / 60.0, ref.fps);
  for (const auto& [k, v] : by_licence) std::printf("  licence %-14s %5d clips %6d windows\n", k.c_str(), v.first, v.second);
  for (const auto& [k, v] : by_source) std::printf("  source  %-14s %5d clips %6d windows\n", k.c_str(), v.first, v.second);
  std::printf("  features: world space %zu of 72 (the pelvis's 3, zero by construction, dropped), body space %zu (also the "
              "pelvis's children's)\n",
              ref.world.kept.size(), ref.body.kept.size());

  // Self-check: windows of another split against the reference, moving and frozen.
  if (!a.check_split.empty() && a.check_split != "none") {
    const std::vector<MotionClip> check = LoadLibrarySplit(a.motions, a.check_split);
    if (!check.empty()) {
      for (eval::FidSpace sp : {eval::FidSpace::kWorld, eval::FidSpace::kBody}) {
        const Eigen::MatrixXd moving = eval::FidReferenceWindows(check, a.o, body, sp);
        eval::FidReferenceOptions one = a.o;
        one.stride = a.o.window;
        const Eigen::MatrixXd frozen = eval::FidReferenceWindows(Frozen(check, a.o.window, a.o.stride), one, body, sp);
        std::printf("  check (%s space): %s windows (%lld) against the reference: FID %.2f; the same windows frozen until "
                    "their last frame: %.2f\n",
                    eval::FidSpaceName(sp), a.check_split.c_str(), static_cast<long long>(moving.rows()),
                    eval::FidToReference(moving, ref, sp), eval::FidToReference(frozen, ref, sp));
      }
    }
  }
  std::printf("wrote %s\n", a.out.c_str());
}

}  // namespace

void RegisterEvalFidReferenceCommands(CLI::App& app);
const CommandRegistrar kRegisterEvalFidReference(72, RegisterEvalFidReferenceCommands);

void RegisterEvalFidReferenceCommands(CLI::App& app) {
  CLI::App* ev = GetOrAddGroup(app, "eval", "Evaluate stages and benchmarks");
  auto a = std::make_shared<FidReferenceArgs>();
  CLI::App* c = ev->add_subcommand("fid-reference", "Compute the fixed real-motion reference that normalises FID");
  c->add_option("--motions", a->motions, "Motion library folder (index.json)")->required();
  c->add_option("--out", a->out, "Output .npz (commit it as models/fid_reference.npz with a card)")->required();
  c->add_option("--split", a->split, "Library split the reference is computed on")->capture_default_str();
  c->add_option("--window", a->o.window, "Frames per window")->capture_default_str()->check(Between(3, 100000));
  c->add_option("--stride", a->o.stride, "Frames between the starts of a clip's windows")->capture_default_str()->check(AtLeast(1));
  c->add_option("--licences", a->licences, "Only clips of these licence tags (comma-separated, e.g. CMU,CC-BY-SA-3.0)")->delimiter(',');
  c->add_option("--check-split", a->check_split, "Split scored against the reference as a self-check ('none': skip)")
      ->capture_default_str();
  c->callback([a] { Run(*a); });
}

}  // namespace glamr::cli

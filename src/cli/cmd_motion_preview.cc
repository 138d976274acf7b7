// `glamr motion preview`: a filmstrip of a source clip next to its retargeted joints. Apart from
// the other motion commands (cmd_motion.cc) because it draws with OpenCV, which the launcher
// does not link.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "src/cli/cli_groups.h"
#include "src/cli/registry.h"
#include "src/core/error.h"
#include "src/motion/asf_amc.h"
#include "src/motion/bvh.h"
#include "src/motion/import.h"
#include "src/motion/preview.h"
#include "src/motion/retarget.h"

namespace glamr::cli {
namespace {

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

void RegisterMotionPreviewCommands(CLI::App& app);
const CommandRegistrar kRegisterMotionPreview(31, RegisterMotionPreviewCommands);

void RegisterMotionPreviewCommands(CLI::App& app) {
  CLI::App* motion = GetOrAddGroup(app, "motion", "Motion capture: import into a motion library, statistics, previews, procedural clips");
  auto pa = std::make_shared<PreviewArgs>();
  CLI::App* pv = motion->add_subcommand("preview", "Filmstrip PNG of a source clip's skeleton next to its retargeted SMPL joints");
  pv->add_option("CLIP", pa->clip, "A .bvh(.gz) or .amc(.gz) file")->required();
  pv->add_option("--out", pa->out, "PNG to write")->required();
  pv->add_option("--frames", pa->frames, "Number of panels")->capture_default_str();
  pv->add_option("--mapping", pa->mapping, "YAML joint mapping for a skeleton without a built-in table");
  pv->callback([pa] { RunPreview(*pa); });
}

}  // namespace glamr::cli

// `glamr body import-makehuman DIR --out body.npz`: the CC0 MakeHuman base mesh, rig, weights
// and macro targets as an SMPL-layout body model.
#include <cstdio>
#include <memory>

#include "src/body/body_io.h"
#include "src/body/makehuman.h"
#include "src/cli/cli_groups.h"
#include "src/cli/registry.h"
#include "src/core/error.h"

namespace glamr::cli {
namespace {

struct ImportArgs {
  std::string dir, out, obj;
  bool a_pose = false;
};

void RunImport(const ImportArgs& a) {
  MakeHumanImportOptions o;
  o.t_pose = !a.a_pose;
  MakeHumanImportReport r;
  const BodyModel m = ImportMakeHuman(a.dir, o, &r);
  const std::vector<std::string> problems = CheckBodyModel(m);
  if (!problems.empty()) throw MakeError(a.dir, ": the converted model is inconsistent: ", problems.front());
  SaveBodyModelNpz(m, a.out);
  std::printf("wrote %s: MakeHuman hm08, %d of %d vertices (the body), %d triangles, %d bones merged onto 24 SMPL joints\n",
              a.out.c_str(), r.body_vertices, r.source_vertices, r.faces, r.bones);
  std::printf("  height %.3f m; arms turned from %.1f / %.1f deg below horizontal to a T-pose%s\n", r.height_m,
              r.arm_angle_deg[0], r.arm_angle_deg[1], o.t_pose ? "" : " (not: --a-pose)");
  std::printf("  skin weights: up to %d influences after merging, %d vertices cut to the 4 largest\n", r.max_influences_before,
              r.vertices_trimmed);
  std::printf("  joint regressor: worst error %.2f mm on the template, %.2f mm on the shaped templates\n",
              r.regressor_rest_error_mm, r.regressor_shape_error_mm);
  std::printf("  %zu shape directions from the macro targets\n", r.shape_names.size());
  for (size_t k = 0; k < r.shape_names.size(); ++k) std::printf("    beta %zu: %s\n", k, r.shape_names[k].c_str());
  for (const std::string& t : r.missing_targets) std::printf("  missing target: %s\n", t.c_str());
  if (!a.obj.empty()) {
    WriteObj(a.obj, m.v_template, m.faces);
    std::printf("wrote %s: rest mesh\n", a.obj.c_str());
  }
}

void RegisterBodyMakeHumanCommands(CLI::App& app) {
  CLI::App* body = GetOrAddGroup(app, "body", "The body model: export the default body, pose it, inspect a model file");
  auto a = std::make_shared<ImportArgs>();
  CLI::App* c = body->add_subcommand("import-makehuman", "Convert the CC0 MakeHuman base mesh, rig and targets to an SMPL-layout .npz");
  c->add_option("DIR", a->dir, "MakeHuman folder: base.obj, rig.game_engine.json, weights.game_engine.json, targets/")->required();
  c->add_option("--out", a->out, "Output SMPL-layout .npz")->required();
  c->add_option("--obj", a->obj, "Also write the rest mesh as OBJ");
  c->add_flag("--a-pose", a->a_pose, "Keep MakeHuman's A-pose rest (SMPL poses then hold the arms 50 degrees lower)");
  c->callback([a] { RunImport(*a); });
}

const CommandRegistrar kRegisterBodyMakeHuman(21, RegisterBodyMakeHumanCommands);

}  // namespace
}  // namespace glamr::cli

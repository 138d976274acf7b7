// `glamr body export` and `glamr body info`.
#include <cstdio>
#include <memory>
#include <sstream>

#include "src/body/body_io.h"
#include "src/body/body_model.h"
#include "src/body/default_body.h"
#include "src/cli/registry.h"
#include "src/core/error.h"
#include "src/core/validate.h"
#include "src/core/npy.h"

namespace glamr::cli {
namespace {

std::vector<double> ParseNumbers(const std::string& text, const std::string& what) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (tok.empty() || end == tok.c_str() || *end != '\0') throw MakeError(what, ": '", tok, "' is not a number (in '", text, "')");
    RequireInRange(v, -1e3, 1e3, what + ": '" + tok + "'");
    out.push_back(v);
  }
  return out;
}

// "--pose L_shoulder:0,0,-1.2" or "--pose 16:0,0,-1.2".
void ApplyPose(const std::string& spec, JointMat* pose) {
  const size_t colon = spec.find(':');
  if (colon == std::string::npos) throw MakeError("--pose '", spec, "': expected JOINT:ax,ay,az (axis-angle, radians)");
  const std::string jname = spec.substr(0, colon);
  int j = SmplJointIndex(jname);
  if (j < 0) {
    char* end = nullptr;
    const long v = std::strtol(jname.c_str(), &end, 10);
    if (end != jname.c_str() && *end == '\0' && v >= 0 && v < kNumJoints) j = static_cast<int>(v);
  }
  if (j < 0) throw MakeError("--pose '", spec, "': unknown joint '", jname, "' (SMPL names such as L_knee, or 0-23)");
  const std::vector<double> aa = ParseNumbers(spec.substr(colon + 1), "--pose " + jname);
  if (aa.size() != 3) throw MakeError("--pose '", spec, "': expected 3 numbers, got ", aa.size());
  pose->row(j) << aa[0], aa[1], aa[2];
}

struct ExportArgs {
  std::string model = "default", out, obj, beta, pose_file;
  std::vector<std::string> pose;
};

int RunExport(const ExportArgs& a) {
  if (a.out.empty() && a.obj.empty()) throw Error("body export: give --out FILE.npz and/or --obj FILE.obj");
  const BodyModel& m = BodyModelByName(a.model);
  if (!a.out.empty()) {
    SaveBodyModelNpz(m, a.out);
    std::printf("wrote %s: %d vertices, %lld faces, %d shape directions (SMPL layout)\n", a.out.c_str(), m.num_vertices(),
                static_cast<long long>(m.faces.rows()), m.num_betas());
  }
  if (!a.obj.empty()) {
    Eigen::VectorXd betas = Eigen::VectorXd::Zero(0);
    if (!a.beta.empty()) {
      const std::vector<double> b = ParseNumbers(a.beta, "--beta");
      betas = Eigen::Map<const Eigen::VectorXd>(b.data(), static_cast<Eigen::Index>(b.size()));
    }
    JointMat pose = JointMat::Zero();
    if (!a.pose_file.empty()) {
      const NdArray pa = ReadNpy(a.pose_file);
      RequireFiniteArray(pa, a.pose_file, 1e3);
      const std::vector<double> p = pa.As<double>();
      if (p.size() != 72) throw MakeError(a.pose_file, ": expected 72 axis-angle numbers (24 joints x 3), got ", p.size());
      for (int j = 0; j < kNumJoints; ++j) pose.row(j) << p[3 * j], p[3 * j + 1], p[3 * j + 2];
    }
    for (const std::string& s : a.pose) ApplyPose(s, &pose);
    BodyPoser poser(m, betas);
    RowMatX3d v;
    poser.Pose(pose, Eigen::Vector3d::Zero(), &v);
    RequireAllFinite(v, "glamr body export: posed vertices of " + a.model);
    WriteObj(a.obj, v, m.faces);
    std::printf("wrote %s: posed mesh, %d vertices\n", a.obj.c_str(), m.num_vertices());
  }
  return 0;
}

int RunInfo(const std::string& path) {
  const BodyModel m = path == "default" ? DefaultBodyModel() : LoadBodyModelNpz(path);
  std::printf("body model %s\n", m.name.c_str());
  std::printf("  vertices         %d\n", m.num_vertices());
  std::printf("  faces            %lld\n", static_cast<long long>(m.faces.rows()));
  std::printf("  joints           %d (SMPL order)\n", kNumJoints);
  std::printf("  shape directions %d\n", m.num_betas());
  std::printf("  pose blend       %s\n", m.has_pose_blend() ? "yes" : "no (posedirs zero)");
  const RowMatX3d& v = m.v_template;
  std::printf("  rest height      %.3f m (extent along the model's y axis)\n", v.col(1).maxCoeff() - v.col(1).minCoeff());
  const int open = CountOpenEdges(m.faces);
  std::printf("  closed mesh      %s (%d edges not shared by exactly two faces)\n", open ? "no" : "yes", open);
  int max_infl = 0;
  for (Eigen::Index i = 0; i < m.weights.rows(); ++i) max_infl = std::max(max_infl, static_cast<int>((m.weights.row(i).array() > 1e-9).count()));
  std::printf("  max influences   %d per vertex\n", max_infl);
  const JointMat J = m.j_regressor * m.v_template;
  std::printf("  rest joints (x, y, z in metres, parent):\n");
  for (int j = 0; j < kNumJoints; ++j)
    std::printf("    %2d %-11s % .3f % .3f % .3f  %d\n", j, kSmplJointNames[j], J(j, 0), J(j, 1), J(j, 2), m.parents[j]);
  for (size_t b = 0; b < m.shape_names.size(); ++b) std::printf("  beta %zu: %s\n", b, m.shape_names[b].c_str());
  const std::vector<std::string> problems = CheckBodyModel(m);
  if (problems.empty()) {
    std::printf("  consistency      ok\n");
    return 0;
  }
  for (const std::string& p : problems) std::printf("  problem: %s\n", p.c_str());
  return 1;
}

}  // namespace

void RegisterBodyCommands(CLI::App& app);
const CommandRegistrar kRegisterBody(20, RegisterBodyCommands);

void RegisterBodyCommands(CLI::App& app) {
  CLI::App* body = app.add_subcommand("body", "The body model: export the default body, pose it, inspect a model file");
  body->require_subcommand(1);

  auto args = std::make_shared<ExportArgs>();
  CLI::App* ex = body->add_subcommand("export", "Write a body model in the SMPL .npz layout and/or a posed mesh as OBJ");
  ex->add_option("--model", args->model, "'default' (procedural) or an SMPL-layout .npz")->capture_default_str();
  ex->add_option("--out", args->out, "Write the model as an SMPL-layout .npz");
  ex->add_option("--obj", args->obj, "Write a posed mesh as OBJ");
  ex->add_option("--beta", args->beta, "Shape coefficients, comma-separated (e.g. 1,0,-0.5)");
  ex->add_option("--pose", args->pose, "Joint rotation JOINT:ax,ay,az (axis-angle, radians); repeatable");
  ex->add_option("--pose-file", args->pose_file, ".npy with 72 axis-angle numbers (24 joints x 3)");
  ex->callback([args] {
    if (RunExport(*args) != 0) throw CLI::RuntimeError(1);
  });

  auto info_path = std::make_shared<std::string>();
  CLI::App* info = body->add_subcommand("info", "Print counts of a body model and check its consistency");
  info->add_option("FILE", *info_path, "SMPL-layout .npz, or 'default'")->required();
  info->callback([info_path] {
    if (RunInfo(*info_path) != 0) throw CLI::RuntimeError(1);
  });
}

}  // namespace glamr::cli

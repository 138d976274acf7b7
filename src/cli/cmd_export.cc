// `glamr export coco BENCH --out FILE.json` (COCO keypoints of a benchmark) and
// `glamr export gltf RES --seq SEQ --out FILE.glb` (recovered and true people as animated glTF).
#include <cstdio>
#include <filesystem>
#include <memory>

#include "render/gltf_export.h"
#include "src/body/body_io.h"
#include "src/cli/cli_groups.h"
#include "src/cli/registry.h"
#include "src/core/config.h"
#include "src/core/error.h"
#include "src/core/npy.h"
#include "synth/coco_export.h"

namespace glamr::cli {
namespace {
namespace fs = std::filesystem;

struct CocoArgs {
  std::string bench, out;
};

void RunExportCoco(const CocoArgs& a) {
  const synth::CocoExportStats s = synth::WriteCocoKeypoints(a.bench, a.out);
  std::printf("wrote %s: %d sequences, %d images, %d person annotations, %d keypoints labelled (%d visible, %d occluded)\n",
              a.out.c_str(), s.sequences, s.images, s.annotations, s.labelled_keypoints, s.visible_keypoints,
              s.labelled_keypoints - s.visible_keypoints);
  if (s.frames_missing)
    std::printf("note: some sequences have no frames/ folder (spec output.frames false); their image paths name frames "
                "that exist only inside video.mp4\n");
}

struct GltfArgs {
  std::string res, seq, out, model = "default";
  bool no_truth = false;
};

// Array `name` of an npz read whole, with the shape checked (-1: any size).
std::vector<double> Get(const NpzMap& z, const std::string& path, const std::string& name, const std::vector<int64_t>& shape,
                        std::vector<int64_t>* got = nullptr) {
  auto it = z.find(name);
  if (it == z.end()) throw MakeError(path, ": array '", name, "' is missing");
  const NdArray& a = it->second;
  bool ok = a.ndim() == static_cast<int>(shape.size());
  for (size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || shape[i] == a.shape[i];
  if (!ok) throw MakeError(path, ": array '", name, "' has shape ", a.ShapeString(), ", expected ", shape.size(), " dimensions matching the sequence");
  if (got) *got = a.shape;
  return a.As<double>();
}

Eigen::MatrixXd Rows(const std::vector<double>& v, int p, int T, int C) {
  Eigen::MatrixXd m(T, C);
  for (int t = 0; t < T; ++t)
    for (int c = 0; c < C; ++c) m(t, c) = v[(static_cast<size_t>(p) * T + t) * C + c];
  return m;
}

std::vector<render::Mat34> Cameras(const std::vector<double>& v, int T) {
  std::vector<render::Mat34> out(static_cast<size_t>(T));
  for (int t = 0; t < T; ++t)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) out[t](r, c) = v[static_cast<size_t>(t) * 16 + r * 4 + c];
  return out;
}

// People of result.npz (betas_per_frame or betas) or gt.npz (betas).
std::vector<render::BodyMotion> Motions(const NpzMap& z, const std::string& path, int P, int T) {
  const std::vector<double> tr = Get(z, path, "trans", {P, T, 3});
  const std::vector<double> ro = Get(z, path, "root_orient", {P, T, 3});
  const std::vector<double> pb = Get(z, path, "pose_body", {P, T, 69});
  std::vector<int64_t> bs;
  const bool per_frame = z.count("betas_per_frame") > 0;
  const std::vector<double> b = per_frame ? Get(z, path, "betas_per_frame", {P, T, -1}, &bs) : Get(z, path, "betas", {P, -1}, &bs);
  std::vector<render::BodyMotion> out;
  for (int p = 0; p < P; ++p) {
    render::BodyMotion m;
    m.trans = Rows(tr, p, T, 3);
    m.root_orient = Rows(ro, p, T, 3);
    m.pose_body = Rows(pb, p, T, 69);
    m.betas = Rows(b, p, per_frame ? T : 1, static_cast<int>(bs.back()));
    out.push_back(std::move(m));
  }
  return out;
}

void RunExportGltf(const GltfArgs& a) {
  const std::string res_path = (fs::path(a.res) / "result.npz").string();
  const std::string gt_path = (fs::path(a.seq) / "gt.npz").string(), meta_path = (fs::path(a.seq) / "meta.json").string();
  for (const std::string& f : {res_path, gt_path})
    if (!fs::is_regular_file(f)) throw MakeError(f, ": file not found");
  const NpzMap res = ReadNpz(res_path), gt = ReadNpz(gt_path);
  std::vector<int64_t> shape;
  Get(res, res_path, "trans", {-1, -1, 3}, &shape);
  const int P = static_cast<int>(shape[0]), T = static_cast<int>(shape[1]);
  if (P == 0 || T == 0) throw MakeError(res_path, ": 'trans' has no people or no frames");
  Get(gt, gt_path, "trans", {-1, -1, 3}, &shape);
  if (shape[0] != P || shape[1] != T)
    throw MakeError(res_path, " has ", P, " people and ", T, " frames, ", gt_path, " has ", shape[0], " and ", shape[1],
                    ": not the same sequence?");
  const std::vector<double> K = Get(gt, gt_path, "K", {T, 3, 3});
  const std::vector<double> size = Get(gt, gt_path, "image_size", {2});
  const nlohmann::json meta = fs::is_regular_file(meta_path) ? ReadJsonFile(meta_path) : nlohmann::json::object();

  render::GltfAnimation anim;
  anim.fps = gt.count("fps") ? gt.at("fps").As<double>()[0] : 30.0;
  const BodyModel& est_model = BodyModelByName(a.model);
  const std::vector<Eigen::Vector4d> palette = {{0.90, 0.45, 0.20, 1}, {0.20, 0.55, 0.90, 1}, {0.35, 0.75, 0.35, 1},
                                                {0.85, 0.30, 0.60, 1}, {0.90, 0.80, 0.25, 1}};
  std::vector<render::BodyMotion> est = Motions(res, res_path, P, T);
  for (int p = 0; p < P; ++p)
    anim.people.push_back({"result_person" + std::to_string(p), &est_model, std::move(est[p]), palette[p % palette.size()]});
  if (!a.no_truth) {
    std::vector<render::BodyMotion> truth = Motions(gt, gt_path, P, T);
    for (int p = 0; p < P; ++p) {
      std::string body = "default";
      if (meta.contains("people") && meta["people"].is_array() && p < static_cast<int>(meta["people"].size()))
        body = meta["people"][p].value("body", body);
      anim.people.push_back({"true_person" + std::to_string(p), &BodyModelByName(body), std::move(truth[p]), {0.62, 0.62, 0.64, 1}});
    }
  }
  Eigen::Matrix3d K0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K0(r, c) = K[r * 3 + c];
  const int w = static_cast<int>(size[0]), h = static_cast<int>(size[1]);
  anim.cameras.push_back({"result_camera", Cameras(Get(res, res_path, "cam_from_world", {T, 4, 4}), T), K0, w, h, {0.78, 0.16, 0.75}});
  if (!a.no_truth)
    anim.cameras.push_back({"true_camera", Cameras(Get(gt, gt_path, "cam_from_world", {T, 4, 4}), T), K0, w, h, {0.15, 0.15, 0.15}});
  const render::GltfExportStats s = render::WriteAnimatedGltf(anim, a.out);
  std::printf("wrote %s: %d people (skinned, %d joints, %d vertices in all), %d camera paths, %d frames at %.0f fps (%.2f s)\n",
              a.out.c_str(), s.people, s.joints, s.vertices, s.cameras, s.frames, anim.fps, (s.frames - 1) / anim.fps);
  if (s.vertices_over_4_influences)
    std::printf("note: %d vertices had more than 4 skin weights; glTF keeps their 4 largest, renormalised\n",
                s.vertices_over_4_influences);
  if (s.pose_blend_dropped) std::printf("note: the body model's pose blend shapes are not part of glTF skinning and were dropped\n");
}

void RegisterExportCommands(CLI::App& app) {
  CLI::App* ex = GetOrAddGroup(app, "export", "Write benchmarks and results in other tools' formats (COCO keypoints, glTF)");
  auto coco = std::make_shared<CocoArgs>();
  CLI::App* c = ex->add_subcommand("coco", "COCO-format keypoint JSON of a benchmark (17 COCO keypoints, boxes, visibility flags)");
  c->add_option("BENCH", coco->bench, "Benchmark folder (seq_*/) or one sequence folder")->required();
  c->add_option("--out", coco->out, "Output .json")->required();
  c->callback([coco] { RunExportCoco(*coco); });

  auto gl = std::make_shared<GltfArgs>();
  CLI::App* g = ex->add_subcommand("gltf", "Recovered and true people as skinned, animated glTF 2.0 with both camera paths");
  g->add_option("RES_DIR", gl->res, "Result folder with result.npz (glamr run --out)")->required();
  g->add_option("--seq", gl->seq, "The benchmark sequence folder it was run on (gt.npz, meta.json)")->required();
  g->add_option("--out", gl->out, "Output .glb (binary) or .gltf")->required();
  g->add_option("--model", gl->model, "Body model of the result: 'default' or an SMPL-layout .npz")->capture_default_str();
  g->add_flag("--no-truth", gl->no_truth, "Only the recovered people and camera");
  g->callback([gl] { RunExportGltf(*gl); });
}

const CommandRegistrar kRegisterExport(75, RegisterExportCommands);

}  // namespace
}  // namespace glamr::cli

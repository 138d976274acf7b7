// `glamr render result`: a GLAMR result (result.npz) drawn over its benchmark sequence's frames
// with the result's cameras, beside a world view of ground truth and estimate, as MP4 + PNGs.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>

#include "render/renderer.h"
#include "render/result_view.h"
#include "render/video.h"
#include "src/cli/cli_groups.h"
#include "src/cli/registry.h"
#include "src/cli/steps.h"
#include "src/core/error.h"
#include "src/core/npy.h"
#include "src/core/progress.h"
#include "src/core/validate.h"

namespace glamr::cli {
namespace {
namespace fs = std::filesystem;

// An npz archive whose missing members and wrong shapes are errors naming the file and field.
class Archive {
 public:
  explicit Archive(const std::string& path) {
    if (!fs::is_regular_file(path)) throw MakeError(path, ": file not found");
    reader_ = std::make_unique<NpzReader>(path);
  }
  const std::string& path() const { return reader_->path(); }
  bool Has(const std::string& name) const { return reader_->Has(name); }
  // The array `name`, which must have `shape` (-1: any size).
  NdArray Get(const std::string& name, const std::vector<int64_t>& shape) const {
    if (!reader_->Has(name)) throw MakeError(path(), ": array '", name, "' is missing");
    NdArray a = reader_->Get(name);
    bool ok = a.ndim() == static_cast<int>(shape.size());
    for (size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || shape[i] == a.shape[i];
    if (!ok) {
      std::string want = "(";
      for (size_t i = 0; i < shape.size(); ++i) want += (i ? ", " : "") + (shape[i] < 0 ? std::string("*") : std::to_string(shape[i]));
      want += shape.size() == 1 ? ",)" : ")";
      throw MakeError(path(), ": array '", name, "' has shape ", a.ShapeString(), ", expected ", want);
    }
    if (a.dtype == DType::kUnicode) throw MakeError(path(), ": array '", name, "' holds strings, expected numbers");
    return a;
  }

 private:
  std::unique_ptr<NpzReader> reader_;
};

// Rows [p][t] of a (P, T, C) array as a T x C matrix.
Eigen::MatrixXd Slice(const std::vector<double>& v, int p, int T, int C) {
  Eigen::MatrixXd m(T, C);
  for (int t = 0; t < T; ++t)
    for (int c = 0; c < C; ++c) m(t, c) = v[(static_cast<size_t>(p) * T + t) * C + c];
  return m;
}

// The (T, 4, 4) extrinsics of `path`: each a rigid transform (a rotation, a finite translation of
// plausible size, bottom row 0 0 0 1). A zero or scaled rotation drew a blank or distorted
// overlay with exit code 0.
std::vector<render::Mat34> Cameras(const NdArray& a, const std::string& path) {
  const std::vector<double> v = a.As<double>();
  const int T = static_cast<int>(a.shape[0]);
  std::vector<render::Mat34> out(static_cast<size_t>(T));
  for (int t = 0; t < T; ++t) {
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = v[static_cast<size_t>(t) * 16 + r * 4 + c];
    const std::string where = path + ": array 'cam_from_world' frame " + std::to_string(t);
    RequireAllFinite(m, where, kMaxAbsMetres);
    const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
    const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (!(ortho <= 1e-3) || !(R.determinant() > 0))
      throw MakeError(where, ": the upper-left 3 x 3 is not a rotation (|R^T R - I| = ", ShortNumber(ortho), ", det ",
                      ShortNumber(R.determinant()), ")");
    if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
      throw MakeError(where, ": the bottom row is not 0 0 0 1");
    out[t] = m.topRows<3>();
  }
  return out;
}

std::vector<std::vector<bool>> Flags(const NdArray& a) {
  const std::vector<uint8_t> v = a.As<uint8_t>();
  const int P = static_cast<int>(a.shape[0]), T = static_cast<int>(a.shape[1]);
  std::vector<std::vector<bool>> out(static_cast<size_t>(P), std::vector<bool>(static_cast<size_t>(T)));
  for (int p = 0; p < P; ++p)
    for (int t = 0; t < T; ++t) out[p][t] = v[static_cast<size_t>(p) * T + t] != 0;
  return out;
}

void ParseSize(const std::string& text, int* w, int* h) {
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", w, &x, h, &extra) != 3 || (x != 'x' && x != 'X') || *w <= 0 || *h <= 0)
    throw MakeError("--world-size '", text, "': expected WIDTHxHEIGHT, e.g. 640x480");
}

}  // namespace

void RenderResult(const RenderResultArgs& a) {
  int world_w = 0, world_h = 0;
  ParseSize(a.world_size, &world_w, &world_h);
  if (!(a.infilled_alpha >= 0 && a.infilled_alpha <= 1))
    throw MakeError("--person-alpha-infilled ", a.infilled_alpha, " must be in [0, 1]");
  if (a.png_every < 0) throw MakeError("--png-every ", a.png_every, " must be >= 0");
  if (a.seq_dir.empty()) throw Error("render result: --seq SEQ_DIR is required");
  if (a.out_dir.empty()) throw Error("render result: --out OUT_DIR is required");

  const Archive res((fs::path(a.res_dir) / "result.npz").string());
  const Archive gt((fs::path(a.seq_dir) / "gt.npz").string());
  const Archive obs((fs::path(a.seq_dir) / "obs.npz").string());

  // Sizes come from the result; the sequence must agree.
  const NdArray res_trans = res.Get("trans", {-1, -1, 3});
  const int P = static_cast<int>(res_trans.shape[0]), T = static_cast<int>(res_trans.shape[1]);
  if (P == 0 || T == 0) throw MakeError(res.path(), ": 'trans' has shape ", res_trans.ShapeString(), ": no people or no frames");
  const NdArray gt_trans = gt.Get("trans", {-1, -1, 3});
  if (gt_trans.shape[0] != P)
    throw MakeError(res.path(), " has ", P, " people, ", gt.path(), " has ", gt_trans.shape[0], ": not the same sequence?");
  if (gt_trans.shape[1] != T)
    throw MakeError(res.path(), " has ", T, " frames, ", gt.path(), " has ", gt_trans.shape[1], ": not the same sequence?");

  render::ResultViewData data;
  {
    const std::vector<double> tr = res_trans.As<double>();
    const std::vector<double> ro = res.Get("root_orient", {P, T, 3}).As<double>();
    const std::vector<double> pb = res.Get("pose_body", {P, T, 69}).As<double>();
    NdArray betas;
    int B = 0;
    bool per_frame = true;
    if (res.Has("betas_per_frame") || !res.Has("betas")) {
      betas = res.Get("betas_per_frame", {P, T, -1});
      B = static_cast<int>(betas.shape[2]);
    } else {
      betas = res.Get("betas", {P, -1});
      B = static_cast<int>(betas.shape[1]);
      per_frame = false;
    }
    const std::vector<double> bv = betas.As<double>();
    for (int p = 0; p < P; ++p) {
      render::BodyMotion m;
      m.trans = Slice(tr, p, T, 3);
      m.root_orient = Slice(ro, p, T, 3);
      m.pose_body = Slice(pb, p, T, 69);
      m.betas = Slice(bv, p, per_frame ? T : 1, B);
      data.estimate.push_back(std::move(m));
    }
  }
  {
    const std::vector<double> tr = gt_trans.As<double>();
    const std::vector<double> ro = gt.Get("root_orient", {P, T, 3}).As<double>();
    const std::vector<double> pb = gt.Get("pose_body", {P, T, 69}).As<double>();
    const NdArray betas = gt.Get("betas", {P, -1});
    const std::vector<double> bv = betas.As<double>();
    for (int p = 0; p < P; ++p) {
      render::BodyMotion m;
      m.trans = Slice(tr, p, T, 3);
      m.root_orient = Slice(ro, p, T, 3);
      m.pose_body = Slice(pb, p, T, 69);
      m.betas = Slice(bv, p, 1, static_cast<int>(betas.shape[1]));
      data.ground_truth.push_back(std::move(m));
    }
  }
  data.est_cam_from_world = Cameras(res.Get("cam_from_world", {T, 4, 4}), res.path());
  data.gt_cam_from_world = Cameras(gt.Get("cam_from_world", {T, 4, 4}), gt.path());
  {
    const std::vector<double> k = obs.Get("K", {T, 3, 3}).As<double>();
    data.K.resize(static_cast<size_t>(T));
    for (int t = 0; t < T; ++t)
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) data.K[t](r, c) = k[static_cast<size_t>(t) * 9 + r * 3 + c];
    // Stage IV's focal-length scale (stage4.optimize_focal): the result's cameras see through it.
    if (res.Has("stage4_focal_scale")) {
      const double f = res.Get("stage4_focal_scale", {}).As<double>()[0];
      if (!(f > 0 && std::isfinite(f))) throw MakeError(res.path(), ": stage4_focal_scale ", f, " must be positive");
      for (Eigen::Matrix3d& K : data.K) K.topRows<2>().leftCols<2>() *= f;
    }
    // Cameras from the background (background_cameras): the result's still camera sees frame t
    // through a principal point moved by the background's shift.
    if (res.Has("background_shift_px")) {
      const std::vector<double> sh = res.Get("background_shift_px", {T, 2}).As<double>();
      for (int t = 0; t < T; ++t) {
        const double dx = sh[static_cast<size_t>(2 * t)], dy = sh[static_cast<size_t>(2 * t + 1)];
        if (!std::isfinite(dx) || !std::isfinite(dy)) throw MakeError(res.path(), ": background_shift_px frame ", t, " is not finite");
        data.K[t](0, 2) += dx;
        data.K[t](1, 2) += dy;
      }
    }
    const std::vector<int64_t> size = obs.Get("image_size", {2}).As<int64_t>();
    data.image_width = static_cast<int>(size[0]);
    data.image_height = static_cast<int>(size[1]);
    if (data.image_width <= 0 || data.image_height <= 0)
      throw MakeError(obs.path(), ": image_size ", size[0], "x", size[1], " must be positive");
  }
  data.visible = Flags(res.Get("visible_used", {P, T}));
  data.infilled = Flags(res.Get("infilled", {P, T}));
  double fps = 30.0;
  if (res.Has("fps")) fps = res.Get("fps", {}).As<double>()[0];
  else if (obs.Has("fps")) fps = obs.Get("fps", {}).As<double>()[0];
  if (!(fps > 0)) throw MakeError(res.path(), ": fps ", fps, " must be > 0");

  render::RendererOptions ro;
  ro.backend = render::ParseBackend(a.backend, "--backend");
  ro.log_renderer = !a.quiet;
  render::Renderer renderer(ro);
  render::ResultViewOptions vo;
  vo.infilled_alpha = a.infilled_alpha;
  vo.world_width = world_w;
  vo.world_height = world_h;
  vo.labels = !a.no_labels;
  render::ResultViewRenderer view(&renderer, data, vo);
  render::SequenceFrameReader frames(a.seq_dir, data.image_width, data.image_height);

  const int N = a.max_frames > 0 ? std::min(T, a.max_frames) : T;
  const int mid = (N - 1) / 2;
  std::set<int> png_frames;
  if (a.png_every > 0) {
    for (int t = 0; t < N; t += a.png_every) png_frames.insert(t);
  } else {
    png_frames = {(N - 1) / 4, mid, (3 * (N - 1)) / 4};
  }

  fs::create_directories(a.out_dir);
  const std::string mp4_path = (fs::path(a.out_dir) / "overlay.mp4").string();
  render::Mp4Writer mp4(mp4_path, fps);
  const auto t0 = std::chrono::steady_clock::now();
  Progress progress("render", N, a.quiet);
  cv::Size size;
  for (int t = 0; t < N; ++t) {
    const cv::Mat frame = view.ComposeFrame(t, frames.Read(t));
    size = frame.size();
    mp4.Write(frame);
    if (png_frames.count(t)) {
      char name[32];
      std::snprintf(name, sizeof(name), "overlay_%04d.png", t);
      render::WritePng((fs::path(a.out_dir) / name).string(), frame);
    }
    if (t == mid) render::WritePng((fs::path(a.out_dir) / "poster.png").string(), frame);
    progress.Advance();
  }
  progress.Finish();
  mp4.Close();
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!a.quiet) {
    std::printf("wrote %s: %d frames, %dx%d, %.3g fps, H.264 (frames from %s)\n", mp4_path.c_str(), N, size.width, size.height,
                fps, frames.source().c_str());
    std::printf("wrote %zu overlay PNGs and poster.png (frame %d) to %s\n", png_frames.size(), mid, a.out_dir.c_str());
    std::printf("render time %.2f s (%.1f ms/frame)\n", secs, 1000.0 * secs / N);
  }
}

void RegisterRenderResultCommands(CLI::App& app);
const CommandRegistrar kRegisterRenderResult(71, RegisterRenderResultCommands);

void RegisterRenderResultCommands(CLI::App& app) {
  CLI::App* render = GetOrAddGroup(app, "render", "Off-screen rendering of motions and results (MP4/PNG)");
  auto a = std::make_shared<RenderResultArgs>();
  CLI::App* r = render->add_subcommand(
      "result", "A result's meshes over the sequence's frames (result camera) beside a world view with ground truth");
  r->add_option("RES_DIR", a->res_dir, "Folder holding result.npz (glamr run --out)")->required();
  r->add_option("--seq", a->seq_dir, "The benchmark sequence folder (frames/ or video.mp4, gt.npz, obs.npz)")->required();
  r->add_option("--out", a->out_dir, "Output folder: overlay.mp4, overlay_NNNN.png, poster.png")->required();
  r->add_option("--person-alpha-infilled", a->infilled_alpha, "Opacity of the meshes on infilled frames")->capture_default_str();
  r->add_option("--png-every", a->png_every, "Write overlay_NNNN.png every N frames (0: three frames at 1/4, 1/2, 3/4)")
      ->capture_default_str();
  r->add_option("--max-frames", a->max_frames, "Render only the first N frames (0 = all)");
  r->add_option("--world-size", a->world_size, "World view size WIDTHxHEIGHT (scaled to the frame height)")->capture_default_str();
  r->add_option("--backend", a->backend, "GL backend: auto, osmesa or egl ($GLAMR_GL_BACKEND when auto)")->capture_default_str();
  r->add_flag("--no-labels", a->no_labels, "No frame index, visibility or legend text");
  r->add_flag("--quiet", a->quiet, "No progress bar or summary");
  r->callback([a] { RenderResult(*a); });
}

}  // namespace glamr::cli

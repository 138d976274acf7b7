// `glamr render motion`: the default body driven by a clip, seen by a following camera on a
// ground grid, written as MP4 (H.264) and/or PNG frames.
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

#include "render/camera.h"
#include "render/renderer.h"
#include "render/video.h"
#include "src/body/body_model.h"
#include "src/body/default_body.h"
#include "src/cli/cli_groups.h"
#include "src/cli/registry.h"
#include "src/core/error.h"
#include "src/core/progress.h"
#include "src/motion/clip_io.h"
#include "src/motion/procedural.h"

namespace glamr::cli {
namespace {

struct RenderMotionArgs {
  std::string clip, out, png_dir, backend = "auto", ground = "grid", scene, color;
  int64_t procedural_seed = -1;
  double duration_s = 10.0;
  std::string gait = "walk";
  int width = 640, height = 480, max_frames = 0;
  double fov_deg = 55.0, distance_m = 4.5, camera_height_m = 1.0, azimuth_deg = -60.0;
  bool no_caption = false, quiet = false;
};

Eigen::Vector3d ParseColor(const std::string& text) {
  std::stringstream ss(text);
  std::string tok;
  std::vector<double> v;
  while (std::getline(ss, tok, ',')) {
    char* end = nullptr;
    const double x = std::strtod(tok.c_str(), &end);
    if (tok.empty() || *end != '\0' || !(x >= 0 && x <= 1)) throw MakeError("--color '", text, "': expected R,G,B in [0, 1]");
    v.push_back(x);
  }
  if (v.size() != 3) throw MakeError("--color '", text, "': expected 3 numbers, got ", v.size());
  return {v[0], v[1], v[2]};
}

int RunRenderMotion(const RenderMotionArgs& a) {
  if (a.out.empty() && a.png_dir.empty()) throw Error("render motion: give --out FILE.mp4 and/or --png-dir DIR");
  if (a.clip.empty() == (a.procedural_seed < 0))
    throw Error("render motion: give either a CLIP .npz or --procedural SEED (not both)");
  if (a.width <= 0 || a.height <= 0) throw MakeError("render motion: --width/--height must be > 0 (got ", a.width, "x", a.height, ")");
  render::GroundPattern pattern;
  if (a.ground == "grid") pattern = render::GroundPattern::kGrid;
  else if (a.ground == "checker") pattern = render::GroundPattern::kChecker;
  else if (a.ground == "none") pattern = render::GroundPattern::kNone;
  else throw MakeError("--ground '", a.ground, "': expected grid, checker or none");

  MotionClip clip;
  if (!a.clip.empty()) {
    clip = ReadClipNpz(a.clip);
  } else {
    ProceduralMotionOptions po;
    po.seed = static_cast<uint64_t>(a.procedural_seed);
    po.duration_s = a.duration_s;
    po.gait = a.gait;
    clip = ProceduralMotion(po);
  }
  const std::string what = a.clip.empty() ? "procedural clip" : a.clip;
  const int T = clip.num_frames();
  if (T == 0) throw MakeError(what, ": the clip has no frames");
  if (clip.pose_body.rows() != T || clip.pose_body.cols() != 69 || clip.root_orient.rows() != T)
    throw MakeError(what, ": pose_body must be ", T, " x 69 and root_orient ", T, " x 3");
  const int frames = a.max_frames > 0 ? std::min(T, a.max_frames) : T;

  const BodyModel& model = DefaultBodyModel();
  Eigen::VectorXd betas = clip.betas;
  if (betas.size() > model.num_betas()) {
    if (!betas.tail(betas.size() - model.num_betas()).isZero())
      throw MakeError(what, ": betas has ", betas.size(), " entries, the default body ", model.num_betas());
    betas.conservativeResize(model.num_betas());
  }
  BodyPoser poser(model, betas);

  // Camera path from the pelvis trajectory.
  std::vector<Eigen::Vector3d> pelvis(static_cast<size_t>(frames));
  for (int t = 0; t < frames; ++t) pelvis[static_cast<size_t>(t)] = clip.trans.row(t).transpose();
  render::FollowCameraOptions fo;
  fo.distance_m = a.distance_m;
  fo.height_m = a.camera_height_m;
  fo.azimuth_deg = a.azimuth_deg;
  fo.fps = clip.fps;
  const Eigen::Matrix3d K =
      render::CenteredIntrinsics(render::FocalFromVerticalFov(a.fov_deg, a.height), a.width, a.height);
  const std::vector<render::Camera> cams = render::FollowCameraPath(pelvis, K, a.width, a.height, fo);

  render::RendererOptions ro;
  ro.backend = render::ParseBackend(a.backend, "--backend");
  ro.log_renderer = !a.quiet;
  render::Renderer renderer(ro);

  render::Scene scene;
  scene.ground.pattern = pattern;
  scene.ground.cell_m = 0.5;
  scene.ground.half_extent_m = 25.0;
  scene.background_rgb = Eigen::Vector3d(0.93, 0.94, 0.96);
  if (!a.scene.empty()) {
    render::SceneObject o;
    o.scene = render::LoadGltfScene(a.scene);
    scene.objects.push_back(o);
  }
  scene.meshes.resize(1);
  render::Mesh& body = scene.meshes[0];
  body.faces = model.faces;
  body.color_rgb = a.color.empty() ? render::PersonColor(0) : ParseColor(a.color);
  body.instance_id = 0;

  std::unique_ptr<render::Mp4Writer> mp4;
  if (!a.out.empty()) mp4 = std::make_unique<render::Mp4Writer>(a.out, clip.fps);
  std::unique_ptr<render::PngSequenceWriter> png;
  if (!a.png_dir.empty()) png = std::make_unique<render::PngSequenceWriter>(a.png_dir);

  Progress progress("render", frames, a.quiet);
  JointMat pose;
  render::FrameBuffers fb;
  for (int t = 0; t < frames; ++t) {
    pose.row(0) = clip.root_orient.row(t);
    for (int j = 1; j < kNumJoints; ++j) pose.row(j) = clip.pose_body.block<1, 3>(t, 3 * (j - 1));
    poser.Pose(pose, clip.trans.row(t).transpose(), &body.vertices_world);
    // Keep the finite ground under the body; the pattern itself is fixed in the world.
    const double cell = scene.ground.cell_m;
    scene.ground.center_xy = Eigen::Vector2d(std::round(clip.trans(t, 0) / cell) * cell, std::round(clip.trans(t, 1) / cell) * cell);
    renderer.RenderFrameInto(scene, cams[static_cast<size_t>(t)], &fb, render::ReadbackMask{true, false, false});
    if (!a.no_caption) {
      char buf[64];
      std::snprintf(buf, sizeof(buf), "  %d/%d  %.2f s", t + 1, T, t / clip.fps);
      render::DrawCaption(&fb.bgr, (clip.name.empty() ? what : clip.name) + buf);
    }
    if (mp4) mp4->Write(fb.bgr);
    if (png) png->Write(fb.bgr);
    progress.Advance();
  }
  progress.Finish();
  if (mp4) mp4->Close();
  if (!a.quiet) {
    if (mp4) std::printf("wrote %s: %d frames, %dx%d, %.3g fps, H.264\n", a.out.c_str(), frames, a.width, a.height, clip.fps);
    if (png) std::printf("wrote %d PNG frames to %s\n", frames, a.png_dir.c_str());
  }
  return 0;
}

}  // namespace

void RegisterRenderCommands(CLI::App& app);
const CommandRegistrar kRegisterRender(70, RegisterRenderCommands);

void RegisterRenderCommands(CLI::App& app) {
  CLI::App* render = GetOrAddGroup(app, "render", "Off-screen rendering of motions and results (MP4/PNG)");

  auto a = std::make_shared<RenderMotionArgs>();
  CLI::App* m = render->add_subcommand("motion", "The default body driven by a clip, a following camera, a ground grid");
  m->add_option("CLIP", a->clip, "Clip .npz (poses, trans, betas, mocap_framerate; see src/motion/clip_io.h)");
  m->add_option("--procedural", a->procedural_seed, "Instead of CLIP: a procedural motion with this seed");
  m->add_option("--duration", a->duration_s, "Procedural motion length in seconds")->capture_default_str();
  m->add_option("--gait", a->gait, "Procedural gait: walk, jog or mixed")->capture_default_str();
  m->add_option("--out", a->out, "Write an H.264 MP4");
  m->add_option("--png-dir", a->png_dir, "Write PNG frames into this folder");
  m->add_option("--width", a->width, "Frame width in pixels")->capture_default_str();
  m->add_option("--height", a->height, "Frame height in pixels")->capture_default_str();
  m->add_option("--fov", a->fov_deg, "Vertical field of view, degrees")->capture_default_str();
  m->add_option("--distance", a->distance_m, "Horizontal camera distance to the pelvis, metres")->capture_default_str();
  m->add_option("--camera-height", a->camera_height_m, "Camera height above the pelvis, metres")->capture_default_str();
  m->add_option("--azimuth", a->azimuth_deg, "Direction from the pelvis to the camera, degrees about z (0 = +x)")
      ->capture_default_str();
  m->add_option("--ground", a->ground, "grid, checker or none")->capture_default_str();
  m->add_option("--scene", a->scene, "A static glTF scene (.gltf/.glb) to add (y-up, turned to z-up)");
  m->add_option("--color", a->color, "Body colour R,G,B in [0, 1]");
  m->add_option("--max-frames", a->max_frames, "Render only the first N frames (0 = all)");
  m->add_option("--backend", a->backend, "GL backend: auto, osmesa or egl ($GLAMR_GL_BACKEND when auto)")
      ->capture_default_str();
  m->add_flag("--no-caption", a->no_caption, "No clip name / frame caption");
  m->add_flag("--quiet", a->quiet, "No progress bar or summary");
  m->callback([a] {
    if (RunRenderMotion(*a) != 0) throw CLI::RuntimeError(1);
  });
}

}  // namespace glamr::cli

// Frames per second of the renderer: one default body (~7.3k vertices, re-uploaded with fresh
// normals every frame) on a checker ground, with and without the glTF box room, at 640x480
// and 1920x1080, reading back colour only and colour + depth + instance ids; then the renderer
// against a bare GL loop (render/bare_loop.h) drawing the same mesh from the same cameras,
// runs interleaved, with the ratio of their median frame rates.
//
//   build/bench/render_bench [--frames N] [--repeats R] [--backend auto|osmesa|egl] [--ratio-only 1]
// Skinning (BodyPoser) is done before timing and reported on its own line.
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "render/bare_loop.h"
#include "render/renderer.h"
#include "src/body/default_body.h"
#include "src/motion/procedural.h"

using namespace glamr;
using Clock = std::chrono::steady_clock;

// CPU seconds of the whole process (all llvmpipe threads): on a shared machine this says what
// a frame costs even when the wall clock is stretched by other jobs.
double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char** argv) {
  int frames = 150, repeats = 3;
  std::string backend = "auto";
  bool ratio_only = false;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--frames") frames = std::atoi(argv[i + 1]);
    else if (a == "--ratio-only") ratio_only = std::atoi(argv[i + 1]) != 0;
    else if (a == "--repeats") repeats = std::atoi(argv[i + 1]);
    else if (a == "--backend") backend = argv[i + 1];
    else {
      std::fprintf(stderr, "usage: render_bench [--frames N] [--repeats R] [--backend auto|osmesa|egl] [--ratio-only 1]\n");
      return 2;
    }
  }
  const BodyModel& model = DefaultBodyModel();
  ProceduralMotionOptions po;
  po.seed = 1;
  po.duration_s = 2.0;
  const MotionClip clip = ProceduralMotion(po);
  BodyPoser poser(model, Eigen::VectorXd::Zero(0));
  std::vector<RowMatX3d> posed(static_cast<size_t>(clip.num_frames()));
  std::vector<Eigen::Vector3d> pelvis;
  const auto s0 = Clock::now();
  for (int t = 0; t < clip.num_frames(); ++t) {
    JointMat pose;
    pose.row(0) = clip.root_orient.row(t);
    for (int j = 1; j < kNumJoints; ++j) pose.row(j) = clip.pose_body.block<1, 3>(t, 3 * (j - 1));
    poser.Pose(pose, clip.trans.row(t).transpose(), &posed[static_cast<size_t>(t)]);
    pelvis.push_back(clip.trans.row(t).transpose());
  }
  const double skin_ms = std::chrono::duration<double, std::milli>(Clock::now() - s0).count() / clip.num_frames();

  render::RendererOptions ro;
  ro.backend = render::ParseBackend(backend, "--backend");
  render::Renderer renderer(ro);
  const char* lp = std::getenv("LP_NUM_THREADS");
  std::printf("render_bench: backend %s, GL_RENDERER %s, LP_NUM_THREADS=%s\n", render::BackendName(renderer.backend()),
              renderer.gl_renderer().c_str(), lp ? lp : "(unset: all cores)");
  std::printf("body: %d vertices, %lld faces; skinning %.2f ms/frame (not in the numbers below)\n", model.num_vertices(),
              static_cast<long long>(model.faces.rows()), skin_ms);
  const auto room = render::LoadGltfScene(std::string(GLAMR_SOURCE_DIR) + "/scenes/assets/box_room.gltf");

  struct Size {
    int w, h;
  };
  for (const Size sz : {Size{640, 480}, Size{1920, 1080}}) {
    if (ratio_only) break;
    const int n = sz.w > 1000 ? std::max(10, frames / 3) : frames;
    for (int with_room = 0; with_room < 2; ++with_room)
      for (int full = 0; full < 3; ++full) {
        render::Scene scene;
        scene.meshes.resize(1);
        scene.meshes[0].faces = model.faces;
        scene.meshes[0].color_rgb = render::PersonColor(0);
        if (with_room) scene.objects.push_back(render::SceneObject{room, Eigen::Matrix4d::Identity(), 5});
        // full: 0 = read nothing (glFinish), 1 = colour, 2 = colour + depth + instance
        const render::ReadbackMask mask{full >= 1, full == 2, full == 2};
        render::FollowCameraOptions fo;
        fo.distance_m = 3.0;
        const Eigen::Matrix3d K = render::CenteredIntrinsics(render::FocalFromVerticalFov(55, sz.h), sz.w, sz.h);
        const std::vector<render::Camera> cams = render::FollowCameraPath(pelvis, K, sz.w, sz.h, fo);
        std::vector<double> fps, cpu_ms;
        for (int r = 0; r < repeats; ++r) {
          for (int t = 0; t < 5; ++t) renderer.RenderFrame(scene, cams[0], mask);  // warm-up
          const auto t0 = Clock::now();
          const double c0 = ProcessCpuSeconds();
          render::FrameBuffers fb;
          for (int t = 0; t < n; ++t) {
            const size_t k = static_cast<size_t>(t) % posed.size();
            scene.meshes[0].vertices_world = posed[k];
            renderer.RenderFrameInto(scene, cams[k], &fb, mask);
            if (mask.bgr && fb.bgr.empty()) return 1;
          }
          fps.push_back(n / std::chrono::duration<double>(Clock::now() - t0).count());
          cpu_ms.push_back(1e3 * (ProcessCpuSeconds() - c0) / n);
        }
        std::sort(fps.begin(), fps.end());
        std::sort(cpu_ms.begin(), cpu_ms.end());
        const char* what[] = {"nothing (glFinish)", "bgr", "bgr+depth+instance"};
        std::printf("%4dx%-4d body+ground%s  read %-18s  fps: median %6.1f  best %6.1f   cpu %6.2f ms/frame  (%d frames x %d)\n",
                    sz.w, sz.h, with_room ? "+room" : "     ", what[full], fps[fps.size() / 2], fps.back(),
                    cpu_ms[cpu_ms.size() / 2], n, repeats);
        std::fflush(stdout);
      }
  }

  // The renderer against the bare loop: the body alone (no ground), colour read back, the
  // same cameras; repeats alternate between the two so that both see the same load.
  render::BareLoop bare(ro.backend);
  for (const Size sz : {Size{640, 480}, Size{1920, 1080}}) {
    const int n = sz.w > 1000 ? std::max(10, frames / 3) : frames;
    render::Scene scene;
    scene.meshes.resize(1);
    scene.meshes[0].faces = model.faces;
    scene.meshes[0].color_rgb = render::PersonColor(0);
    scene.ground.pattern = render::GroundPattern::kNone;
    render::FollowCameraOptions fo;
    fo.distance_m = 3.0;
    const Eigen::Matrix3d K = render::CenteredIntrinsics(render::FocalFromVerticalFov(55, sz.h), sz.w, sz.h);
    const std::vector<render::Camera> cams = render::FollowCameraPath(pelvis, K, sz.w, sz.h, fo);
    const render::ReadbackMask mask{true, false, false};
    std::vector<double> ours, theirs;
    render::FrameBuffers fb;
    cv::Mat bare_bgr;
    for (int t = 0; t < 5; ++t) {  // warm-up of both
      scene.meshes[0].vertices_world = posed[0];
      renderer.RenderFrameInto(scene, cams[0], &fb, mask);
      bare.Draw(scene.meshes[0], cams[0], true, &bare_bgr);
    }
    for (int r = 0; r < std::max(3, repeats); ++r)
      for (int which = 0; which < 2; ++which) {
        const bool renderer_first = r % 2 == 0;
        const bool use_renderer = (which == 0) == renderer_first;
        const auto t0 = Clock::now();
        for (int t = 0; t < n; ++t) {
          const size_t k = static_cast<size_t>(t) % posed.size();
          scene.meshes[0].vertices_world = posed[k];
          if (use_renderer) renderer.RenderFrameInto(scene, cams[k], &fb, mask);
          else bare.Draw(scene.meshes[0], cams[k], true, &bare_bgr);
        }
        (use_renderer ? ours : theirs).push_back(n / std::chrono::duration<double>(Clock::now() - t0).count());
      }
    std::sort(ours.begin(), ours.end());
    std::sort(theirs.begin(), theirs.end());
    const double a = ours[ours.size() / 2], b = theirs[theirs.size() / 2];
    std::printf("%4dx%-4d body only, read bgr: renderer %6.1f fps, bare loop %6.1f fps: ratio %.2fx  (medians of %zu interleaved runs of %d frames)\n",
                sz.w, sz.h, a, b, a / b, ours.size(), n);
    std::fflush(stdout);
  }
  return 0;
}

// Off-screen rendering of bodies, boxes, a ground plane and static glTF scenes into colour,
// metric depth and per-pixel instance ids, through Mesa (OSMesa, or EGL surfaceless) on CPUs.
//
// Callers never see GL: they fill a Scene (plain data), give a Camera (OpenCV K and
// cam_from_world) and get FrameBuffers back. A vertex X lands at the pixel K [R|t] X in
// OpenCV's convention (pixel (0, 0)'s centre at u = v = 0, v down), so overlays on real frames
// line up. See docs/rendering.md.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "render/camera.h"
#include "render/gltf_scene.h"

namespace glamr::render {

constexpr int kNoInstance = -1;  // instance id of pixels where nothing (or the ground) was drawn

// A triangle mesh in world coordinates (e.g. a posed body). Normals are recomputed from the
// vertices every frame (area-weighted), so skinned meshes shade correctly.
struct Mesh {
  RowMatX3d vertices_world;            // N x 3, metres
  RowMatX3i faces;                     // F x 3, counter-clockwise seen from outside
  Eigen::Vector3d color_rgb{0.8, 0.8, 0.8};  // albedo in [0, 1]
  // Below 1 the mesh is blended over what lies behind it (only its nearest surface) and it
  // writes neither depth_m nor instance: those show what it covers.
  double alpha = 1.0;
  int instance_id = 0;                 // reported in FrameBuffers::instance (>= 0)
  bool phong = true;                   // Phong highlight; false = Lambert only
  bool two_sided = false;              // draw back faces too (open meshes)
};

enum class GroundPattern { kNone, kChecker, kGrid };

// A square on the plane z = height_m of the world (z up).
struct GroundPlane {
  GroundPattern pattern = GroundPattern::kChecker;
  double height_m = 0.0;
  Eigen::Vector2d center_xy{0.0, 0.0};
  double half_extent_m = 15.0;
  double cell_m = 1.0;                 // checker cell or grid spacing
  double line_width_m = 0.02;          // grid lines
  Eigen::Vector3d color_a_rgb{0.78, 0.78, 0.80};  // checker light cells / grid background
  Eigen::Vector3d color_b_rgb{0.55, 0.56, 0.60};  // checker dark cells / grid lines
  int instance_id = kNoInstance;       // the ground is usually not an occluder
};

// A loaded glTF scene placed in the world.
struct SceneObject {
  std::shared_ptr<const StaticScene> scene;
  Eigen::Matrix4d world_from_scene = Eigen::Matrix4d::Identity();
  int instance_id = kNoInstance;
};

struct Lighting {
  double ambient = 0.35;
  double diffuse = 0.65;    // key light from above-left of the camera
  double fill = 0.15;       // fill light from the right
  double specular = 0.25;
  double shininess = 32.0;
};

struct Scene {
  std::vector<Mesh> meshes;
  std::vector<SceneObject> objects;
  GroundPlane ground;                  // pattern kNone for no ground
  Lighting lighting;
  Eigen::Vector3d background_rgb{1.0, 1.0, 1.0};
  // Optional background image (CV_8UC3, BGR; resized to the frame when it differs): the scene
  // is composited over it, transparent meshes included.
  cv::Mat background_bgr;
};

struct FrameBuffers {
  cv::Mat bgr;       // CV_8UC3, OpenCV channel order, row 0 at the top
  cv::Mat depth_m;   // CV_32F, camera z in metres of the nearest opaque surface; 0 where none
  cv::Mat instance;  // CV_32S, instance id of the nearest opaque surface; kNoInstance where none
};

// Which buffers RenderFrame reads back (reading is a large share of the frame time).
struct ReadbackMask {
  bool bgr = true, depth = true, instance = true;
};

enum class Backend { kAuto, kOsmesa, kEgl };
// "auto", "osmesa", "egl"; throws on anything else, naming `what`.
Backend ParseBackend(const std::string& text, const std::string& what = "backend");
const char* BackendName(Backend b);

struct RendererOptions {
  // kAuto: $GLAMR_GL_BACKEND when set ("osmesa" or "egl"), otherwise OSMesa and then EGL
  // surfaceless. An explicit backend here wins over the environment.
  Backend backend = Backend::kAuto;
  bool log_renderer = true;  // print backend and GL_RENDERER to stderr (once per process)
};

class Renderer {
 public:
  // Creates the off-screen GL context; throws glamr::Error saying what each backend answered
  // when none works.
  explicit Renderer(const RendererOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders one frame; throws on invalid input (bad face index, camera size <= 0, ...).
  FrameBuffers RenderFrame(const Scene& scene, const Camera& camera, const ReadbackMask& read = {});
  // The same into `out`, reusing its images when their size matches (for videos: saves the
  // allocation and page faults of three full-frame images per frame). Buffers not read are
  // released.
  void RenderFrameInto(const Scene& scene, const Camera& camera, FrameBuffers* out, const ReadbackMask& read = {});

  Backend backend() const;          // the backend in use (never kAuto)
  const std::string& gl_renderer() const;  // GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  const std::string& gl_version() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Area-weighted unit vertex normals of a triangle mesh (zero for isolated vertices).
RowMatX3d VertexNormals(const RowMatX3d& vertices, const RowMatX3i& faces);

// A distinct, well-lit colour for person `index` (cycles after 10).
Eigen::Vector3d PersonColor(int index);

// An axis-aligned box as a closed mesh (12 triangles, outward winding).
Mesh BoxMesh(const Eigen::Vector3d& min_corner, const Eigen::Vector3d& max_corner);

}  // namespace glamr::render

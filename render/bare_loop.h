// A yardstick for the renderer: the least a GL program must do to draw a mesh and read it
// back (one context, one framebuffer object with colour and depth, one diffuse shader, the
// vertices and normals uploaded every frame, BGR read-back). tests/bench/render_bench runs it
// interleaved with Renderer on the same mesh and cameras and prints the ratio.
#pragma once

#include <memory>
#include <opencv2/core.hpp>

#include "render/camera.h"
#include "render/renderer.h"

namespace glamr::render {

class BareLoop {
 public:
  explicit BareLoop(Backend backend = Backend::kAuto);
  ~BareLoop();
  BareLoop(const BareLoop&) = delete;
  BareLoop& operator=(const BareLoop&) = delete;

  // Draws `mesh` (vertices, faces, colour) seen by `camera` on a plain background; with
  // read_bgr the frame is read into *bgr (CV_8UC3), else glFinish waits for it.
  void Draw(const Mesh& mesh, const Camera& camera, bool read_bgr, cv::Mat* bgr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace glamr::render

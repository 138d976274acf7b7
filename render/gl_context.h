// Internal to render/: an off-screen GL 3.3 core context from OSMesa or EGL surfaceless,
// both loaded with dlopen so that a system without one of them still runs with the other.
#pragma once

#include <memory>
#include <string>

#include "render/renderer.h"

namespace glamr::render::internal {

using GlProc = void (*)();

class GlContext {
 public:
  virtual ~GlContext() = default;
  virtual void MakeCurrent() = 0;
  // Address of a GL entry point ("glClear"); nullptr when unknown.
  virtual GlProc GetProc(const char* name) = 0;
  virtual Backend backend() const = 0;
};

// Creates a context for `requested` (kAuto: $GLAMR_GL_BACKEND or OSMesa then EGL) and makes
// it current. Throws glamr::Error listing what each tried backend answered.
std::unique_ptr<GlContext> CreateGlContext(Backend requested);

}  // namespace glamr::render::internal

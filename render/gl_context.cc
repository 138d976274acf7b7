// OSMesa and EGL surfaceless contexts. Both libraries are opened at run time: Mesa 25.1 dropped
// OSMesa, and a binary linked against libOSMesa would not even start there.
#include "render/gl_context.h"

#include <dlfcn.h>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>

#include <cstdlib>
#include <cstring>
#include <vector>

#include "src/core/error.h"

namespace glamr::render::internal {
namespace {

void* OpenLibrary(const std::vector<const char*>& names, std::string* why) {
  for (const char* n : names) {
    if (void* h = ::dlopen(n, RTLD_NOW | RTLD_LOCAL)) return h;
    const char* e = ::dlerror();
    *why += std::string(why->empty() ? "" : "; ") + (e ? e : n);
  }
  return nullptr;
}

template <class Fn> Fn Sym(void* lib, const char* name) {
  return reinterpret_cast<Fn>(::dlsym(lib, name));
}

// ---------------------------------------------------------------- OSMesa
class OsmesaContext : public GlContext {
 public:
  static std::unique_ptr<GlContext> Create(std::string* why) {
    void* lib = OpenLibrary({"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"}, why);
    if (!lib) return nullptr;
    auto ctx = std::unique_ptr<OsmesaContext>(new OsmesaContext());
    ctx->create_ = Sym<CreateFn>(lib, "OSMesaCreateContextAttribs");
    ctx->make_current_ = Sym<MakeCurrentFn>(lib, "OSMesaMakeCurrent");
    ctx->destroy_ = Sym<DestroyFn>(lib, "OSMesaDestroyContext");
    ctx->get_proc_ = Sym<GetProcFn>(lib, "OSMesaGetProcAddress");
    if (!ctx->create_ || !ctx->make_current_ || !ctx->destroy_ || !ctx->get_proc_) {
      *why = "libOSMesa lacks OSMesaCreateContextAttribs/OSMesaGetProcAddress (too old)";
      return nullptr;
    }
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_STENCIL_BITS, 0,
                           OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
    ctx->ctx_ = ctx->create_(attribs, nullptr);
    if (!ctx->ctx_) {
      *why = "OSMesaCreateContextAttribs(core 3.3) failed";
      return nullptr;
    }
    // Rendering goes to framebuffer objects; OSMesa only needs some buffer to bind.
    ctx->buffer_.assign(4 * kBufferSide * kBufferSide, 0);
    ctx->MakeCurrent();
    return ctx;
  }
  ~OsmesaContext() override {
    if (ctx_) destroy_(ctx_);
    // The library stays loaded: Mesa registers atexit handlers and thread-locals.
  }
  void MakeCurrent() override {
    if (!make_current_(ctx_, buffer_.data(), GL_UNSIGNED_BYTE, kBufferSide, kBufferSide))
      throw Error("OSMesaMakeCurrent failed");
  }
  GlProc GetProc(const char* name) override { return reinterpret_cast<GlProc>(get_proc_(name)); }
  Backend backend() const override { return Backend::kOsmesa; }

 private:
  using CreateFn = OSMesaContext (*)(const int*, OSMesaContext);
  using MakeCurrentFn = GLboolean (*)(OSMesaContext, void*, GLenum, GLsizei, GLsizei);
  using DestroyFn = void (*)(OSMesaContext);
  using GetProcFn = OSMESAproc (*)(const char*);
  static constexpr int kBufferSide = 4;
  OsmesaContext() = default;  // the library handle is not kept: it is never closed (see above)
  CreateFn create_ = nullptr;
  MakeCurrentFn make_current_ = nullptr;
  DestroyFn destroy_ = nullptr;
  GetProcFn get_proc_ = nullptr;
  OSMesaContext ctx_ = nullptr;
  std::vector<unsigned char> buffer_;
};

// ---------------------------------------------------------------- EGL surfaceless
class EglContext : public GlContext {
 public:
  static std::unique_ptr<GlContext> Create(std::string* why) {
    void* lib = OpenLibrary({"libEGL.so.1", "libEGL.so"}, why);
    if (!lib) return nullptr;
    auto c = std::unique_ptr<EglContext>(new EglContext());
    c->get_proc_ = Sym<PFNEGLGETPROCADDRESSPROC>(lib, "eglGetProcAddress");
    auto query_string = Sym<PFNEGLQUERYSTRINGPROC>(lib, "eglQueryString");
    auto get_error = Sym<PFNEGLGETERRORPROC>(lib, "eglGetError");
    auto initialize = Sym<PFNEGLINITIALIZEPROC>(lib, "eglInitialize");
    auto bind_api = Sym<PFNEGLBINDAPIPROC>(lib, "eglBindAPI");
    auto choose_config = Sym<PFNEGLCHOOSECONFIGPROC>(lib, "eglChooseConfig");
    auto create_context = Sym<PFNEGLCREATECONTEXTPROC>(lib, "eglCreateContext");
    c->make_current_ = Sym<PFNEGLMAKECURRENTPROC>(lib, "eglMakeCurrent");
    c->destroy_context_ = Sym<PFNEGLDESTROYCONTEXTPROC>(lib, "eglDestroyContext");
    c->terminate_ = Sym<PFNEGLTERMINATEPROC>(lib, "eglTerminate");
    if (!c->get_proc_ || !query_string || !get_error || !initialize || !bind_api || !choose_config ||
        !create_context || !c->make_current_ || !c->destroy_context_ || !c->terminate_) {
      *why = "libEGL lacks core EGL entry points";
      return nullptr;
    }
    const char* client_ext = query_string(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!client_ext || !std::strstr(client_ext, "EGL_MESA_platform_surfaceless")) {
      *why = "EGL has no EGL_MESA_platform_surfaceless";
      return nullptr;
    }
    auto get_platform_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(c->get_proc_("eglGetPlatformDisplayEXT"));
    if (!get_platform_display) {
      *why = "EGL has no eglGetPlatformDisplayEXT";
      return nullptr;
    }
    c->dpy_ = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint major = 0, minor = 0;
    if (c->dpy_ == EGL_NO_DISPLAY || !initialize(c->dpy_, &major, &minor)) {
      *why = MakeError("eglInitialize(surfaceless) failed (EGL error 0x", std::hex, get_error(), ")").what();
      c->dpy_ = EGL_NO_DISPLAY;
      return nullptr;
    }
    if (!bind_api(EGL_OPENGL_API)) {
      *why = "eglBindAPI(EGL_OPENGL_API) failed";
      return nullptr;
    }
    const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                     EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint n = 0;
    if (!choose_config(c->dpy_, config_attribs, &config, 1, &n) || n < 1) {
      *why = "eglChooseConfig found no OpenGL config";
      return nullptr;
    }
    const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                                  EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    c->ctx_ = create_context(c->dpy_, config, EGL_NO_CONTEXT, ctx_attribs);
    if (c->ctx_ == EGL_NO_CONTEXT) {
      *why = MakeError("eglCreateContext(core 3.3) failed (EGL error 0x", std::hex, get_error(), ")").what();
      return nullptr;
    }
    c->MakeCurrent();
    return c;
  }
  ~EglContext() override {
    if (dpy_ != EGL_NO_DISPLAY) {
      make_current_(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      if (ctx_ != EGL_NO_CONTEXT) destroy_context_(dpy_, ctx_);
      terminate_(dpy_);
    }
  }
  void MakeCurrent() override {
    if (!make_current_(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx_)) throw Error("eglMakeCurrent (surfaceless) failed");
  }
  GlProc GetProc(const char* name) override { return reinterpret_cast<GlProc>(get_proc_(name)); }
  Backend backend() const override { return Backend::kEgl; }

 private:
  EglContext() = default;
  PFNEGLGETPROCADDRESSPROC get_proc_ = nullptr;
  PFNEGLMAKECURRENTPROC make_current_ = nullptr;
  PFNEGLDESTROYCONTEXTPROC destroy_context_ = nullptr;
  PFNEGLTERMINATEPROC terminate_ = nullptr;
  EGLDisplay dpy_ = EGL_NO_DISPLAY;
  EGLContext ctx_ = EGL_NO_CONTEXT;
};

}  // namespace

std::unique_ptr<GlContext> CreateGlContext(Backend requested) {
  std::vector<Backend> order;
  if (requested == Backend::kAuto) {
    const char* env = std::getenv("GLAMR_GL_BACKEND");
    const Backend from_env = env && *env ? ParseBackend(env, "$GLAMR_GL_BACKEND") : Backend::kAuto;
    if (from_env == Backend::kAuto) order = {Backend::kOsmesa, Backend::kEgl};
    else order = {from_env};
  } else {
    order = {requested};
  }
  std::string report;
  for (Backend b : order) {
    std::string why;
    std::unique_ptr<GlContext> ctx = b == Backend::kOsmesa ? OsmesaContext::Create(&why) : EglContext::Create(&why);
    if (ctx) return ctx;
    report += std::string(report.empty() ? "" : "; ") + BackendName(b) + ": " + why;
  }
  throw MakeError("render: no off-screen OpenGL 3.3 context (", report,
                  "); install libosmesa6 or libegl-mesa0 (Mesa), or set GLAMR_GL_BACKEND");
}

}  // namespace glamr::render::internal

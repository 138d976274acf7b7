#include "render/bare_loop.h"

#include <vector>

#include "render/gl_api.h"
#include "src/core/error.h"

namespace glamr::render {
namespace {

const char* kVs = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_nrm;
uniform mat4 u_clip_from_world;
uniform mat4 u_cam_from_world;
out vec3 v_nrm_cam;
void main() {
  v_nrm_cam = mat3(u_cam_from_world) * a_nrm;
  gl_Position = u_clip_from_world * vec4(a_pos, 1.0);
}
)";
const char* kFs = R"(#version 330 core
in vec3 v_nrm_cam;
uniform vec3 u_color;
layout(location = 0) out vec4 o_color;
void main() {
  float kd = max(dot(normalize(v_nrm_cam), normalize(vec3(-0.35, -0.6, -0.7))), 0.0);
  o_color = vec4(u_color * (0.35 + 0.65 * kd), 1.0);
}
)";

}  // namespace

struct BareLoop::Impl {
  std::unique_ptr<internal::GlContext> ctx;
  internal::GlApi gl;
  GLuint prog = 0, vao = 0, vbo = 0, ebo = 0, fbo = 0, rb_color = 0, rb_depth = 0;
  GLint u_clip = -1, u_rot = -1, u_color = -1;
  int w = 0, h = 0;
  size_t vbo_bytes = 0, ebo_count = 0;
  std::vector<float> scratch;

  GLuint Shader(GLenum type, const char* src) {
    const GLuint s = gl.CreateShader(type);
    gl.ShaderSource(s, 1, &src, nullptr);
    gl.CompileShader(s);
    GLint ok = 0;
    gl.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) throw Error("bare loop: shader does not compile");
    return s;
  }

  void Resize(int width, int height) {
    if (width == w && height == h) return;
    if (rb_color) gl.DeleteRenderbuffers(1, &rb_color);
    if (rb_depth) gl.DeleteRenderbuffers(1, &rb_depth);
    gl.GenRenderbuffers(1, &rb_color);
    gl.BindRenderbuffer(GL_RENDERBUFFER, rb_color);
    gl.RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    gl.GenRenderbuffers(1, &rb_depth);
    gl.BindRenderbuffer(GL_RENDERBUFFER, rb_depth);
    gl.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb_color);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_depth);
    if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) throw Error("bare loop: framebuffer incomplete");
    w = width, h = height;
  }
};

BareLoop::BareLoop(Backend backend) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.ctx = internal::CreateGlContext(backend);
  m.gl.Load(*m.ctx);
  const GLuint vs = m.Shader(GL_VERTEX_SHADER, kVs), fs = m.Shader(GL_FRAGMENT_SHADER, kFs);
  m.prog = m.gl.CreateProgram();
  m.gl.AttachShader(m.prog, vs);
  m.gl.AttachShader(m.prog, fs);
  m.gl.LinkProgram(m.prog);
  m.u_clip = m.gl.GetUniformLocation(m.prog, "u_clip_from_world");
  m.u_rot = m.gl.GetUniformLocation(m.prog, "u_cam_from_world");
  m.u_color = m.gl.GetUniformLocation(m.prog, "u_color");
  m.gl.GenFramebuffers(1, &m.fbo);
  m.gl.GenVertexArrays(1, &m.vao);
  m.gl.GenBuffers(1, &m.vbo);
  m.gl.GenBuffers(1, &m.ebo);
  m.gl.BindVertexArray(m.vao);
  m.gl.BindBuffer(GL_ARRAY_BUFFER, m.vbo);
  m.gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.ebo);
  m.gl.EnableVertexAttribArray(0);
  m.gl.EnableVertexAttribArray(1);
  m.gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  m.gl.VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<void*>(3 * sizeof(float)));
}

BareLoop::~BareLoop() = default;

void BareLoop::Draw(const Mesh& mesh, const Camera& cam, bool read_bgr, cv::Mat* bgr) {
  Impl& m = *impl_;
  auto& gl = m.gl;
  m.ctx->MakeCurrent();
  m.Resize(cam.width, cam.height);
  // The same normals and interleaving as the renderer (the CPU part of a frame).
  const RowMatX3d n = VertexNormals(mesh.vertices_world, mesh.faces);
  const Eigen::Index N = mesh.vertices_world.rows();
  m.scratch.resize(static_cast<size_t>(6 * N));
  for (Eigen::Index i = 0; i < N; ++i)
    for (int k = 0; k < 3; ++k) {
      m.scratch[6 * i + k] = static_cast<float>(mesh.vertices_world(i, k));
      m.scratch[6 * i + 3 + k] = static_cast<float>(n(i, k));
    }
  gl.BindVertexArray(m.vao);
  gl.BindBuffer(GL_ARRAY_BUFFER, m.vbo);
  const size_t bytes = m.scratch.size() * sizeof(float);
  if (bytes == m.vbo_bytes) {
    gl.BufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(bytes), m.scratch.data());
  } else {
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(bytes), m.scratch.data(), GL_DYNAMIC_DRAW);
    m.vbo_bytes = bytes;
  }
  const size_t count = static_cast<size_t>(3 * mesh.faces.rows());
  if (count != m.ebo_count) {
    gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(count * sizeof(int)), mesh.faces.data(), GL_STATIC_DRAW);
    m.ebo_count = count;
  }
  // OpenCV projection to GL clip space, as in renderer.cc (pixel centres at half-integers).
  const double W = cam.width, H = cam.height, near_m = 0.05, far_m = 100.0;
  Eigen::Matrix4d clip = Eigen::Matrix4d::Zero();
  clip(0, 0) = 2 * cam.K(0, 0) / W;
  clip(0, 1) = 2 * cam.K(0, 1) / W;
  clip(0, 2) = 2 * (cam.K(0, 2) + 0.5) / W - 1;
  clip(1, 1) = 2 * cam.K(1, 1) / H;
  clip(1, 2) = 2 * (cam.K(1, 2) + 0.5) / H - 1;
  clip(2, 2) = (far_m + near_m) / (far_m - near_m);
  clip(2, 3) = -2 * far_m * near_m / (far_m - near_m);
  clip(3, 2) = 1;
  Eigen::Matrix4d cam_from_world = Eigen::Matrix4d::Identity();
  cam_from_world.topRows<3>() = cam.cam_from_world;
  const Eigen::Matrix<float, 4, 4, Eigen::RowMajor> cw = (clip * cam_from_world).cast<float>();
  const Eigen::Matrix<float, 4, 4, Eigen::RowMajor> rot = cam_from_world.cast<float>();

  gl.BindFramebuffer(GL_FRAMEBUFFER, m.fbo);
  gl.Viewport(0, 0, cam.width, cam.height);
  gl.Enable(GL_DEPTH_TEST);
  gl.DepthFunc(GL_LESS);
  gl.DepthMask(GL_TRUE);
  gl.Enable(GL_CULL_FACE);
  gl.FrontFace(GL_CW);
  gl.CullFace(GL_BACK);
  const GLfloat bg[4] = {1.f, 1.f, 1.f, 0.f};
  const GLfloat one = 1.f;
  gl.ClearBufferfv(GL_COLOR, 0, bg);
  gl.ClearBufferfv(GL_DEPTH, 0, &one);
  gl.UseProgram(m.prog);
  gl.UniformMatrix4fv(m.u_clip, 1, GL_TRUE, cw.data());
  gl.UniformMatrix4fv(m.u_rot, 1, GL_TRUE, rot.data());
  gl.Uniform3f(m.u_color, float(mesh.color_rgb[0]), float(mesh.color_rgb[1]), float(mesh.color_rgb[2]));
  gl.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(count), GL_UNSIGNED_INT, nullptr);
  if (read_bgr) {
    bgr->create(cam.height, cam.width, CV_8UC3);
    gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
    gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
    gl.ReadPixels(0, 0, cam.width, cam.height, GL_BGR, GL_UNSIGNED_BYTE, bgr->data);
  } else {
    gl.Finish();
  }
  if (gl.GetError() != GL_NO_ERROR) throw Error("bare loop: GL error while drawing");
}

}  // namespace glamr::render

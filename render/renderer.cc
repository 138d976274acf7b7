// The renderer: one GL 3.3 core program draws everything into a framebuffer object with three
// colour attachments (shaded colour, camera z in metres, instance id) and a depth buffer.
//
// Exact OpenCV projection: the clip matrix maps a camera point to the GL window coordinate
// (u + 0.5, v + 0.5), where (u, v) = K x / z. GL samples pixel centres at half-integers, so the
// pixel (i, j) is covered exactly when OpenCV's pixel centre (i, j) is inside the projected
// triangle. Window y grows with v, so glReadPixels returns row 0 = the image's top row (no
// flip), and the visible winding is clockwise in window coordinates.
#include "render/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>
#include <opencv2/imgproc.hpp>

#include "render/gl_api.h"
#include "src/core/error.h"

namespace glamr::render {

Backend ParseBackend(const std::string& text, const std::string& what) {
  if (text == "auto") return Backend::kAuto;
  if (text == "osmesa") return Backend::kOsmesa;
  if (text == "egl") return Backend::kEgl;
  throw MakeError(what, ": '", text, "' is not a GL backend (auto, osmesa, egl)");
}

const char* BackendName(Backend b) {
  switch (b) {
    case Backend::kAuto: return "auto";
    case Backend::kOsmesa: return "osmesa";
    case Backend::kEgl: return "egl";
  }
  return "?";
}

namespace internal {
void GlApi::Load(GlContext& ctx) {
#define GLAMR_GL_LOAD(type, name)                                                     \
  name = reinterpret_cast<type>(ctx.GetProc("gl" #name));                             \
  if (!name) throw MakeError("render: the GL driver has no gl" #name " (need GL 3.3 core)");
  GLAMR_GL_FUNCTIONS(GLAMR_GL_LOAD)
#undef GLAMR_GL_LOAD
}
}  // namespace internal

namespace {

using internal::GlApi;
using Mat4f = Eigen::Matrix<float, 4, 4, Eigen::RowMajor>;

const char* kMainVs = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_nrm;
layout(location = 2) in vec2 a_uv;
uniform mat4 u_cam_from_model;
uniform mat4 u_normal_cam_from_model;
uniform mat4 u_world_from_model;
uniform mat4 u_clip_from_cam;
out vec3 v_pos_cam;
out vec3 v_nrm_cam;
out vec2 v_uv;
out vec3 v_world;
void main() {
  vec4 pc = u_cam_from_model * vec4(a_pos, 1.0);
  v_pos_cam = pc.xyz;
  v_nrm_cam = mat3(u_normal_cam_from_model) * a_nrm;
  v_uv = a_uv;
  v_world = (u_world_from_model * vec4(a_pos, 1.0)).xyz;
  gl_Position = u_clip_from_cam * pc;
}
)";

// Lights live in the camera frame (x right, y down, z forward): a key light above-left of the
// camera and a weaker fill from the right, so every view is lit the same way.
// Compiled in variants (TEXTURED, PATTERN 0 none / 1 checker / 2 grid) rather than branching on
// uniforms: llvmpipe runs masked-off branches anyway, so every pixel would pay for the texture
// fetch and the ground pattern.
const char* kMainFs = R"(
in vec3 v_pos_cam;
in vec3 v_nrm_cam;
in vec2 v_uv;
in vec3 v_world;
uniform vec4 u_color;
uniform sampler2D u_tex;
uniform int u_instance;
uniform vec3 u_color_b;
uniform float u_cell;
uniform float u_line;
uniform vec4 u_light;
uniform float u_shininess;
uniform int u_phong;
layout(location = 0) out vec4 o_color;
layout(location = 1) out float o_depth;
layout(location = 2) out int o_instance;
void main() {
  vec3 n = normalize(v_nrm_cam);
  if (!gl_FrontFacing) n = -n;
  vec4 albedo = u_color;
#if TEXTURED
  albedo *= texture(u_tex, v_uv);
#endif
#if PATTERN != 0
  // Far away, where a cell shrinks to a few pixels, fade the pattern to its mean colour
  // instead of aliasing into moire.
  vec2 fw = max(fwidth(v_world.xy), vec2(1e-6));
  float fade = clamp(max(fw.x, fw.y) / (0.35 * u_cell) - 0.5, 0.0, 1.0);
#endif
#if PATTERN == 1
  vec2 c = floor(v_world.xy / u_cell);
  albedo.rgb = mix(u_color.rgb, u_color_b, mix(mod(c.x + c.y, 2.0), 0.5, fade));
#elif PATTERN == 2
  {
    vec2 dist = abs(fract(v_world.xy / u_cell + 0.5) - 0.5) * u_cell;
    vec2 half_w = max(vec2(0.5 * u_line), 0.6 * fw);
    vec2 cover = clamp((half_w - dist) / fw + 0.5, 0.0, 1.0);
    float mean_cover = min(1.0, 2.0 * max(0.5 * u_line, 0.6 * max(fw.x, fw.y)) / u_cell * 2.0);
    albedo.rgb = mix(u_color.rgb, u_color_b, mix(max(cover.x, cover.y), mean_cover, fade));
  }
#endif
  vec3 key = normalize(vec3(-0.35, -0.6, -0.7));
  vec3 fill = normalize(vec3(0.7, -0.1, -0.7));
  float kd = max(dot(n, key), 0.0);
  float kf = max(dot(n, fill), 0.0);
  vec3 rgb = albedo.rgb * (u_light.x + u_light.y * kd + u_light.z * kf);
  if (u_phong != 0) {
    vec3 h = normalize(key + normalize(-v_pos_cam));
    rgb += vec3(u_light.w * pow(max(dot(n, h), 0.0), u_shininess));
  }
  o_color = vec4(rgb, albedo.a);
  o_depth = v_pos_cam.z;
  o_instance = u_instance;
}
)";

const char* kBackgroundVs = R"(#version 330 core
void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
)";
// Writes the cleared values into depth_m and instance too, so that it can run with the frame's
// draw buffers bound (see Render: no draw-buffer changes within a frame).
const char* kBackgroundFs = R"(#version 330 core
uniform sampler2D u_bg;
layout(location = 0) out vec4 o_color;
layout(location = 1) out float o_depth;
layout(location = 2) out int o_instance;
void main() {
  o_color = vec4(texelFetch(u_bg, ivec2(gl_FragCoord.xy), 0).rgb, 1.0);
  o_depth = 0.0;
  o_instance = -1;
}
)";

struct MainUniforms {
  GLint cam_from_model, normal_cam_from_model, world_from_model, clip_from_cam, color, tex, instance, color_b, cell, line,
      light, shininess, phong;
};
enum Variant { kPlain = 0, kTextured = 1, kChecker = 2, kGrid = 3, kNumVariants = 4 };

struct MeshGpu {
  GLuint vao = 0, vbo = 0, ebo = 0;
  size_t vbo_bytes = 0;
  std::vector<int> faces;  // what the element buffer holds (re-uploaded only on change)
};

struct GpuPrimitive {
  GLuint vao = 0, vbo = 0, ebo = 0;
  GLsizei count = 0;
};
struct GpuScene {
  std::weak_ptr<const StaticScene> scene;
  std::vector<GpuPrimitive> primitives;
  std::vector<GLuint> textures;
};

// Row-major double 4x4 -> float for glUniformMatrix4fv(..., GL_TRUE, ...).
Mat4f ToFloat(const Eigen::Matrix4d& m) { return m.cast<float>(); }

Eigen::Matrix4d Homogeneous(const Eigen::Matrix<double, 3, 4>& m) {
  Eigen::Matrix4d h = Eigen::Matrix4d::Identity();
  h.topRows<3>() = m;
  return h;
}

// Camera z range of everything in the scene, for near/far.
struct DepthRange {
  double min_pos = std::numeric_limits<double>::infinity();
  double max = 0.0;
  bool crosses = false;  // something lies at or behind the camera plane
  void Add(double z) {
    if (z > 1e-3) min_pos = std::min(min_pos, z);
    else crosses = true;
    max = std::max(max, z);
  }
};

}  // namespace

struct Renderer::Impl {
  std::unique_ptr<internal::GlContext> ctx;
  GlApi gl;
  std::string renderer, version;
  GLuint prog[kNumVariants] = {}, bg_prog = 0;
  MainUniforms prog_u[kNumVariants]{};
  bool frame_uniforms_set[kNumVariants] = {};
  MainUniforms u{};  // of the program in use
  Mat4f frame_clip;
  const Scene* frame_scene = nullptr;
  Eigen::Matrix4d frame_cam_from_world;
  GLint bg_tex_loc = -1;
  GLuint fbo = 0, rb_color = 0, rb_depth_m = 0, rb_instance = 0, rb_z = 0;
  int fb_w = 0, fb_h = 0;
  GLint max_size = 0;
  std::vector<MeshGpu> mesh_gpu;
  MeshGpu ground_gpu, empty_vao;
  GLuint bg_texture = 0;
  std::map<uint64_t, GpuScene> scenes;
  std::vector<float> scratch_vertices;
  std::vector<uint32_t> scratch_indices;

  GLuint Compile(GLenum type, const char* src, const char* what) {
    GLuint s = gl.CreateShader(type);
    gl.ShaderSource(s, 1, &src, nullptr);
    gl.CompileShader(s);
    GLint ok = 0;
    gl.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
      char log[4096] = {0};
      gl.GetShaderInfoLog(s, sizeof(log), nullptr, log);
      throw MakeError("render: shader ", what, " does not compile: ", log);
    }
    return s;
  }
  GLuint Link(const char* vs, const char* fs, const char* what) {
    GLuint v = Compile(GL_VERTEX_SHADER, vs, what), f = Compile(GL_FRAGMENT_SHADER, fs, what);
    GLuint p = gl.CreateProgram();
    gl.AttachShader(p, v);
    gl.AttachShader(p, f);
    gl.LinkProgram(p);
    gl.DeleteShader(v);
    gl.DeleteShader(f);
    GLint ok = 0;
    gl.GetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
      char log[4096] = {0};
      gl.GetProgramInfoLog(p, sizeof(log), nullptr, log);
      throw MakeError("render: program ", what, " does not link: ", log);
    }
    return p;
  }

  void Init() {
    gl.Load(*ctx);
    renderer = reinterpret_cast<const char*>(gl.GetString(GL_RENDERER));
    version = reinterpret_cast<const char*>(gl.GetString(GL_VERSION));
    gl.GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
    for (int v = 0; v < kNumVariants; ++v) {
      const std::string fs = std::string("#version 330 core\n#define TEXTURED ") + (v == kTextured ? "1" : "0") +
                             "\n#define PATTERN " + std::to_string(v == kChecker ? 1 : v == kGrid ? 2 : 0) + "\n" + kMainFs;
      prog[v] = Link(kMainVs, fs.c_str(), "main");
      auto loc = [&](const char* n) { return gl.GetUniformLocation(prog[v], n); };
      prog_u[v] = {loc("u_cam_from_model"), loc("u_normal_cam_from_model"), loc("u_world_from_model"), loc("u_clip_from_cam"),
                   loc("u_color"), loc("u_tex"), loc("u_instance"), loc("u_color_b"), loc("u_cell"), loc("u_line"),
                   loc("u_light"), loc("u_shininess"), loc("u_phong")};
    }
    bg_prog = Link(kBackgroundVs, kBackgroundFs, "background");
    bg_tex_loc = gl.GetUniformLocation(bg_prog, "u_bg");
    gl.GenFramebuffers(1, &fbo);
    gl.GenVertexArrays(1, &empty_vao.vao);
    NewMeshGpu(&ground_gpu);
  }

  void NewMeshGpu(MeshGpu* m) {
    gl.GenVertexArrays(1, &m->vao);
    gl.GenBuffers(1, &m->vbo);
    gl.GenBuffers(1, &m->ebo);
    gl.BindVertexArray(m->vao);
    gl.BindBuffer(GL_ARRAY_BUFFER, m->vbo);
    gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, m->ebo);
    gl.EnableVertexAttribArray(0);
    gl.EnableVertexAttribArray(1);
    gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    gl.VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<void*>(3 * sizeof(float)));
    gl.DisableVertexAttribArray(2);
    gl.BindVertexArray(0);
  }

  void EnsureFramebuffer(int w, int h) {
    if (w == fb_w && h == fb_h) return;
    if (w > max_size || h > max_size)
      throw MakeError("render: camera size ", w, "x", h, " exceeds the driver's limit ", max_size);
    auto make = [&](GLuint* rb, GLenum format) {
      if (*rb) gl.DeleteRenderbuffers(1, rb);
      gl.GenRenderbuffers(1, rb);
      gl.BindRenderbuffer(GL_RENDERBUFFER, *rb);
      gl.RenderbufferStorage(GL_RENDERBUFFER, format, w, h);
    };
    make(&rb_color, GL_RGBA8);
    make(&rb_depth_m, GL_R32F);
    make(&rb_instance, GL_R32I);
    make(&rb_z, GL_DEPTH_COMPONENT24);
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb_color);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER, rb_depth_m);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT2, GL_RENDERBUFFER, rb_instance);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_z);
    const GLenum status = gl.CheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) throw MakeError("render: framebuffer incomplete (0x", std::hex, status, ")");
    fb_w = w;
    fb_h = h;
  }

  GpuScene& Upload(const std::shared_ptr<const StaticScene>& s) {
    // Drop scenes nobody holds any more.
    for (auto it = scenes.begin(); it != scenes.end();) {
      if (it->second.scene.expired() && it->first != s->id) {
        for (GpuPrimitive& p : it->second.primitives) {
          gl.DeleteVertexArrays(1, &p.vao);
          gl.DeleteBuffers(1, &p.vbo);
          gl.DeleteBuffers(1, &p.ebo);
        }
        if (!it->second.textures.empty())
          gl.DeleteTextures(static_cast<GLsizei>(it->second.textures.size()), it->second.textures.data());
        it = scenes.erase(it);
      } else {
        ++it;
      }
    }
    auto found = scenes.find(s->id);
    if (found != scenes.end()) return found->second;
    GpuScene& g = scenes[s->id];
    g.scene = s;
    for (const SceneTexture& t : s->textures) {
      GLuint tex = 0;
      gl.GenTextures(1, &tex);
      gl.BindTexture(GL_TEXTURE_2D, tex);
      gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
      gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, t.width, t.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, t.rgba.data());
      gl.GenerateMipmap(GL_TEXTURE_2D);
      const GLint wrap = t.repeat ? GL_REPEAT : GL_CLAMP_TO_EDGE;
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, wrap);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, wrap);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, t.nearest ? GL_NEAREST : GL_LINEAR);
      g.textures.push_back(tex);
    }
    for (const ScenePrimitive& p : s->primitives) {
      const size_t n = p.positions.size() / 3;
      std::vector<float> inter(8 * n, 0.f);
      for (size_t i = 0; i < n; ++i) {
        for (int k = 0; k < 3; ++k) inter[8 * i + k] = p.positions[3 * i + k];
        for (int k = 0; k < 3; ++k) inter[8 * i + 3 + k] = p.normals[3 * i + k];
        if (!p.uvs.empty()) {
          inter[8 * i + 6] = p.uvs[2 * i];
          inter[8 * i + 7] = p.uvs[2 * i + 1];
        }
      }
      GpuPrimitive gp;
      gl.GenVertexArrays(1, &gp.vao);
      gl.GenBuffers(1, &gp.vbo);
      gl.GenBuffers(1, &gp.ebo);
      gl.BindVertexArray(gp.vao);
      gl.BindBuffer(GL_ARRAY_BUFFER, gp.vbo);
      gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(inter.size() * sizeof(float)), inter.data(), GL_STATIC_DRAW);
      gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, gp.ebo);
      gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(p.indices.size() * sizeof(uint32_t)), p.indices.data(),
                    GL_STATIC_DRAW);
      for (GLuint a = 0; a < 3; ++a) gl.EnableVertexAttribArray(a);
      const GLsizei stride = 8 * sizeof(float);
      gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, nullptr);
      gl.VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(3 * sizeof(float)));
      gl.VertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(6 * sizeof(float)));
      gl.BindVertexArray(0);
      gp.count = static_cast<GLsizei>(p.indices.size());
      g.primitives.push_back(gp);
    }
    return g;
  }

  // Uploads positions + recomputed normals of a world-space mesh into `m`.
  void UploadMesh(const Mesh& mesh, size_t index, MeshGpu* m) {
    const Eigen::Index n = mesh.vertices_world.rows();
    const Eigen::Index f = mesh.faces.rows();
    for (Eigen::Index t = 0; t < f; ++t)
      for (int k = 0; k < 3; ++k) {
        const int i = mesh.faces(t, k);
        if (i < 0 || i >= n)
          throw MakeError("render: scene.meshes[", index, "].faces[", t, "][", k, "] = ", i, " is outside 0..", n - 1);
      }
    const RowMatX3d normals = VertexNormals(mesh.vertices_world, mesh.faces);
    scratch_vertices.resize(static_cast<size_t>(6 * n));
    for (Eigen::Index i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) {
        scratch_vertices[6 * i + k] = static_cast<float>(mesh.vertices_world(i, k));
        scratch_vertices[6 * i + 3 + k] = static_cast<float>(normals(i, k));
      }
    gl.BindVertexArray(m->vao);
    gl.BindBuffer(GL_ARRAY_BUFFER, m->vbo);
    // Same-sized updates reuse the buffer's storage: a fresh allocation every frame costs
    // page faults that show up as a tenth of the frame time.
    const size_t bytes = scratch_vertices.size() * sizeof(float);
    if (bytes == m->vbo_bytes) {
      gl.BufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(bytes), scratch_vertices.data());
    } else {
      gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(bytes), scratch_vertices.data(), GL_DYNAMIC_DRAW);
      m->vbo_bytes = bytes;
    }
    const size_t nidx = static_cast<size_t>(3 * f);
    if (m->faces.size() != nidx || std::memcmp(m->faces.data(), mesh.faces.data(), nidx * sizeof(int)) != 0) {
      m->faces.assign(mesh.faces.data(), mesh.faces.data() + nidx);
      gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(nidx * sizeof(int)), m->faces.data(), GL_STATIC_DRAW);
    }
  }

  // Switches to a program variant (setting this frame's camera and lights on first use) and
  // sets the model transform.
  void Begin(Variant v, const Eigen::Matrix4d& world_from_model) {
    gl.UseProgram(prog[v]);
    u = prog_u[v];
    if (!frame_uniforms_set[v]) {
      frame_uniforms_set[v] = true;
      gl.UniformMatrix4fv(u.clip_from_cam, 1, GL_TRUE, frame_clip.data());
      const Lighting& L = frame_scene->lighting;
      gl.Uniform4f(u.light, float(L.ambient), float(L.diffuse), float(L.fill), float(L.specular));
      gl.Uniform1f(u.shininess, float(L.shininess));
      gl.Uniform1i(u.tex, 0);
    }
    const Eigen::Matrix4d cam_from_model = frame_cam_from_world * world_from_model;
    Eigen::Matrix4d normal = Eigen::Matrix4d::Identity();
    normal.topLeftCorner<3, 3>() = cam_from_model.topLeftCorner<3, 3>().inverse().transpose();
    const Mat4f a = ToFloat(cam_from_model), b = ToFloat(normal), c = ToFloat(world_from_model);
    gl.UniformMatrix4fv(u.cam_from_model, 1, GL_TRUE, a.data());
    gl.UniformMatrix4fv(u.normal_cam_from_model, 1, GL_TRUE, b.data());
    gl.UniformMatrix4fv(u.world_from_model, 1, GL_TRUE, c.data());
  }
  void SetSurface(const Eigen::Vector4d& color, int instance, bool phong) {
    gl.Uniform4f(u.color, float(color[0]), float(color[1]), float(color[2]), float(color[3]));
    gl.Uniform1i(u.instance, instance);
    gl.Uniform1i(u.phong, phong ? 1 : 0);
  }

  void Render(const Scene& scene, const Camera& cam, const ReadbackMask& read, FrameBuffers* out);
};

void Renderer::Impl::Render(const Scene& scene, const Camera& cam, const ReadbackMask& read, FrameBuffers* out_ptr) {
  FrameBuffers& out = *out_ptr;
  if (cam.width <= 0 || cam.height <= 0) throw MakeError("render: camera size ", cam.width, "x", cam.height, " is not positive");
  if (!cam.K.allFinite() || !cam.cam_from_world.allFinite() || cam.K(0, 0) <= 0 || cam.K(1, 1) <= 0)
    throw MakeError("render: camera K must be finite with positive focal lengths");
  if (!scene.background_bgr.empty() && scene.background_bgr.type() != CV_8UC3)
    throw MakeError("render: scene.background_bgr must be CV_8UC3 (BGR), got type ", scene.background_bgr.type());
  ctx->MakeCurrent();
  const int W = cam.width, H = cam.height;
  EnsureFramebuffer(W, H);

  // Near and far from the scene's extent along camera z.
  const Eigen::Matrix3d R = cam.R();
  const Eigen::Vector3d t = cam.t();
  const Eigen::RowVector3d rz = R.row(2);
  DepthRange range;
  for (const Mesh& m : scene.meshes)
    for (Eigen::Index i = 0; i < m.vertices_world.rows(); ++i) range.Add(rz.dot(m.vertices_world.row(i)) + t.z());
  for (const SceneObject& o : scene.objects) {
    if (!o.scene) throw Error("render: scene.objects has an empty scene pointer");
    const Eigen::AlignedBox3d& b = o.scene->bounds;
    if (b.isEmpty()) continue;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner = b.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c));
      range.Add(rz.dot((o.world_from_scene * corner.homogeneous()).head<3>()) + t.z());
    }
  }
  const GroundPlane& gp = scene.ground;
  const bool draw_ground = gp.pattern != GroundPattern::kNone;
  Eigen::Matrix<double, 4, 3> ground_corners;
  if (draw_ground) {
    if (!(gp.half_extent_m > 0) || !(gp.cell_m > 0)) throw Error("render: ground half_extent_m and cell_m must be > 0");
    const double e = gp.half_extent_m;
    const double cx = gp.center_xy.x(), cy = gp.center_xy.y(), z = gp.height_m;
    ground_corners << cx - e, cy - e, z, cx + e, cy - e, z, cx + e, cy + e, z, cx - e, cy + e, z;
    for (int c = 0; c < 4; ++c) range.Add(rz.dot(ground_corners.row(c)) + t.z());
  }
  double far_m = cam.far_m > 0 ? cam.far_m : (range.max > 0 ? range.max * 1.02 + 0.05 : 100.0);
  double near_m = cam.near_m;
  if (near_m <= 0) {
    near_m = std::isfinite(range.min_pos) ? range.min_pos * 0.9 : far_m * 1e-3;
    // Something straddles the camera plane (a ground under the camera, a room around it):
    // its nearest visible point is unknown, so keep near small but depth precision usable.
    if (range.crosses) near_m = std::min(near_m, std::clamp(far_m * 1e-3, 0.01, 0.1));
    near_m = std::max(near_m, far_m * 1e-5);
  }
  if (!(far_m > near_m)) throw MakeError("render: far (", far_m, ") must exceed near (", near_m, ")");

  const Eigen::Matrix3d& K = cam.K;
  Eigen::Matrix4d clip = Eigen::Matrix4d::Zero();
  clip(0, 0) = 2 * K(0, 0) / W;
  clip(0, 1) = 2 * K(0, 1) / W;
  clip(0, 2) = 2 * (K(0, 2) + 0.5) / W - 1;
  clip(1, 1) = 2 * K(1, 1) / H;
  clip(1, 2) = 2 * (K(1, 2) + 0.5) / H - 1;
  clip(2, 2) = (far_m + near_m) / (far_m - near_m);
  clip(2, 3) = -2 * far_m * near_m / (far_m - near_m);
  clip(3, 2) = 1;
  const Eigen::Matrix4d cam_from_world = Homogeneous(cam.cam_from_world);

  gl.BindFramebuffer(GL_FRAMEBUFFER, fbo);
  gl.Viewport(0, 0, W, H);
  // Only the attachments that will be read are drawn: llvmpipe then compiles the other
  // outputs away (a colour-only frame, as for videos, is cheaper). The draw buffers stay the
  // same for the whole frame: in llvmpipe every framebuffer change ends the scene, so a
  // change after the clear would run the clears as a pass of their own over the whole
  // frame (at 1920x1080 that was a third of the frame time). What only colour may receive
  // (background, transparent meshes) is masked with glColorMaski instead.
  const GLenum all_buffers[3] = {GL_COLOR_ATTACHMENT0, GLenum(read.depth ? GL_COLOR_ATTACHMENT1 : GL_NONE),
                                 GLenum(read.instance ? GL_COLOR_ATTACHMENT2 : GL_NONE)};
  gl.DrawBuffers(3, all_buffers);
  gl.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  gl.DepthMask(GL_TRUE);
  const GLfloat bg[4] = {float(scene.background_rgb[0]), float(scene.background_rgb[1]), float(scene.background_rgb[2]), 0.f};
  const GLfloat zero[4] = {0.f, 0.f, 0.f, 0.f};
  const GLint none[4] = {kNoInstance, 0, 0, 0};
  const GLfloat one = 1.f;
  gl.ClearBufferfv(GL_COLOR, 0, bg);
  if (read.depth) gl.ClearBufferfv(GL_COLOR, 1, zero);
  if (read.instance) gl.ClearBufferiv(GL_COLOR, 2, none);
  gl.ClearBufferfv(GL_DEPTH, 0, &one);

  if (!scene.background_bgr.empty()) {
    cv::Mat img = scene.background_bgr;
    if (img.cols != W || img.rows != H) cv::resize(scene.background_bgr, img, cv::Size(W, H), 0, 0, cv::INTER_AREA);
    if (!img.isContinuous()) img = img.clone();
    if (!bg_texture) gl.GenTextures(1, &bg_texture);
    gl.ActiveTexture(GL_TEXTURE0);
    gl.BindTexture(GL_TEXTURE_2D, bg_texture);
    gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, W, H, 0, GL_BGR, GL_UNSIGNED_BYTE, img.data);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    gl.Disable(GL_DEPTH_TEST);
    gl.Disable(GL_BLEND);
    gl.Disable(GL_CULL_FACE);
    gl.UseProgram(bg_prog);
    gl.Uniform1i(bg_tex_loc, 0);
    gl.BindVertexArray(empty_vao.vao);
    gl.DrawArrays(GL_TRIANGLES, 0, 3);
  }

  frame_clip = ToFloat(clip);
  frame_scene = &scene;
  frame_cam_from_world = cam_from_world;
  for (bool& b : frame_uniforms_set) b = false;
  gl.Enable(GL_DEPTH_TEST);
  gl.DepthFunc(GL_LESS);
  gl.Disable(GL_BLEND);
  gl.FrontFace(GL_CW);  // see the file comment: the y flip mirrors the winding
  gl.CullFace(GL_BACK);

  while (mesh_gpu.size() < scene.meshes.size()) {
    mesh_gpu.emplace_back();
    NewMeshGpu(&mesh_gpu.back());
  }
  std::vector<std::pair<double, size_t>> transparent;
  for (size_t i = 0; i < scene.meshes.size(); ++i) {
    const Mesh& m = scene.meshes[i];
    if (m.vertices_world.rows() == 0 || m.faces.rows() == 0) continue;
    if (m.instance_id < 0) throw MakeError("render: scene.meshes[", i, "].instance_id = ", m.instance_id, " must be >= 0");
    if (!(m.alpha >= 0.0 && m.alpha <= 1.0)) throw MakeError("render: scene.meshes[", i, "].alpha = ", m.alpha, " is outside [0, 1]");
    UploadMesh(m, i, &mesh_gpu[i]);
    if (m.alpha < 1.0) {
      const Eigen::Vector3d c = m.vertices_world.colwise().mean().transpose();
      transparent.emplace_back(rz.dot(c) + t.z(), i);
      continue;
    }
    Begin(kPlain, Eigen::Matrix4d::Identity());
    SetSurface(Eigen::Vector4d(m.color_rgb[0], m.color_rgb[1], m.color_rgb[2], 1.0), m.instance_id, m.phong);
    if (m.two_sided) gl.Disable(GL_CULL_FACE);
    else gl.Enable(GL_CULL_FACE);
    gl.VertexAttrib2f(2, 0.f, 0.f);
    gl.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(3 * m.faces.rows()), GL_UNSIGNED_INT, nullptr);
  }

  for (const SceneObject& o : scene.objects) {
    GpuScene& g = Upload(o.scene);
    for (size_t i = 0; i < g.primitives.size(); ++i) {
      const ScenePrimitive& p = o.scene->primitives[i];
      Begin(p.texture >= 0 ? kTextured : kPlain, o.world_from_scene);
      SetSurface(p.base_color.cast<double>(), o.instance_id, false);
      if (p.texture >= 0) {
        gl.ActiveTexture(GL_TEXTURE0);
        gl.BindTexture(GL_TEXTURE_2D, g.textures[static_cast<size_t>(p.texture)]);
      }
      if (p.double_sided) gl.Disable(GL_CULL_FACE);
      else gl.Enable(GL_CULL_FACE);
      gl.BindVertexArray(g.primitives[i].vao);
      gl.DrawElements(GL_TRIANGLES, g.primitives[i].count, GL_UNSIGNED_INT, nullptr);
    }
  }

  // The ground last among opaque things: early depth tests skip what bodies and scenes
  // cover, and a glTF floor on the same plane wins instead of z-fighting.
  if (draw_ground) {
    float quad[4 * 6];
    for (int c = 0; c < 4; ++c) {
      for (int k = 0; k < 3; ++k) quad[6 * c + k] = float(ground_corners(c, k));
      quad[6 * c + 3] = 0.f;
      quad[6 * c + 4] = 0.f;
      quad[6 * c + 5] = 1.f;
    }
    const uint32_t idx[6] = {0, 1, 2, 0, 2, 3};
    gl.BindVertexArray(ground_gpu.vao);
    gl.BindBuffer(GL_ARRAY_BUFFER, ground_gpu.vbo);
    gl.BufferData(GL_ARRAY_BUFFER, sizeof(quad), quad, GL_STREAM_DRAW);
    gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, sizeof(idx), idx, GL_STREAM_DRAW);
    gl.VertexAttrib2f(2, 0.f, 0.f);
    Begin(gp.pattern == GroundPattern::kChecker ? kChecker : kGrid, Eigen::Matrix4d::Identity());
    SetSurface(Eigen::Vector4d(gp.color_a_rgb[0], gp.color_a_rgb[1], gp.color_a_rgb[2], 1.0), gp.instance_id, false);
    gl.Uniform3f(u.color_b, float(gp.color_b_rgb[0]), float(gp.color_b_rgb[1]), float(gp.color_b_rgb[2]));
    gl.Uniform1f(u.cell, float(gp.cell_m));
    gl.Uniform1f(u.line, float(gp.line_width_m));
    gl.Disable(GL_CULL_FACE);
    gl.DrawElements(GL_TRIANGLES, 6, GL_UNSIGNED_INT, nullptr);
  }

  // Transparent meshes far to near; each blends only its nearest surface (a depth pre-pass
  // of its own), and none of them writes depth_m or instance.
  if (!transparent.empty()) {
    std::sort(transparent.begin(), transparent.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    gl.ColorMaski(1, GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    gl.ColorMaski(2, GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    gl.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    for (const auto& [z, i] : transparent) {
      (void)z;
      const Mesh& m = scene.meshes[i];
      // Its buffers were filled in the opaque loop above.
      gl.BindVertexArray(mesh_gpu[i].vao);
      Begin(kPlain, Eigen::Matrix4d::Identity());
      SetSurface(Eigen::Vector4d(m.color_rgb[0], m.color_rgb[1], m.color_rgb[2], m.alpha), m.instance_id, m.phong);
      if (m.two_sided) gl.Disable(GL_CULL_FACE);
      else gl.Enable(GL_CULL_FACE);
      const GLsizei count = static_cast<GLsizei>(3 * m.faces.rows());
      gl.ColorMaski(0, GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
      gl.DepthMask(GL_TRUE);
      gl.DepthFunc(GL_LESS);
      gl.Disable(GL_BLEND);
      gl.DrawElements(GL_TRIANGLES, count, GL_UNSIGNED_INT, nullptr);
      gl.ColorMaski(0, GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
      gl.DepthMask(GL_FALSE);
      gl.DepthFunc(GL_LEQUAL);
      gl.Enable(GL_BLEND);
      gl.DrawElements(GL_TRIANGLES, count, GL_UNSIGNED_INT, nullptr);
    }
    gl.Disable(GL_BLEND);
    gl.DepthMask(GL_TRUE);
    gl.DepthFunc(GL_LESS);
    gl.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  }
  gl.BindVertexArray(0);

  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  // create() keeps a buffer of the right size and type (unless shared): no page faults.
  if (!read.bgr) out.bgr.release();
  if (!read.depth) out.depth_m.release();
  if (!read.instance) out.instance.release();
  if (read.bgr) {
    out.bgr.create(H, W, CV_8UC3);
    gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
    gl.ReadPixels(0, 0, W, H, GL_BGR, GL_UNSIGNED_BYTE, out.bgr.data);
  }
  if (read.depth) {
    out.depth_m.create(H, W, CV_32F);
    gl.ReadBuffer(GL_COLOR_ATTACHMENT1);
    gl.ReadPixels(0, 0, W, H, GL_RED, GL_FLOAT, out.depth_m.data);
  }
  if (read.instance) {
    out.instance.create(H, W, CV_32S);
    gl.ReadBuffer(GL_COLOR_ATTACHMENT2);
    gl.ReadPixels(0, 0, W, H, GL_RED_INTEGER, GL_INT, out.instance.data);
  }
  if (!read.bgr && !read.depth && !read.instance) gl.Finish();
  const GLenum err = gl.GetError();
  if (err != GL_NO_ERROR) throw MakeError("render: GL error 0x", std::hex, err, " while rendering a frame");
}

Renderer::Renderer(const RendererOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->ctx = internal::CreateGlContext(options.backend);
  impl_->Init();
  static std::once_flag logged;
  if (options.log_renderer) {
    std::call_once(logged, [&] {
      std::fprintf(stderr, "glamr: render: %s context, GL_RENDERER %s, GL_VERSION %s\n", BackendName(backend()),
                   impl_->renderer.c_str(), impl_->version.c_str());
    });
  }
}

Renderer::~Renderer() = default;

FrameBuffers Renderer::RenderFrame(const Scene& scene, const Camera& camera, const ReadbackMask& read) {
  FrameBuffers out;
  impl_->Render(scene, camera, read, &out);
  return out;
}

void Renderer::RenderFrameInto(const Scene& scene, const Camera& camera, FrameBuffers* out, const ReadbackMask& read) {
  impl_->Render(scene, camera, read, out);
}

Backend Renderer::backend() const { return impl_->ctx->backend(); }
const std::string& Renderer::gl_renderer() const { return impl_->renderer; }
const std::string& Renderer::gl_version() const { return impl_->version; }

}  // namespace glamr::render

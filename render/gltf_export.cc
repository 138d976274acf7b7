// glTF writing through tinygltf: one buffer, one accessor per array, the skin's joints in SMPL
// order, one animation whose samplers share a time accessor.
#include "render/gltf_export.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/rotation.h"

namespace glamr::render {
namespace {

// Appends arrays to the one buffer and describes them with buffer views and accessors.
class BufferBuilder {
 public:
  explicit BufferBuilder(tinygltf::Model* model) : m_(model) { m_->buffers.emplace_back(); }

  // `count` elements of `type` (TINYGLTF_TYPE_*) with `component` (TINYGLTF_COMPONENT_TYPE_*).
  int Add(const void* data, size_t bytes, int component, int type, size_t count, int target = 0,
          const std::vector<double>& min = {}, const std::vector<double>& max = {}) {
    std::vector<unsigned char>& buf = m_->buffers[0].data;
    while (buf.size() % 4) buf.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = buf.size();
    view.byteLength = bytes;
    view.target = target;
    const auto* p = static_cast<const unsigned char*>(data);
    buf.insert(buf.end(), p, p + bytes);
    m_->bufferViews.push_back(view);
    tinygltf::Accessor a;
    a.bufferView = static_cast<int>(m_->bufferViews.size()) - 1;
    a.componentType = component;
    a.type = type;
    a.count = count;
    a.minValues = min;
    a.maxValues = max;
    m_->accessors.push_back(a);
    return static_cast<int>(m_->accessors.size()) - 1;
  }
  int Floats(const std::vector<float>& v, int type, int ncomp, int target = 0, bool bounds = false) {
    std::vector<double> lo, hi;
    if (bounds) {
      lo.assign(ncomp, 1e300);
      hi.assign(ncomp, -1e300);
      for (size_t i = 0; i < v.size(); ++i) {
        lo[i % ncomp] = std::min(lo[i % ncomp], static_cast<double>(v[i]));
        hi[i % ncomp] = std::max(hi[i % ncomp], static_cast<double>(v[i]));
      }
    }
    return Add(v.data(), v.size() * sizeof(float), TINYGLTF_COMPONENT_TYPE_FLOAT, type, v.size() / ncomp, target, lo, hi);
  }

 private:
  tinygltf::Model* m_;
};

// glTF quaternion (x, y, z, w) of a rotation matrix, in the hemisphere of `previous`.
Eigen::Vector4d GltfQuat(const Eigen::Matrix3d& R, const Eigen::Vector4d* previous) {
  const Vec4 q = rot::MatrixToQuat<double>(R);  // (w, x, y, z)
  Eigen::Vector4d out(q[1], q[2], q[3], q[0]);
  if (previous && out.dot(*previous) < 0) out = -out;
  return out;
}

int AddMaterial(tinygltf::Model* m, const std::string& name, const Eigen::Vector4d& rgba, bool unlit_line = false) {
  tinygltf::Material mat;
  mat.name = name;
  mat.pbrMetallicRoughness.baseColorFactor = {rgba[0], rgba[1], rgba[2], rgba[3]};
  mat.pbrMetallicRoughness.metallicFactor = 0.0;
  mat.pbrMetallicRoughness.roughnessFactor = unlit_line ? 1.0 : 0.7;
  if (rgba[3] < 1.0) mat.alphaMode = "BLEND";
  m->materials.push_back(mat);
  return static_cast<int>(m->materials.size()) - 1;
}

void AddChannel(tinygltf::Animation* anim, int node, const std::string& path, int input, int output) {
  tinygltf::AnimationSampler s;
  s.input = input;
  s.output = output;
  s.interpolation = "LINEAR";
  anim->samplers.push_back(s);
  tinygltf::AnimationChannel c;
  c.sampler = static_cast<int>(anim->samplers.size()) - 1;
  c.target_node = node;
  c.target_path = path;
  anim->channels.push_back(c);
}

int AddNode(tinygltf::Model* m, tinygltf::Node n) {
  m->nodes.push_back(std::move(n));
  return static_cast<int>(m->nodes.size()) - 1;
}

}  // namespace

Eigen::VectorXd GltfRestBetas(const BodyModel& model, const BodyMotion& motion) {
  Eigen::VectorXd b = Eigen::VectorXd::Zero(model.num_betas());
  if (motion.betas.rows() == 0) return b;
  const Eigen::VectorXd mean = motion.betas.colwise().mean().transpose();
  const Eigen::Index n = std::min<Eigen::Index>(mean.size(), b.size());
  b.head(n) = mean.head(n);
  return b;
}

GltfExportStats WriteAnimatedGltf(const GltfAnimation& animation, const std::string& path) {
  if (animation.people.empty() && animation.cameras.empty()) throw MakeError(path, ": nothing to write (no people, no cameras)");
  std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (ext != ".glb" && (path.size() < 5 || path.substr(path.size() - 5) != ".gltf"))
    throw MakeError(path, ": the file name must end in .glb (binary) or .gltf");
  const bool binary = ext == ".glb";
  if (!(animation.fps > 0)) throw MakeError(path, ": fps ", animation.fps, " must be > 0");
  const int T = !animation.people.empty() ? animation.people[0].motion.num_frames()
                                          : static_cast<int>(animation.cameras[0].cam_from_world.size());
  if (T < 1) throw MakeError(path, ": no frames");
  GltfExportStats stats;
  stats.frames = T;
  stats.joints = kNumJoints;

  tinygltf::Model m;
  m.asset.version = "2.0";
  m.asset.generator = std::string("glamr ") + GLAMR_VERSION;
  BufferBuilder bb(&m);
  tinygltf::Animation anim;
  anim.name = "motion";

  std::vector<float> times(static_cast<size_t>(T));
  for (int t = 0; t < T; ++t) times[t] = static_cast<float>(t / animation.fps);
  const int time_acc = bb.Floats(times, TINYGLTF_TYPE_SCALAR, 1, 0, true);

  // The world root: z-up (x, y, z) becomes glTF's y-up (x, z, -y), a -90 degree turn about x.
  tinygltf::Node world;
  world.name = "glamr_world_z_up";
  world.rotation = {-std::sqrt(0.5), 0.0, 0.0, std::sqrt(0.5)};
  const int world_node = AddNode(&m, world);

  for (const GltfPerson& person : animation.people) {
    const BodyModel& model = person.model ? *person.model : DefaultBodyModel();
    const BodyMotion& mo = person.motion;
    if (mo.num_frames() != T || mo.root_orient.rows() != T || mo.pose_body.rows() != T || mo.pose_body.cols() != 69 ||
        mo.trans.cols() != 3 || mo.root_orient.cols() != 3)
      throw MakeError(path, ": person '", person.name, "' has ", mo.num_frames(), " frames (trans ", mo.trans.rows(), "x",
                      mo.trans.cols(), ", root_orient ", mo.root_orient.rows(), "x", mo.root_orient.cols(), ", pose_body ",
                      mo.pose_body.rows(), "x", mo.pose_body.cols(), "), expected ", T, " frames");
    if (mo.betas.rows() != 1 && mo.betas.rows() != T && mo.betas.cols() > 0)
      throw MakeError(path, ": person '", person.name, "' has ", mo.betas.rows(), " rows of betas, expected 1 or ", T);
    const Eigen::VectorXd betas = GltfRestBetas(model, mo);
    const RowMatX3d v = ShapedVertices(model, betas);
    const JointMat J = model.j_regressor * v;
    const int N = model.num_vertices();
    stats.vertices += N;
    stats.pose_blend_dropped |= model.has_pose_blend();

    // Mesh: positions, normals, 4 joint influences, triangles.
    std::vector<float> pos(3 * static_cast<size_t>(N)), nrm(3 * static_cast<size_t>(N), 0.f), wts(4 * static_cast<size_t>(N));
    std::vector<uint16_t> jts(4 * static_cast<size_t>(N));
    for (int i = 0; i < N; ++i)
      for (int c = 0; c < 3; ++c) pos[3 * i + c] = static_cast<float>(v(i, c));
    std::vector<uint32_t> idx;
    idx.reserve(3 * static_cast<size_t>(model.faces.rows()));
    for (Eigen::Index f = 0; f < model.faces.rows(); ++f) {
      const int a = model.faces(f, 0), b = model.faces(f, 1), c = model.faces(f, 2);
      const Eigen::Vector3d n = (v.row(b) - v.row(a)).cross(v.row(c) - v.row(a));  // area-weighted
      for (int k : {a, b, c})
        for (int d = 0; d < 3; ++d) nrm[3 * k + d] += static_cast<float>(n[d]);
      idx.insert(idx.end(), {static_cast<uint32_t>(a), static_cast<uint32_t>(b), static_cast<uint32_t>(c)});
    }
    for (int i = 0; i < N; ++i) {
      float* n = &nrm[3 * i];
      const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      if (len > 0) n[0] /= len, n[1] /= len, n[2] /= len;
      else n[1] = 1.f;
      // The 4 largest weights, renormalised.
      std::array<std::pair<double, int>, kNumJoints> w;
      int nonzero = 0;
      for (int j = 0; j < kNumJoints; ++j) {
        w[j] = {model.weights(i, j), j};
        nonzero += model.weights(i, j) > 1e-12;
      }
      std::partial_sort(w.begin(), w.begin() + 4, w.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
      stats.vertices_over_4_influences += nonzero > 4;
      const double sum = w[0].first + w[1].first + w[2].first + w[3].first;
      for (int k = 0; k < 4; ++k) {
        jts[4 * i + k] = static_cast<uint16_t>(w[k].first > 0 ? w[k].second : 0);
        wts[4 * i + k] = static_cast<float>(sum > 0 ? w[k].first / sum : (k == 0 ? 1.0 : 0.0));
      }
    }
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.attributes["POSITION"] = bb.Floats(pos, TINYGLTF_TYPE_VEC3, 3, TINYGLTF_TARGET_ARRAY_BUFFER, true);
    prim.attributes["NORMAL"] = bb.Floats(nrm, TINYGLTF_TYPE_VEC3, 3, TINYGLTF_TARGET_ARRAY_BUFFER);
    prim.attributes["JOINTS_0"] = bb.Add(jts.data(), jts.size() * 2, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC4,
                                         static_cast<size_t>(N), TINYGLTF_TARGET_ARRAY_BUFFER);
    prim.attributes["WEIGHTS_0"] = bb.Floats(wts, TINYGLTF_TYPE_VEC4, 4, TINYGLTF_TARGET_ARRAY_BUFFER);
    prim.indices = bb.Add(idx.data(), idx.size() * 4, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, idx.size(),
                          TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    prim.material = AddMaterial(&m, person.name + "_material", person.color_rgba);
    tinygltf::Mesh mesh;
    mesh.name = person.name + "_mesh";
    mesh.primitives.push_back(prim);
    m.meshes.push_back(mesh);

    // Skeleton: one node per SMPL joint, children after parents (SMPL's order already is).
    std::array<int, kNumJoints> node{};
    for (int j = 0; j < kNumJoints; ++j) {
      tinygltf::Node n;
      n.name = person.name + "_" + kSmplJointNames[j];
      const int parent = model.parents[j];
      const Eigen::Vector3d off = parent < 0 ? Eigen::Vector3d(J.row(0).transpose()) : Eigen::Vector3d((J.row(j) - J.row(parent)).transpose());
      n.translation = {off.x(), off.y(), off.z()};
      node[j] = AddNode(&m, n);
      if (parent < 0) m.nodes[world_node].children.push_back(node[j]);
      else m.nodes[node[parent]].children.push_back(node[j]);
    }
    std::vector<float> ibm(16 * kNumJoints, 0.f);
    for (int j = 0; j < kNumJoints; ++j) {  // column-major: identity with translation -J_j
      float* M = &ibm[16 * j];
      M[0] = M[5] = M[10] = M[15] = 1.f;
      for (int c = 0; c < 3; ++c) M[12 + c] = static_cast<float>(-J(j, c));
    }
    tinygltf::Skin skin;
    skin.name = person.name + "_skin";
    skin.inverseBindMatrices = bb.Floats(ibm, TINYGLTF_TYPE_MAT4, 16);
    skin.joints.assign(node.begin(), node.end());
    skin.skeleton = node[0];
    m.skins.push_back(skin);
    tinygltf::Node mesh_node;
    mesh_node.name = person.name;
    mesh_node.mesh = static_cast<int>(m.meshes.size()) - 1;
    mesh_node.skin = static_cast<int>(m.skins.size()) - 1;
    m.nodes[world_node].children.push_back(AddNode(&m, mesh_node));

    // Animation: every joint's rotation per frame, the root's translation J_0 + trans.
    std::vector<float> root_t(3 * static_cast<size_t>(T));
    for (int t = 0; t < T; ++t)
      for (int c = 0; c < 3; ++c) root_t[3 * t + c] = static_cast<float>(J(0, c) + mo.trans(t, c));
    AddChannel(&anim, node[0], "translation", time_acc, bb.Floats(root_t, TINYGLTF_TYPE_VEC3, 3));
    for (int j = 0; j < kNumJoints; ++j) {
      std::vector<float> q(4 * static_cast<size_t>(T));
      Eigen::Vector4d prev;
      for (int t = 0; t < T; ++t) {
        const Eigen::Vector3d aa = j == 0 ? Eigen::Vector3d(mo.root_orient.row(t).transpose())
                                          : Eigen::Vector3d(mo.pose_body.row(t).segment<3>(3 * (j - 1)).transpose());
        const Eigen::Vector4d g = GltfQuat(rot::AxisAngleToMatrix<double>(aa), t ? &prev : nullptr);
        for (int c = 0; c < 4; ++c) q[4 * t + c] = static_cast<float>(g[c]);
        prev = g;
      }
      AddChannel(&anim, node[j], "rotation", time_acc, bb.Floats(q, TINYGLTF_TYPE_VEC4, 4));
    }
    ++stats.people;
  }

  for (const GltfCameraPath& cam : animation.cameras) {
    if (static_cast<int>(cam.cam_from_world.size()) != T)
      throw MakeError(path, ": camera '", cam.name, "' has ", cam.cam_from_world.size(), " frames, expected ", T);
    if (cam.width <= 0 || cam.height <= 0 || !(cam.K(1, 1) > 0))
      throw MakeError(path, ": camera '", cam.name, "' needs an image size and a focal length > 0");
    tinygltf::Camera c;
    c.name = cam.name;
    c.type = "perspective";
    c.perspective.yfov = 2.0 * std::atan(0.5 * cam.height / cam.K(1, 1));
    c.perspective.aspectRatio = static_cast<double>(cam.width) / cam.height;
    c.perspective.znear = 0.05;
    c.perspective.zfar = 200.0;
    m.cameras.push_back(c);
    // glTF cameras look down -z with y up: world_from_cam (OpenCV) times diag(1, -1, -1).
    std::vector<float> tr(3 * static_cast<size_t>(T)), q(4 * static_cast<size_t>(T));
    Eigen::Vector4d prev;
    for (int t = 0; t < T; ++t) {
      const Eigen::Matrix3d R_cw = cam.cam_from_world[t].leftCols<3>();
      const Eigen::Vector3d centre = -R_cw.transpose() * cam.cam_from_world[t].col(3);
      const Eigen::Matrix3d R = R_cw.transpose() * Eigen::Vector3d(1, -1, -1).asDiagonal();
      const Eigen::Vector4d g = GltfQuat(R, t ? &prev : nullptr);
      prev = g;
      for (int k = 0; k < 3; ++k) tr[3 * t + k] = static_cast<float>(centre[k]);
      for (int k = 0; k < 4; ++k) q[4 * t + k] = static_cast<float>(g[k]);
    }
    tinygltf::Node n;
    n.name = cam.name;
    n.camera = static_cast<int>(m.cameras.size()) - 1;
    n.translation = {tr[0], tr[1], tr[2]};
    n.rotation = {q[0], q[1], q[2], q[3]};
    const int cam_node = AddNode(&m, n);
    m.nodes[world_node].children.push_back(cam_node);
    AddChannel(&anim, cam_node, "translation", time_acc, bb.Floats(tr, TINYGLTF_TYPE_VEC3, 3));
    AddChannel(&anim, cam_node, "rotation", time_acc, bb.Floats(q, TINYGLTF_TYPE_VEC4, 4));
    // The path of the camera centres as a line strip.
    tinygltf::Primitive line;
    line.mode = TINYGLTF_MODE_LINE_STRIP;
    line.attributes["POSITION"] = bb.Floats(tr, TINYGLTF_TYPE_VEC3, 3, TINYGLTF_TARGET_ARRAY_BUFFER, true);
    line.material = AddMaterial(&m, cam.name + "_path_material", {cam.color_rgb[0], cam.color_rgb[1], cam.color_rgb[2], 1.0}, true);
    tinygltf::Mesh path_mesh;
    path_mesh.name = cam.name + "_path";
    path_mesh.primitives.push_back(line);
    m.meshes.push_back(path_mesh);
    tinygltf::Node pn;
    pn.name = cam.name + "_path";
    pn.mesh = static_cast<int>(m.meshes.size()) - 1;
    m.nodes[world_node].children.push_back(AddNode(&m, pn));
    ++stats.cameras;
  }

  m.animations.push_back(anim);
  tinygltf::Scene scene;
  scene.name = "glamr";
  scene.nodes = {world_node};
  m.scenes.push_back(scene);
  m.defaultScene = 0;
  m.buffers[0].name = "data";

  AtomicWriteWith(path, [&](const std::string& tmp) {
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToFile(&m, tmp, /*embedImages=*/true, /*embedBuffers=*/true, /*prettyPrint=*/!binary, binary))
      throw MakeError(path, ": tinygltf could not write the file");
  });
  return stats;
}

}  // namespace glamr::render

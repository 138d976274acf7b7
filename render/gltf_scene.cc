// glTF loading through tinygltf (Debian's libtinygltf, which decodes images with stb).
#include "render/gltf_scene.h"

#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <atomic>
#include <cstring>
#include <functional>

#include "src/core/error.h"

namespace glamr::render {
namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Elements of one accessor: beyond this a file is corrupt (or hostile), not a scene.
constexpr size_t kMaxElements = size_t(1) << 24;

const tinygltf::BufferView& View(const tinygltf::Model& m, int i, const std::string& where) {
  if (i < 0 || i >= static_cast<int>(m.bufferViews.size())) throw MakeError(where, ": bufferView ", i, " does not exist");
  return m.bufferViews[static_cast<size_t>(i)];
}
const tinygltf::Buffer& Buffer(const tinygltf::Model& m, int i, const std::string& where) {
  if (i < 0 || i >= static_cast<int>(m.buffers.size())) throw MakeError(where, ": buffer ", i, " does not exist");
  return m.buffers[static_cast<size_t>(i)];
}

// The bytes [offsets, + stride (count - 1) + element) must lie in the buffer; computed without
// overflow (the offsets, stride and count are the file's).
void CheckSpan(size_t view_offset, size_t accessor_offset, size_t stride, size_t count, size_t element, size_t buffer_size,
               const std::string& where, int index, int buffer) {
  if (count == 0) return;
  const size_t limit = buffer_size;
  bool ok = view_offset <= limit && accessor_offset <= limit - view_offset;
  size_t end = ok ? view_offset + accessor_offset : 0;
  ok = ok && element <= limit - end;
  end += ok ? element : 0;
  ok = ok && (count - 1 == 0 || stride <= (limit - end) / (count - 1));
  if (!ok) throw MakeError(where, ": accessor ", index, " reads past the end of buffer ", buffer);
}

// Reads accessor `index` as `want` floats per element (normalized integers mapped to [0, 1]).
std::vector<float> ReadFloats(const tinygltf::Model& m, int index, int want, const std::string& where) {
  if (index < 0 || index >= static_cast<int>(m.accessors.size())) throw MakeError(where, ": accessor ", index, " does not exist");
  const tinygltf::Accessor& a = m.accessors[static_cast<size_t>(index)];
  if (a.sparse.isSparse) throw MakeError(where, ": sparse accessors are not supported");
  const int ncomp = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type));
  if (ncomp != want) throw MakeError(where, ": accessor ", index, " has ", ncomp, " components, expected ", want);
  if (a.count > kMaxElements) throw MakeError(where, ": accessor ", index, " claims ", a.count, " elements (at most ", kMaxElements, ")");
  if (a.bufferView < 0) return std::vector<float>(a.count * static_cast<size_t>(want), 0.f);
  const tinygltf::BufferView& bv = View(m, a.bufferView, where);
  const tinygltf::Buffer& buf = Buffer(m, bv.buffer, where);
  const int csize = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(a.componentType));
  if (csize <= 0) throw MakeError(where, ": accessor ", index, " has an unknown component type ", a.componentType);
  const size_t stride = bv.byteStride ? bv.byteStride : static_cast<size_t>(csize * ncomp);
  CheckSpan(bv.byteOffset, a.byteOffset, stride, a.count, static_cast<size_t>(csize * ncomp), buf.data.size(), where, index, bv.buffer);
  const size_t start = bv.byteOffset + a.byteOffset;
  std::vector<float> out(a.count * static_cast<size_t>(want));
  for (size_t i = 0; i < a.count; ++i) {
    const unsigned char* p = buf.data.data() + start + stride * i;
    for (int k = 0; k < want; ++k) {
      const unsigned char* q = p + csize * k;
      float v = 0.f;
      switch (a.componentType) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: std::memcpy(&v, q, 4); break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: v = *q / 255.f; break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
          uint16_t s;
          std::memcpy(&s, q, 2);
          v = s / 65535.f;
          break;
        }
        default: throw MakeError(where, ": accessor ", index, " component type ", a.componentType, " is not supported here");
      }
      out[i * static_cast<size_t>(want) + static_cast<size_t>(k)] = v;
    }
  }
  return out;
}

std::vector<uint32_t> ReadIndices(const tinygltf::Model& m, int index, const std::string& where) {
  if (index < 0 || index >= static_cast<int>(m.accessors.size())) throw MakeError(where, ": accessor ", index, " does not exist");
  const tinygltf::Accessor& a = m.accessors[static_cast<size_t>(index)];
  if (a.type != TINYGLTF_TYPE_SCALAR || a.bufferView < 0 || a.sparse.isSparse)
    throw MakeError(where, ": index accessor ", index, " must be a dense scalar");
  if (a.count > kMaxElements) throw MakeError(where, ": accessor ", index, " claims ", a.count, " elements (at most ", kMaxElements, ")");
  const tinygltf::BufferView& bv = View(m, a.bufferView, where);
  const tinygltf::Buffer& buf = Buffer(m, bv.buffer, where);
  const int csize = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(a.componentType));
  if (csize <= 0) throw MakeError(where, ": index accessor ", index, " has an unknown component type ", a.componentType);
  const size_t stride = bv.byteStride ? bv.byteStride : static_cast<size_t>(csize);
  CheckSpan(bv.byteOffset, a.byteOffset, stride, a.count, static_cast<size_t>(csize), buf.data.size(), where, index, bv.buffer);
  const size_t start = bv.byteOffset + a.byteOffset;
  std::vector<uint32_t> out(a.count);
  for (size_t i = 0; i < a.count; ++i) {
    const unsigned char* p = buf.data.data() + start + stride * i;
    switch (a.componentType) {
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: out[i] = *p; break;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t s;
        std::memcpy(&s, p, 2);
        out[i] = s;
        break;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: std::memcpy(&out[i], p, 4); break;
      default: throw MakeError(where, ": index component type ", a.componentType, " is not an unsigned integer");
    }
  }
  return out;
}

Eigen::Matrix4d LocalTransform(const tinygltf::Node& n) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  if (n.matrix.size() == 16) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) T(r, c) = n.matrix[static_cast<size_t>(4 * c + r)];  // column-major
    return T;
  }
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  if (n.rotation.size() == 4)  // glTF stores (x, y, z, w)
    R = Eigen::Quaterniond(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]).normalized().toRotationMatrix();
  Eigen::Vector3d s = Eigen::Vector3d::Ones();
  if (n.scale.size() == 3) s << n.scale[0], n.scale[1], n.scale[2];
  T.topLeftCorner<3, 3>() = R * s.asDiagonal();
  if (n.translation.size() == 3) T.topRightCorner<3, 1>() << n.translation[0], n.translation[1], n.translation[2];
  return T;
}

SceneTexture ConvertImage(const tinygltf::Model& m, int texture_index, const std::string& where) {
  if (texture_index < 0 || texture_index >= static_cast<int>(m.textures.size()))
    throw MakeError(where, ": texture ", texture_index, " does not exist");
  const tinygltf::Texture& tex = m.textures[static_cast<size_t>(texture_index)];
  if (tex.source < 0 || tex.source >= static_cast<int>(m.images.size()))
    throw MakeError(where, ": textures[", texture_index, "] has no image source");
  const tinygltf::Image& img = m.images[static_cast<size_t>(tex.source)];
  if (img.width <= 0 || img.height <= 0 || img.image.empty())
    throw MakeError(where, ": images[", tex.source, "] ('", img.uri.substr(0, 60), "') could not be decoded");
  if (img.bits != 8 && img.bits != 16) throw MakeError(where, ": images[", tex.source, "] has ", img.bits, "-bit channels");
  SceneTexture t;
  t.width = img.width;
  t.height = img.height;
  t.rgba.resize(4 * static_cast<size_t>(img.width) * static_cast<size_t>(img.height));
  const int bytes = img.bits / 8;
  const size_t px = static_cast<size_t>(img.width) * static_cast<size_t>(img.height);
  if (img.image.size() < px * static_cast<size_t>(img.component * bytes))
    throw MakeError(where, ": images[", tex.source, "] holds fewer bytes than its size says");
  for (size_t i = 0; i < px; ++i)
    for (int k = 0; k < 4; ++k) {
      uint8_t v = 255;
      const int src = img.component >= 3 ? k : (k < 3 ? 0 : 1);  // grey (+alpha) images
      if (src < img.component) {
        // Most significant byte of 16-bit samples (little-endian in tinygltf's buffer).
        const size_t off = (i * static_cast<size_t>(img.component) + static_cast<size_t>(src)) * static_cast<size_t>(bytes);
        v = img.image[off + static_cast<size_t>(bytes - 1)];
      }
      t.rgba[4 * i + static_cast<size_t>(k)] = v;
    }
  if (tex.sampler >= 0 && tex.sampler < static_cast<int>(m.samplers.size())) {
    const tinygltf::Sampler& s = m.samplers[static_cast<size_t>(tex.sampler)];
    t.repeat = s.wrapS != TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
    t.nearest = s.magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST;
  }
  return t;
}

}  // namespace

int StaticScene::num_triangles() const {
  size_t n = 0;
  for (const ScenePrimitive& p : primitives) n += p.indices.size() / 3;
  return static_cast<int>(n);
}
int StaticScene::num_vertices() const {
  size_t n = 0;
  for (const ScenePrimitive& p : primitives) n += p.positions.size() / 3;
  return static_cast<int>(n);
}

std::shared_ptr<const StaticScene> LoadGltfScene(const std::string& path, const GltfOptions& options) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  const std::string ext = Lower(path.size() >= 4 ? path.substr(path.size() - 4) : path);
  const bool ok = ext == ".glb" ? loader.LoadBinaryFromFile(&model, &err, &warn, path)
                                : loader.LoadASCIIFromFile(&model, &err, &warn, path);
  if (!ok) throw MakeError(path, ": cannot load glTF: ", err.empty() ? warn : err);

  auto scene = std::make_shared<StaticScene>();
  static std::atomic<uint64_t> next_id{1};
  scene->id = next_id++;
  scene->source = path;
  std::vector<int> texture_slot(model.textures.size(), -1);

  Eigen::Matrix4d root = Eigen::Matrix4d::Identity();
  if (options.y_up_to_z_up) root.topLeftCorner<3, 3>() << 1, 0, 0, 0, 0, -1, 0, 1, 0;

  int scene_index = options.scene >= 0 ? options.scene : std::max(model.defaultScene, 0);
  std::vector<int> roots;
  if (model.scenes.empty()) {
    // No scene: every node without a parent is a root.
    std::vector<bool> child(model.nodes.size(), false);
    for (const tinygltf::Node& n : model.nodes)
      for (int c : n.children)
        if (c >= 0 && c < static_cast<int>(child.size())) child[static_cast<size_t>(c)] = true;
    for (size_t i = 0; i < model.nodes.size(); ++i)
      if (!child[i]) roots.push_back(static_cast<int>(i));
  } else {
    if (scene_index >= static_cast<int>(model.scenes.size()))
      throw MakeError(path, ": scene ", scene_index, " does not exist (the file has ", model.scenes.size(), ")");
    roots = model.scenes[static_cast<size_t>(scene_index)].nodes;
  }

  int visits = 0;
  std::function<void(int, const Eigen::Matrix4d&, int)> visit = [&](int ni, const Eigen::Matrix4d& parent, int depth) {
    if (ni < 0 || ni >= static_cast<int>(model.nodes.size())) throw MakeError(path, ": node ", ni, " does not exist");
    if (depth > 64) throw MakeError(path, ": nodes[", ni, "]: the node hierarchy is deeper than 64 (a cycle?)");
    // Nodes shared by several parents multiply: a small file can name 2^64 instances.
    if (++visits > 100000) throw MakeError(path, ": the node hierarchy names more than 100000 node instances");
    const tinygltf::Node& node = model.nodes[static_cast<size_t>(ni)];
    const Eigen::Matrix4d world = parent * LocalTransform(node);
    if (node.mesh >= 0) {
      if (node.mesh >= static_cast<int>(model.meshes.size())) throw MakeError(path, ": nodes[", ni, "].mesh ", node.mesh, " does not exist");
      const Eigen::Matrix3d A = world.topLeftCorner<3, 3>();
      const Eigen::Matrix3d N = A.inverse().transpose();
      const bool mirrored = A.determinant() < 0;
      const tinygltf::Mesh& mesh = model.meshes[static_cast<size_t>(node.mesh)];
      for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
        const tinygltf::Primitive& prim = mesh.primitives[pi];
        const std::string where = path + ": meshes[" + std::to_string(node.mesh) + "].primitives[" + std::to_string(pi) + "]";
        if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1)
          throw MakeError(where, ": mode ", prim.mode, " is not supported (triangles only)");
        auto pos_it = prim.attributes.find("POSITION");
        if (pos_it == prim.attributes.end()) throw MakeError(where, ": no POSITION attribute");
        ScenePrimitive out;
        out.node_name = node.name;
        const std::vector<float> pos = ReadFloats(model, pos_it->second, 3, where + ".POSITION");
        const size_t nv = pos.size() / 3;
        std::vector<float> nrm;
        auto n_it = prim.attributes.find("NORMAL");
        if (n_it != prim.attributes.end()) nrm = ReadFloats(model, n_it->second, 3, where + ".NORMAL");
        if (!nrm.empty() && nrm.size() != pos.size()) throw MakeError(where, ": NORMAL count differs from POSITION count");
        if (prim.indices >= 0) out.indices = ReadIndices(model, prim.indices, where + ".indices");
        else
          for (uint32_t i = 0; i < nv; ++i) out.indices.push_back(i);
        if (out.indices.size() % 3) throw MakeError(where, ": ", out.indices.size(), " indices is not a multiple of 3");
        for (uint32_t i : out.indices)
          if (i >= nv) throw MakeError(where, ": index ", i, " is outside the ", nv, " vertices");
        if (mirrored)
          for (size_t t = 0; t < out.indices.size(); t += 3) std::swap(out.indices[t + 1], out.indices[t + 2]);
        out.positions.resize(3 * nv);
        for (size_t i = 0; i < nv; ++i) {
          const Eigen::Vector3d p = (world * Eigen::Vector4d(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2], 1.0)).head<3>();
          if (!p.allFinite() || p.cwiseAbs().maxCoeff() > 1e7)
            throw MakeError(where, ": vertex ", i, " is at (", p.x(), ", ", p.y(), ", ", p.z(), ") after the node transforms (not finite or beyond 1e7 m)");
          for (int k = 0; k < 3; ++k) out.positions[3 * i + static_cast<size_t>(k)] = static_cast<float>(p[k]);
          scene->bounds.extend(p);
        }
        out.normals.assign(3 * nv, 0.f);
        if (!nrm.empty()) {
          for (size_t i = 0; i < nv; ++i) {
            const Eigen::Vector3d n = (N * Eigen::Vector3d(nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2])).normalized();
            for (int k = 0; k < 3; ++k) out.normals[3 * i + static_cast<size_t>(k)] = static_cast<float>(n[k]);
          }
        } else {  // area-weighted normals of the transformed triangles
          std::vector<Eigen::Vector3d> acc(nv, Eigen::Vector3d::Zero());
          auto P = [&](uint32_t i) { return Eigen::Vector3d(out.positions[3 * i], out.positions[3 * i + 1], out.positions[3 * i + 2]); };
          for (size_t t = 0; t < out.indices.size(); t += 3) {
            const uint32_t a = out.indices[t], b = out.indices[t + 1], c = out.indices[t + 2];
            const Eigen::Vector3d fn = (P(b) - P(a)).cross(P(c) - P(a));
            acc[a] += fn;
            acc[b] += fn;
            acc[c] += fn;
          }
          for (size_t i = 0; i < nv; ++i) {
            const Eigen::Vector3d n = acc[i].norm() > 0 ? acc[i].normalized() : Eigen::Vector3d::UnitZ();
            for (int k = 0; k < 3; ++k) out.normals[3 * i + static_cast<size_t>(k)] = static_cast<float>(n[k]);
          }
        }
        if (prim.material >= 0) {
          if (prim.material >= static_cast<int>(model.materials.size()))
            throw MakeError(where, ": material ", prim.material, " does not exist");
          const tinygltf::Material& mat = model.materials[static_cast<size_t>(prim.material)];
          const std::vector<double>& f = mat.pbrMetallicRoughness.baseColorFactor;
          if (f.size() == 4) out.base_color = Eigen::Vector4f(float(f[0]), float(f[1]), float(f[2]), float(f[3]));
          out.double_sided = mat.doubleSided;
          const int ti = mat.pbrMetallicRoughness.baseColorTexture.index;
          if (ti >= 0) {
            if (ti >= static_cast<int>(model.textures.size())) throw MakeError(where, ": texture ", ti, " does not exist");
            const int set = mat.pbrMetallicRoughness.baseColorTexture.texCoord;
            auto uv_it = prim.attributes.find("TEXCOORD_" + std::to_string(set));
            if (uv_it == prim.attributes.end()) throw MakeError(where, ": material has a texture but no TEXCOORD_", set);
            out.uvs = ReadFloats(model, uv_it->second, 2, where + ".TEXCOORD_" + std::to_string(set));
            if (out.uvs.size() != 2 * nv) throw MakeError(where, ": TEXCOORD count differs from POSITION count");
            if (texture_slot[static_cast<size_t>(ti)] < 0) {
              texture_slot[static_cast<size_t>(ti)] = static_cast<int>(scene->textures.size());
              scene->textures.push_back(ConvertImage(model, ti, path + ": materials[" + std::to_string(prim.material) + "]"));
            }
            out.texture = texture_slot[static_cast<size_t>(ti)];
          }
        }
        scene->primitives.push_back(std::move(out));
      }
    }
    for (int c : node.children) visit(c, world, depth + 1);
  };
  for (int r : roots) visit(r, root, 0);
  if (scene->primitives.empty()) throw MakeError(path, ": the glTF scene has no triangle meshes");
  return scene;
}

}  // namespace glamr::render

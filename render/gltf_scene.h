// Static glTF 2.0 scenes (.gltf or .glb) flattened into triangle lists for the renderer:
// node transforms applied, base colour factors and base colour textures kept.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace glamr::render {

struct SceneTexture {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;  // row 0 = first row of the image file (glTF's uv origin)
  bool repeat = true;         // wrap mode (REPEAT vs CLAMP_TO_EDGE)
  bool nearest = false;       // magnification filter NEAREST
};

// One primitive of one node, in the scene's frame (after the node's world transform and,
// by default, glTF's y-up turned to the project's z-up).
struct ScenePrimitive {
  std::string node_name;
  std::vector<float> positions;   // 3 per vertex
  std::vector<float> normals;     // 3 per vertex (area-weighted from the triangles when absent)
  std::vector<float> uvs;         // 2 per vertex, empty when there is no texture
  std::vector<uint32_t> indices;  // 3 per triangle
  Eigen::Vector4f base_color{1.f, 1.f, 1.f, 1.f};
  int texture = -1;               // index into StaticScene::textures, -1 for none
  bool double_sided = false;
};

struct StaticScene {
  std::string source;  // the file it came from
  uint64_t id = 0;     // unique per loaded scene in this process (GPU caching key)
  std::vector<ScenePrimitive> primitives;
  std::vector<SceneTexture> textures;
  Eigen::AlignedBox3d bounds;  // of every position
  int num_triangles() const;
  int num_vertices() const;
};

struct GltfOptions {
  // glTF is y-up; the project's world is z-up. true maps glTF (x, y, z) to (x, -z, y).
  bool y_up_to_z_up = true;
  int scene = -1;  // which glTF scene, -1 = the file's default scene (or scene 0)
};

// Loads a .gltf (with external or embedded buffers/images) or .glb. Throws glamr::Error
// naming the file and the element (e.g. "meshes[2].primitives[0]: mode 1 (lines) is not
// supported") on anything it cannot render.
std::shared_ptr<const StaticScene> LoadGltfScene(const std::string& path, const GltfOptions& options = {});

}  // namespace glamr::render

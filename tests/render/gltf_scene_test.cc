#include "render/gltf_scene.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "src/core/error.h"
#include "src/core/fs.h"
#include "tests/test_util.h"

namespace glamr::render {
namespace {

std::string BoxRoom() { return std::string(GLAMR_SOURCE_DIR) + "/scenes/assets/box_room.gltf"; }

TEST(GltfScene, LoadsTheBoxRoomWithTransformsAndTexture) {
  const auto s = LoadGltfScene(BoxRoom());
  // floor, 2 walls, crate, pillar
  ASSERT_EQ(s->primitives.size(), 5u);
  EXPECT_EQ(s->num_triangles(), 2 + 2 * 2 + 12 * 2);
  ASSERT_EQ(s->textures.size(), 1u);
  EXPECT_EQ(s->textures[0].width, 32);
  EXPECT_EQ(s->textures[0].rgba.size(), 32u * 32u * 4u);
  EXPECT_TRUE(s->textures[0].repeat);
  // Turned to z-up: the floor spans x, y in [-3, 3] at z = 0, walls reach z = 2.5.
  EXPECT_NEAR(s->bounds.min().x(), -3.0, 1e-6);
  EXPECT_NEAR(s->bounds.max().y(), 3.0, 1e-6);
  EXPECT_NEAR(s->bounds.min().z(), 0.0, 1e-6);
  EXPECT_NEAR(s->bounds.max().z(), 2.5, 1e-6);
  const ScenePrimitive* floor = nullptr;
  const ScenePrimitive* pillar = nullptr;
  const ScenePrimitive* crate = nullptr;
  for (const ScenePrimitive& p : s->primitives) {
    if (p.node_name == "floor") floor = &p;
    if (p.node_name == "pillar") pillar = &p;
    if (p.node_name == "crate") crate = &p;
  }
  ASSERT_TRUE(floor && pillar && crate);
  EXPECT_EQ(floor->texture, 0);
  EXPECT_EQ(floor->uvs.size(), 8u);
  // The floor has no stored normals: computed ones point up (+z after the turn).
  for (size_t i = 0; i < floor->normals.size(); i += 3) EXPECT_NEAR(floor->normals[i + 2], 1.0f, 1e-6);
  // The pillar (unit cube scaled 0.4 x 2 x 0.4, lifted 1 m, under a group at (-1.8, 0, -1.8)
  // in glTF) spans x in [-2, -1.6], world y = -gltf z in [1.6, 2], z in [0, 2].
  Eigen::AlignedBox3d pb;
  for (size_t i = 0; i < pillar->positions.size(); i += 3)
    pb.extend(Eigen::Vector3d(pillar->positions[i], pillar->positions[i + 1], pillar->positions[i + 2]));
  EXPECT_NEAR(pb.min().x(), -2.0, 1e-5);
  EXPECT_NEAR(pb.max().x(), -1.6, 1e-5);
  EXPECT_NEAR(pb.min().y(), 1.6, 1e-5);
  EXPECT_NEAR(pb.max().y(), 2.0, 1e-5);
  EXPECT_NEAR(pb.min().z(), 0.0, 1e-5);
  EXPECT_NEAR(pb.max().z(), 2.0, 1e-5);
  EXPECT_NEAR(pillar->base_color.z(), 0.70f, 1e-6);
  // The crate is rotated 30 deg: its footprint is wider than its 0.7 m side.
  Eigen::AlignedBox3d cb;
  for (size_t i = 0; i < crate->positions.size(); i += 3)
    cb.extend(Eigen::Vector3d(crate->positions[i], crate->positions[i + 1], crate->positions[i + 2]));
  EXPECT_NEAR(cb.sizes().x(), 0.7 * (std::cos(M_PI / 6) + std::sin(M_PI / 6)), 1e-5);
  EXPECT_NEAR(cb.sizes().z(), 0.7, 1e-5);
  // Ids are unique per load.
  EXPECT_NE(LoadGltfScene(BoxRoom())->id, s->id);
}

TEST(GltfScene, KeepsYUpWhenAsked) {
  GltfOptions o;
  o.y_up_to_z_up = false;
  const auto s = LoadGltfScene(BoxRoom(), o);
  EXPECT_NEAR(s->bounds.max().y(), 2.5, 1e-6);
}

TEST(GltfScene, ErrorsNameTheFileAndElement) {
  const std::string dir = test::TempDir("gltf");
  try {
    LoadGltfScene(dir + "/missing.gltf");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.gltf"), std::string::npos) << e.what();
  }
  // One line primitive: positions (0,0,0), (1,0,0) as an embedded buffer.
  const std::string lines = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0},"mode":1}]}],
    "buffers":[{"byteLength":24,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAA"}],
    "bufferViews":[{"buffer":0,"byteLength":24}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":2,"type":"VEC3","min":[0,0,0],"max":[1,0,0]}]})";
  AtomicWriteFile(dir + "/lines.gltf", lines);
  try {
    LoadGltfScene(dir + "/lines.gltf");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("meshes[0].primitives[0]: mode 1"), std::string::npos) << e.what();
  }
  AtomicWriteFile(dir + "/bad.gltf", std::string("{not json"));
  EXPECT_THROW(LoadGltfScene(dir + "/bad.gltf"), Error);
}

// The SfM backdrop (scenes/assets/make_textured_backdrop.py): a 24 m floor and a ring wall of
// radius 11 m, each with one texture stretched once over it, and no two places of a texture
// alike (unlike the checker ground, whose every square is every other square).
TEST(GltfScene, TexturedBackdropIsLargeAndDoesNotRepeat) {
  const auto s = LoadGltfScene(std::string(GLAMR_SOURCE_DIR) + "/scenes/assets/textured_backdrop.gltf");
  ASSERT_EQ(s->primitives.size(), 2u);
  ASSERT_EQ(s->textures.size(), 2u);
  EXPECT_NEAR(s->bounds.min().x(), -12.0, 1e-5);
  EXPECT_NEAR(s->bounds.max().y(), 12.0, 1e-5);
  EXPECT_NEAR(s->bounds.min().z(), 0.0, 1e-5);
  EXPECT_NEAR(s->bounds.max().z(), 5.0, 1e-5);
  for (const ScenePrimitive& p : s->primitives) {
    ASSERT_GE(p.texture, 0) << p.node_name;
    float umin = 1e9f, umax = -1e9f;
    for (size_t i = 0; i < p.uvs.size(); i += 2) umin = std::min(umin, p.uvs[i]), umax = std::max(umax, p.uvs[i]);
    EXPECT_FLOAT_EQ(umin, 0.0f) << p.node_name;  // once over it, not tiled
    EXPECT_FLOAT_EQ(umax, 1.0f) << p.node_name;
  }
  for (const SceneTexture& tex : s->textures) {
    ASSERT_GE(tex.width, 256);
    ASSERT_GE(tex.height, 256);
    // 16 x 16 texel blocks on a coarse grid: all different, and each has some contrast.
    std::vector<std::vector<uint8_t>> blocks;
    for (int by = 0; by + 16 <= tex.height; by += 64)
      for (int bx = 0; bx + 16 <= tex.width; bx += 64) {
        std::vector<uint8_t> b;
        for (int y = by; y < by + 16; ++y)
          for (int x = bx; x < bx + 16; ++x)
            for (int c = 0; c < 3; ++c) b.push_back(tex.rgba[4 * (static_cast<size_t>(y) * tex.width + x) + c]);
        blocks.push_back(b);
      }
    ASSERT_GE(blocks.size(), 16u);
    int flat = 0;
    for (size_t i = 0; i < blocks.size(); ++i) {
      flat += *std::max_element(blocks[i].begin(), blocks[i].end()) == *std::min_element(blocks[i].begin(), blocks[i].end());
      for (size_t j = i + 1; j < blocks.size(); ++j) EXPECT_NE(blocks[i], blocks[j]) << "blocks " << i << " and " << j;
    }
    EXPECT_LT(flat, static_cast<int>(blocks.size()) / 10);
  }
}

}  // namespace
}  // namespace glamr::render

// WriteAnimatedGltf read back with tinygltf: joint count, animation length and times, and the
// linear blend skinning of the file's own data (nodes, animation keyframes, inverse bind
// matrices, joints and weights) against BodyPoser's posed vertices; the camera node against
// the camera path; errors for inconsistent input.
#include "render/gltf_export.h"

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <cstring>
#include <random>

#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/rotation.h"
#include "tests/test_util.h"

namespace glamr::render {
namespace {

// Accessor `index` as doubles (float, unsigned short or unsigned int components).
std::vector<double> ReadAccessor(const tinygltf::Model& m, int index, int* ncomp = nullptr) {
  const tinygltf::Accessor& a = m.accessors.at(static_cast<size_t>(index));
  const tinygltf::BufferView& bv = m.bufferViews.at(static_cast<size_t>(a.bufferView));
  const unsigned char* p = m.buffers.at(static_cast<size_t>(bv.buffer)).data.data() + bv.byteOffset + a.byteOffset;
  const int nc = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type));
  const int cs = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(a.componentType));
  const size_t stride = bv.byteStride ? bv.byteStride : static_cast<size_t>(nc * cs);
  std::vector<double> out;
  for (size_t i = 0; i < a.count; ++i)
    for (int c = 0; c < nc; ++c) {
      const unsigned char* q = p + i * stride + static_cast<size_t>(c * cs);
      if (a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT) {
        float f;
        std::memcpy(&f, q, 4);
        out.push_back(f);
      } else if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
        uint16_t u;
        std::memcpy(&u, q, 2);
        out.push_back(u);
      } else {
        uint32_t u;
        std::memcpy(&u, q, 4);
        out.push_back(u);
      }
    }
  if (ncomp) *ncomp = nc;
  return out;
}

// Local transforms of every node at keyframe `t` of animation 0 (static TRS where unanimated).
std::vector<Eigen::Affine3d> LocalTransforms(const tinygltf::Model& m, int t) {
  std::vector<Eigen::Vector3d> tr(m.nodes.size(), Eigen::Vector3d::Zero());
  std::vector<Eigen::Quaterniond> rot(m.nodes.size(), Eigen::Quaterniond::Identity());
  for (size_t i = 0; i < m.nodes.size(); ++i) {
    const tinygltf::Node& n = m.nodes[i];
    if (n.translation.size() == 3) tr[i] = {n.translation[0], n.translation[1], n.translation[2]};
    if (n.rotation.size() == 4) rot[i] = Eigen::Quaterniond(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);
  }
  for (const tinygltf::AnimationChannel& c : m.animations.at(0).channels) {
    const std::vector<double> v = ReadAccessor(m, m.animations[0].samplers.at(static_cast<size_t>(c.sampler)).output);
    if (c.target_path == "translation") tr[c.target_node] = {v[3 * t], v[3 * t + 1], v[3 * t + 2]};
    if (c.target_path == "rotation") rot[c.target_node] = Eigen::Quaterniond(v[4 * t + 3], v[4 * t], v[4 * t + 1], v[4 * t + 2]).normalized();
  }
  std::vector<Eigen::Affine3d> out(m.nodes.size());
  for (size_t i = 0; i < m.nodes.size(); ++i) out[i] = Eigen::Translation3d(tr[i]) * rot[i];
  return out;
}

std::vector<Eigen::Affine3d> GlobalTransforms(const tinygltf::Model& m, int t) {
  const std::vector<Eigen::Affine3d> local = LocalTransforms(m, t);
  std::vector<Eigen::Affine3d> global(m.nodes.size(), Eigen::Affine3d::Identity());
  std::function<void(int, const Eigen::Affine3d&)> visit = [&](int n, const Eigen::Affine3d& parent) {
    global[n] = parent * local[n];
    for (int c : m.nodes[n].children) visit(c, global[n]);
  };
  for (int root : m.scenes.at(0).nodes) visit(root, Eigen::Affine3d::Identity());
  return global;
}

BodyMotion RandomMotion(int T, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 0.3);
  BodyMotion m;
  m.trans.resize(T, 3);
  m.root_orient.resize(T, 3);
  m.pose_body.resize(T, 69);
  for (int t = 0; t < T; ++t) {
    m.trans.row(t) << 0.1 * t, 0.5 + n(rng), 0.9;
    m.root_orient.row(t) << 1.2 + 0.2 * n(rng), 1.2, 1.2;
    for (int k = 0; k < 69; ++k) m.pose_body(t, k) = n(rng);
  }
  m.betas = Eigen::MatrixXd::Zero(1, 10);
  m.betas(0, 0) = 1.0;
  m.betas(0, 2) = -0.5;
  return m;
}

TEST(GltfExport, SkinningOfTheFileMatchesTheBodyModel) {
  const BodyModel& model = DefaultBodyModel();
  const int T = 6;
  GltfAnimation anim;
  anim.fps = 30;
  anim.people.push_back({"result_person0", &model, RandomMotion(T, 3), {0.9, 0.4, 0.2, 1}});
  anim.people.push_back({"true_person0", &model, RandomMotion(T, 4), {0.6, 0.6, 0.6, 1}});
  GltfCameraPath cam;
  cam.name = "result_camera";
  cam.width = 320;
  cam.height = 240;
  cam.K << 300, 0, 160, 0, 300, 120, 0, 0, 1;
  for (int t = 0; t < T; ++t) {  // looking at the origin from +x, moving along y; OpenCV axes
    Mat34 cw;
    const Eigen::Vector3d centre(5, 0.2 * t, 1.5);
    Eigen::Matrix3d R_wc;  // columns: camera x, y, z in the world
    R_wc.col(2) = (Eigen::Vector3d(0, 0, 1) - centre).normalized();
    R_wc.col(0) = R_wc.col(2).cross(Eigen::Vector3d::UnitZ()).normalized();
    R_wc.col(1) = R_wc.col(2).cross(R_wc.col(0));
    cw.leftCols<3>() = R_wc.transpose();
    cw.col(3) = -R_wc.transpose() * centre;
    cam.cam_from_world.push_back(cw);
  }
  anim.cameras.push_back(cam);
  const std::string path = test::TempDir("gltf-export") + "/anim.glb";
  const GltfExportStats stats = WriteAnimatedGltf(anim, path);
  EXPECT_EQ(stats.people, 2);
  EXPECT_EQ(stats.frames, T);
  EXPECT_EQ(stats.vertices_over_4_influences, 0);  // the default body has at most 4

  tinygltf::Model m;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&m, &err, &warn, path)) << err;
  EXPECT_EQ(m.asset.version, "2.0");
  ASSERT_EQ(m.skins.size(), 2u);
  EXPECT_EQ(m.skins[0].joints.size(), 24u);
  EXPECT_EQ(m.nodes[m.skins[0].joints[4]].name, "result_person0_L_knee");
  ASSERT_EQ(m.animations.size(), 1u);
  // 25 channels per person (24 rotations, root translation), 2 per camera.
  EXPECT_EQ(m.animations[0].channels.size(), 2u * 25 + 2);
  for (const tinygltf::AnimationSampler& s : m.animations[0].samplers) {
    const std::vector<double> times = ReadAccessor(m, s.input);
    ASSERT_EQ(times.size(), static_cast<size_t>(T));
    EXPECT_NEAR(times.back(), (T - 1) / 30.0, 1e-6);
  }
  ASSERT_EQ(m.cameras.size(), 1u);
  EXPECT_NEAR(m.cameras[0].perspective.yfov, 2 * std::atan(120.0 / 300.0), 1e-9);

  // glTF y-up back to the z-up world: (x, y, z) -> (x, -z, y).
  auto to_world = [](const Eigen::Vector3d& g) { return Eigen::Vector3d(g.x(), -g.z(), g.y()); };
  for (int t : {0, 3, T - 1}) {
    const std::vector<Eigen::Affine3d> G = GlobalTransforms(m, t);
    for (size_t person = 0; person < 2; ++person) {
      const tinygltf::Skin& skin = m.skins[person];
      int mesh_node = -1;
      for (size_t i = 0; i < m.nodes.size(); ++i)
        if (m.nodes[i].skin == static_cast<int>(person)) mesh_node = static_cast<int>(i);
      ASSERT_GE(mesh_node, 0);
      const tinygltf::Primitive& prim = m.meshes.at(static_cast<size_t>(m.nodes[mesh_node].mesh)).primitives.at(0);
      const std::vector<double> pos = ReadAccessor(m, prim.attributes.at("POSITION"));
      const std::vector<double> jts = ReadAccessor(m, prim.attributes.at("JOINTS_0"));
      const std::vector<double> wts = ReadAccessor(m, prim.attributes.at("WEIGHTS_0"));
      const std::vector<double> ibm = ReadAccessor(m, skin.inverseBindMatrices);
      ASSERT_EQ(pos.size(), 3u * model.num_vertices());
      const BodyMotion& mo = anim.people[person].motion;
      BodyPoser poser(model, GltfRestBetas(model, mo));
      JointMat pose;
      pose.row(0) = mo.root_orient.row(t);
      for (int j = 1; j < kNumJoints; ++j) pose.row(j) = mo.pose_body.row(t).segment<3>(3 * (j - 1));
      RowMatX3d expect;
      poser.Pose(pose, mo.trans.row(t).transpose(), &expect);
      double worst = 0;
      for (int i = 0; i < model.num_vertices(); i += 7) {
        Eigen::Vector3d x = Eigen::Vector3d::Zero();
        for (int k = 0; k < 4; ++k) {
          const int j = static_cast<int>(jts[4 * i + k]);
          Eigen::Matrix4d inv = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::ColMajor>>(&ibm[16 * j]);
          const Eigen::Vector4d rest(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2], 1.0);
          x += wts[4 * i + k] * (G[skin.joints[j]].matrix() * inv * rest).head<3>();
        }
        worst = std::max(worst, (to_world(x) - expect.row(i).transpose()).norm());
      }
      EXPECT_LT(worst, 1e-4) << "person " << person << " frame " << t;
    }
    // The camera node sits at the camera centre and looks down its -z = the optical axis.
    int cam_node = -1;
    for (size_t i = 0; i < m.nodes.size(); ++i)
      if (m.nodes[i].camera == 0) cam_node = static_cast<int>(i);
    ASSERT_GE(cam_node, 0);
    const Mat34& cw = cam.cam_from_world[t];
    const Eigen::Vector3d centre = -cw.leftCols<3>().transpose() * cw.col(3);
    EXPECT_LT((to_world(G[cam_node].translation()) - centre).norm(), 1e-5);
    const Eigen::Vector3d axis = to_world(G[cam_node].linear() * Eigen::Vector3d(0, 0, -1));
    EXPECT_LT((axis - cw.leftCols<3>().row(2).transpose()).norm(), 1e-5);
  }
}

TEST(GltfExport, InconsistentInputIsAClearError) {
  GltfAnimation anim;
  anim.people.push_back({"a", nullptr, RandomMotion(5, 1), {1, 1, 1, 1}});
  anim.people.push_back({"b", nullptr, RandomMotion(4, 2), {1, 1, 1, 1}});
  const std::string dir = test::TempDir("gltf-export-bad");
  EXPECT_NE(test::ErrorOf([&] { WriteAnimatedGltf(anim, dir + "/x.glb"); }).find("person 'b' has 4 frames"), std::string::npos);
  anim.people.pop_back();
  EXPECT_NE(test::ErrorOf([&] { WriteAnimatedGltf(anim, dir + "/x.obj"); }).find("must end in .glb"), std::string::npos);
  GltfCameraPath cam;
  cam.name = "c";
  cam.width = 10;
  cam.height = 10;
  cam.cam_from_world.resize(3);
  anim.cameras.push_back(cam);
  EXPECT_NE(test::ErrorOf([&] { WriteAnimatedGltf(anim, dir + "/x.gltf"); }).find("camera 'c' has 3 frames"), std::string::npos);
}

}  // namespace
}  // namespace glamr::render

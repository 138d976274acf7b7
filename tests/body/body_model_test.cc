#include "src/body/body_model.h"

#include <gtest/gtest.h>

#include <random>

#include "src/body/body_io.h"
#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/npy.h"
#include "src/core/rotation.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

JointMat RandomPose(std::mt19937& rng, double scale) {
  std::normal_distribution<double> g(0, scale);
  JointMat p;
  for (int i = 0; i < p.size(); ++i) p.data()[i] = g(rng);
  return p;
}

Eigen::VectorXd SomeBetas() {
  Eigen::VectorXd b(10);
  b << 1.0, -0.8, 0.5, -0.3, 1.2, -1.0, 0.7, 0.4, 1.5, -0.6;
  return b;
}

TEST(BodyModel, ZeroPoseGivesRestJointsAndShapedTemplate) {
  const BodyModel& m = DefaultBodyModel();
  const Eigen::VectorXd b = SomeBetas();
  BodyPoser poser(m, b);
  RowMatX3d v;
  JointMat j;
  poser.Pose(JointMat::Zero(), Eigen::Vector3d::Zero(), &v, &j);
  const Eigen::VectorXd d = m.shapedirs * b;
  const RowMatX3d expected = m.v_template + Eigen::Map<const RowMatX3d>(d.data(), m.num_vertices(), 3);
  EXPECT_LT((v - expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((j - RestJoints(m, b)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((j - m.j_regressor * expected).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(BodyModel, TranslationMovesEverything) {
  const BodyModel& m = DefaultBodyModel();
  BodyPoser poser(m, Eigen::VectorXd::Zero(10));
  std::mt19937 rng(1);
  const JointMat pose = RandomPose(rng, 0.3);
  RowMatX3d v0, v1;
  JointMat j0, j1;
  poser.Pose(pose, Eigen::Vector3d::Zero(), &v0, &j0);
  const Eigen::Vector3d t(1.5, -2.0, 0.25);
  poser.Pose(pose, t, &v1, &j1);
  EXPECT_LT((v1.rowwise() - t.transpose() - v0).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((j1.rowwise() - t.transpose() - j0).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(BodyModel, RootRotationRotatesEveryVertexAboutTheRoot) {
  const BodyModel& m = DefaultBodyModel();
  BodyPoser poser(m, SomeBetas());
  std::mt19937 rng(2);
  JointMat pose = RandomPose(rng, 0.3);
  pose.row(0).setZero();
  RowMatX3d v0, v1;
  poser.Pose(pose, Eigen::Vector3d::Zero(), &v0);
  const Eigen::Vector3d aa(0.4, -1.1, 2.0);
  pose.row(0) = aa.transpose();
  poser.Pose(pose, Eigen::Vector3d::Zero(), &v1);
  const Eigen::Matrix3d R = rot::AxisAngleToMatrix(aa);
  const Eigen::RowVector3d root = poser.rest_joints().row(0);
  const RowMatX3d expected = ((v0.rowwise() - root) * R.transpose()).rowwise() + root;
  EXPECT_LT((v1 - expected).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(BodyModel, RegressedJointsOfPosedMeshFollowForwardKinematics) {
  const BodyModel& m = DefaultBodyModel();
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd b = trial % 2 ? SomeBetas() : Eigen::VectorXd::Zero(10);
    BodyPoser poser(m, b * (trial / 10.0));
    const JointMat pose = RandomPose(rng, 0.6);
    RowMatX3d v;
    JointMat j;
    poser.Pose(pose, Eigen::Vector3d(0.1, 0.2, 0.3), &v, &j);
    const JointMat regressed = m.j_regressor * v;
    const double worst = (regressed - j).rowwise().norm().maxCoeff();
    EXPECT_LT(worst, 0.01) << "trial " << trial;
  }
}

TEST(BodyModel, ForwardKinematicsChainsRotations) {
  // A chain bent by 90 degrees at the left elbow moves the wrist around the elbow.
  const BodyModel& m = DefaultBodyModel();
  const JointMat rest = RestJoints(m, Eigen::VectorXd::Zero(10));
  JointMat pose = JointMat::Zero();
  pose.row(18) << 0, -M_PI / 2, 0;  // L_elbow about -y: forearm from +x towards +z
  const JointMat j = ForwardKinematics(rest, m.parents, pose, Eigen::Vector3d::Zero());
  const Eigen::Vector3d forearm = (j.row(20) - j.row(18)).transpose();
  const Eigen::Vector3d rest_forearm = (rest.row(20) - rest.row(18)).transpose();
  EXPECT_NEAR(forearm.norm(), rest_forearm.norm(), 1e-12);
  EXPECT_NEAR(forearm.normalized().dot(Eigen::Vector3d(0, 0, 1)), 1.0, 1e-3);
  EXPECT_LT((j.row(16) - rest.row(16)).norm(), 1e-12);  // the shoulder does not move
}

TEST(BodyModel, CheckFindsInconsistencies) {
  BodyModel m = DefaultBodyModel();
  EXPECT_TRUE(CheckBodyModel(m).empty());
  BodyModel bad = m;
  bad.weights(5, 3) += 0.5;
  EXPECT_FALSE(CheckBodyModel(bad).empty());
  bad = m;
  bad.parents[4] = 7;
  EXPECT_FALSE(CheckBodyModel(bad).empty());
  bad = m;
  bad.faces(0, 0) = m.num_vertices();
  EXPECT_FALSE(CheckBodyModel(bad).empty());
}

TEST(BodyIo, SaveLoadRoundTrip) {
  const std::string dir = test::TempDir("bodyio");
  const BodyModel& m = DefaultBodyModel();
  SaveBodyModelNpz(m, dir + "/body.npz");
  const BodyModel r = LoadBodyModelNpz(dir + "/body.npz");
  EXPECT_EQ(r.num_vertices(), m.num_vertices());
  EXPECT_EQ(r.faces, m.faces);
  EXPECT_EQ(r.parents, m.parents);
  EXPECT_LT((r.v_template - m.v_template).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((r.shapedirs - m.shapedirs).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((r.j_regressor - m.j_regressor).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((r.weights - m.weights).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(BodyIo, MissingOrMisshapenFieldIsNamed) {
  const std::string dir = test::TempDir("bodybad");
  const BodyModel& m = DefaultBodyModel();
  SaveBodyModelNpz(m, dir + "/body.npz");
  NpzMap a = ReadNpz(dir + "/body.npz");
  NpzMap no_w = a;
  no_w.erase("weights");
  WriteNpz(dir + "/no_w.npz", no_w);
  try {
    LoadBodyModelNpz(dir + "/no_w.npz");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'weights'"), std::string::npos) << e.what();
  }
  NpzMap bad_j = a;
  bad_j["J_regressor"] = NdArray::From<double>({23, 4}, std::vector<double>(92, 0.0));
  WriteNpz(dir + "/bad_j.npz", bad_j);
  try {
    LoadBodyModelNpz(dir + "/bad_j.npz");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("J_regressor"), std::string::npos) << e.what();
  }
}

TEST(BodyIo, SmplStyleRootParentAndExtraMembersAreAccepted) {
  // Real SMPL files store the root's parent as 2^32-1 in uint32 and carry extra members
  // (strings, objects) that we must ignore.
  const std::string dir = test::TempDir("bodysmpl");
  const BodyModel& m = DefaultBodyModel();
  SaveBodyModelNpz(m, dir + "/body.npz");
  NpzMap a = ReadNpz(dir + "/body.npz");
  std::vector<uint32_t> kt(48);
  for (int j = 0; j < 24; ++j) {
    kt[j] = m.parents[j] < 0 ? 4294967295u : static_cast<uint32_t>(m.parents[j]);
    kt[24 + j] = static_cast<uint32_t>(j);
  }
  a["kintree_table"] = NdArray::From<uint32_t>({2, 24}, kt);
  a["f"] = NdArray::From<uint32_t>({m.faces.rows(), 3}, [&] {
    std::vector<uint32_t> f;
    for (Eigen::Index t = 0; t < m.faces.rows(); ++t)
      for (int c = 0; c < 3; ++c) f.push_back(static_cast<uint32_t>(m.faces(t, c)));
    return f;
  }());
  a["bs_style"] = NdArray::FromString("lbs");
  WriteNpz(dir + "/smpl_like.npz", a);
  const BodyModel r = LoadBodyModelNpz(dir + "/smpl_like.npz");
  EXPECT_EQ(r.parents[0], -1);
  EXPECT_EQ(r.parents, m.parents);
  EXPECT_EQ(r.faces, m.faces);
}

}  // namespace
}  // namespace glamr

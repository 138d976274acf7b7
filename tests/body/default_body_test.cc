#include "src/body/default_body.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <map>

#include "src/body/body_io.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

TEST(DefaultBody, SizeAndLayout) {
  const BodyModel& m = DefaultBodyModel();
  EXPECT_GE(m.num_vertices(), 5000);
  EXPECT_LE(m.num_vertices(), 10000);
  EXPECT_EQ(m.num_betas(), 10);
  EXPECT_EQ(m.shape_names.size(), 10u);
  EXPECT_EQ(m.posedirs.size(), 0);  // no pose blend shapes (and no 34 MB of zeros)
  EXPECT_FALSE(m.has_pose_blend());
  EXPECT_EQ(m.parents, kSmplParents);
  EXPECT_TRUE(CheckBodyModel(m).empty());
}

TEST(DefaultBody, MeshIsClosedAndOutwardFacing) {
  const BodyModel& m = DefaultBodyModel();
  std::map<std::pair<int, int>, int> edges;
  std::map<std::pair<int, int>, int> directed;
  for (Eigen::Index t = 0; t < m.faces.rows(); ++t)
    for (int e = 0; e < 3; ++e) {
      int a = m.faces(t, e), b = m.faces(t, (e + 1) % 3);
      ++directed[{a, b}];
      if (a > b) std::swap(a, b);
      ++edges[{a, b}];
    }
  int bad = 0;
  for (const auto& [e, c] : edges) bad += c != 2;
  EXPECT_EQ(bad, 0) << "edges not shared by exactly two faces";
  EXPECT_EQ(CountOpenEdges(m.faces), 0);
  // Removing a face opens its three edges.
  EXPECT_EQ(CountOpenEdges(m.faces.topRows(m.faces.rows() - 1)), 3);
  // Consistent orientation: each directed edge appears once (its twin goes the other way).
  int dup = 0;
  for (const auto& [e, c] : directed) dup += c != 1;
  EXPECT_EQ(dup, 0);
  // Outward: the signed volume is positive and about that of a person (60-90 litres).
  double vol = 0;
  for (Eigen::Index t = 0; t < m.faces.rows(); ++t) {
    const Eigen::Vector3d a = m.v_template.row(m.faces(t, 0)), b = m.v_template.row(m.faces(t, 1)),
                          c = m.v_template.row(m.faces(t, 2));
    vol += a.dot(b.cross(c)) / 6.0;
  }
  EXPECT_GT(vol, 0.045);
  EXPECT_LT(vol, 0.095);
}

TEST(DefaultBody, AnthropometricProportions) {
  const BodyModel& m = DefaultBodyModel();
  const double height = m.v_template.col(1).maxCoeff() - m.v_template.col(1).minCoeff();
  EXPECT_NEAR(height, 1.70, 0.03);
  const JointMat J = RestJoints(m, Eigen::VectorXd::Zero(10));
  EXPECT_LT(J.row(0).norm(), 1e-9);  // pelvis at the origin
  EXPECT_NEAR(m.v_template.col(1).minCoeff(), -0.94, 0.01);  // soles at y = -0.94
  // Left joints at +x, head above the neck, feet forward of the ankles.
  EXPECT_GT(J(1, 0), 0);
  EXPECT_GT(J(16, 0), 0);
  EXPECT_GT(J(15, 1), J(12, 1));
  EXPECT_GT(J(10, 2), J(7, 2));
  const double arm = (J.row(16) - J.row(18)).norm() + (J.row(18) - J.row(20)).norm();
  const double leg = (J.row(1) - J.row(4)).norm() + (J.row(4) - J.row(7)).norm();
  EXPECT_NEAR(arm / height, 0.31, 0.03);
  EXPECT_NEAR(leg / height, 0.46, 0.03);
}

TEST(DefaultBody, SkinWeightsAreSmoothAndSparse) {
  const BodyModel& m = DefaultBodyModel();
  for (Eigen::Index i = 0; i < m.weights.rows(); ++i) {
    EXPECT_LE((m.weights.row(i).array() > 0).count(), 4);
    EXPECT_NEAR(m.weights.row(i).sum(), 1.0, 1e-9);
    EXPECT_GE(m.weights.row(i).minCoeff(), 0.0);
  }
  // Blended vertices exist around joints (weights are not a hard segmentation).
  int blended = 0;
  for (Eigen::Index i = 0; i < m.weights.rows(); ++i) blended += m.weights.row(i).maxCoeff() < 0.8;
  EXPECT_GT(blended, m.num_vertices() / 20);
}

double Height(const BodyModel& m, const Eigen::VectorXd& b) {
  const RowMatX3d v = ShapedVertices(m, b);
  return v.col(1).maxCoeff() - v.col(1).minCoeff();
}

TEST(DefaultBody, ShapeDirectionsDoWhatTheySay) {
  const BodyModel& m = DefaultBodyModel();
  auto unit = [](int k, double s = 1.0) {
    Eigen::VectorXd b = Eigen::VectorXd::Zero(10);
    b[k] = s;
    return b;
  };
  const double h0 = Height(m, Eigen::VectorXd::Zero(10));
  EXPECT_NEAR(Height(m, unit(0)) - h0, 0.045 * h0, 0.005);  // stature
  const JointMat J0 = RestJoints(m, Eigen::VectorXd::Zero(10));
  const JointMat Jleg = RestJoints(m, unit(4));
  EXPECT_NEAR((J0(7, 1) - J0(1, 1)) - (Jleg(7, 1) - Jleg(1, 1)), 0.04, 0.005);  // leg length, joints follow
  const JointMat Jarm = RestJoints(m, unit(5));
  EXPECT_NEAR(Jarm(20, 0) - J0(20, 0), 0.03, 0.005);  // arm length
  const JointMat Jsh = RestJoints(m, unit(2));
  EXPECT_NEAR(Jsh(16, 0) - J0(16, 0), 0.02, 0.005);  // shoulder width
  const JointMat Jt = RestJoints(m, unit(6));
  EXPECT_NEAR(Jt(12, 1) - J0(12, 1), 0.035, 0.005);  // torso length
  // Weight makes the body larger around the thigh without moving the joints much.
  const RowMatX3d v0 = ShapedVertices(m, Eigen::VectorXd::Zero(10));
  const RowMatX3d vw = ShapedVertices(m, unit(1));
  double r0 = 0, rw = 0;
  int cnt = 0;
  for (Eigen::Index i = 0; i < v0.rows(); ++i)
    if (m.weights(i, 1) > 0.99) {
      r0 += (v0.row(i) - J0.row(1)).norm();
      rw += (vw.row(i) - J0.row(1)).norm();
      ++cnt;
    }
  ASSERT_GT(cnt, 50);
  EXPECT_GT(rw, r0 * 1.01);
  EXPECT_LT((RestJoints(m, unit(1)) - J0).rowwise().norm().maxCoeff(), 0.02);
  // Every direction changes the mesh.
  for (int k = 0; k < 10; ++k) EXPECT_GT(m.shapedirs.col(k).cwiseAbs().maxCoeff(), 0.005) << k;
}

TEST(DefaultBody, DeterministicBuild) {
  const BodyModel a = BuildDefaultBody();
  const BodyModel& b = DefaultBodyModel();
  EXPECT_EQ(a.v_template, b.v_template);
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.j_regressor, b.j_regressor);
}

}  // namespace
}  // namespace glamr

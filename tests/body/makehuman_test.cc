// ImportMakeHuman on the shared CC0 MakeHuman material: a consistent SMPL-layout model (closed
// body mesh, 24 joints where the rig puts them, T-pose arms, at most 4 influences, a regressor
// that reproduces the rig's joints, ten macro shape directions), saved and loaded back; and
// clear errors for a folder that is not MakeHuman's.
#include "src/body/makehuman.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>

#include "src/body/body_io.h"
#include "src/core/fs.h"
#include "tests/test_util.h"

namespace glamr {
namespace {
namespace fs = std::filesystem;

class MakeHuman : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string dir = test::SharedPath("body/makehuman");
    if (dir.empty()) return;
    report_ = new MakeHumanImportReport;
    model_ = new BodyModel(ImportMakeHuman(dir, {}, report_));
  }
  static void TearDownTestSuite() {
    delete model_;
    delete report_;
    model_ = nullptr;
    report_ = nullptr;
  }
  void SetUp() override {
    std::string dir;
    GLAMR_REQUIRE_SHARED("body/makehuman", dir);
    ASSERT_NE(model_, nullptr);
  }
  static BodyModel* model_;
  static MakeHumanImportReport* report_;
};
BodyModel* MakeHuman::model_ = nullptr;
MakeHumanImportReport* MakeHuman::report_ = nullptr;

TEST_F(MakeHuman, IsAConsistentSmplLayoutBody) {
  const BodyModel& m = *model_;
  EXPECT_TRUE(CheckBodyModel(m).empty());
  EXPECT_EQ(m.num_vertices(), 13380);  // the body part of base.obj, without helper geometry
  EXPECT_EQ(report_->source_vertices, 19158);
  EXPECT_EQ(m.faces.rows(), 26756);    // 13,378 quads split in two
  EXPECT_EQ(CountOpenEdges(m.faces), 0);
  EXPECT_NEAR(report_->height_m, 1.67, 0.03);
  for (Eigen::Index i = 0; i < m.weights.rows(); ++i) {
    ASSERT_LE((m.weights.row(i).array() > 0).count(), 4) << "vertex " << i;
    ASSERT_NEAR(m.weights.row(i).sum(), 1.0, 1e-9) << "vertex " << i;
  }
  EXPECT_GT(report_->vertices_trimmed, 0);  // the merged rig has up to 6; cut to 4
  EXPECT_EQ(m.num_betas(), 10);
  EXPECT_TRUE(report_->missing_targets.empty());
  // Faces point outwards: the signed volume of the closed mesh is positive.
  double volume = 0;
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f)
    volume += m.v_template.row(m.faces(f, 0)).dot(m.v_template.row(m.faces(f, 1)).cross(m.v_template.row(m.faces(f, 2)))) / 6;
  EXPECT_GT(volume, 0.04);  // about 60 litres
  EXPECT_LT(volume, 0.09);
}

TEST_F(MakeHuman, JointsFollowTheSmplTreeInTPose) {
  const BodyModel& m = *model_;
  const JointMat J = m.j_regressor * m.v_template;
  EXPECT_LT(J.row(0).norm(), 0.005);  // pelvis at the origin
  for (int l : {1, 4, 7, 10, 13, 16, 18, 20, 22}) {  // the model's left at +x, mirrored right
    EXPECT_GT(J(l, 0), 0.02) << kSmplJointNames[l];
    EXPECT_NEAR(J(l, 0), -J(l + 1, 0), 0.01) << kSmplJointNames[l];
  }
  EXPECT_GT(J(15, 1), J(12, 1));  // head above neck above spine above pelvis above knees
  EXPECT_GT(J(12, 1), J(9, 1));
  EXPECT_GT(J(9, 1), J(0, 1));
  EXPECT_GT(J(0, 1), J(4, 1) + 0.3);
  EXPECT_GT(J(4, 1), J(7, 1) + 0.3);
  EXPECT_GT(J(10, 2), J(7, 2) + 0.05);  // toes in front of the ankles (facing +z)
  // T-pose: shoulder, elbow and wrist level, arms along +-x (MakeHuman's rest is an A-pose).
  EXPECT_NEAR(report_->arm_angle_deg[0], 50, 5);
  for (int j : {18, 19, 20, 21}) EXPECT_NEAR(J(j, 1), J(16, 1), 0.005) << kSmplJointNames[j];
  EXPECT_LT(report_->regressor_rest_error_mm, 2.0);
  EXPECT_LT(report_->regressor_shape_error_mm, 5.0);
}

TEST_F(MakeHuman, ShapeDirectionsChangeTheSurface) {
  const BodyModel& m = *model_;
  auto height = [&](int k, double b) {
    Eigen::VectorXd beta = Eigen::VectorXd::Zero(m.num_betas());
    beta[k] = b;
    const RowMatX3d v = ShapedVertices(m, beta);
    return v.col(1).maxCoeff() - v.col(1).minCoeff();
  };
  EXPECT_GT(height(3, 1) - height(3, -1), 0.2);  // beta 3: height
  EXPECT_EQ(report_->shape_names[3], "height (+1 max, -1 min)");
  // The directions the shipped targets define move the surface by centimetres; three are zero
  // with them (both universal average targets are empty, and the height targets do not depend
  // on gender or weight) and are kept so that the model has SMPL's ten betas.
  for (int k = 0; k < m.num_betas(); ++k) {
    double most = 0;
    for (Eigen::Index i = 0; i < m.num_vertices(); ++i) most = std::max(most, m.shapedirs.block<3, 1>(3 * i, k).norm());
    if (k == 0 || k == 8 || k == 9) {
      EXPECT_LT(most, 1e-9) << report_->shape_names[k];
    } else {
      EXPECT_GT(most, k == 6 ? 0.005 : 0.01) << report_->shape_names[k];
      EXPECT_LT(most, 1.0) << report_->shape_names[k];
    }
  }
}

TEST_F(MakeHuman, SavedModelLoadsBackUnchanged) {
  const std::string path = test::TempDir("makehuman") + "/makehuman.npz";
  SaveBodyModelNpz(*model_, path);
  const BodyModel back = LoadBodyModelNpz(path);
  EXPECT_EQ(back.num_vertices(), model_->num_vertices());
  EXPECT_EQ(back.faces, model_->faces);
  EXPECT_LT((back.v_template - model_->v_template).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((back.shapedirs - model_->shapedirs).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((back.j_regressor - model_->j_regressor).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((back.weights - model_->weights).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(MakeHumanErrors, NotAMakeHumanFolderIsAClearError) {
  const std::string dir = test::TempDir("makehuman-bad");
  EXPECT_NE(test::ErrorOf([&] { ImportMakeHuman(dir); }).find(dir + "/base.obj: file not found"), std::string::npos);
  AtomicWriteFile(dir + "/base.obj", std::string("v 0 0 0\nv 1 0 0\ng body\nf 1 2 7\n"));
  EXPECT_NE(test::ErrorOf([&] { ImportMakeHuman(dir); }).find("base.obj:4: face index 7 out of range"), std::string::npos);
  AtomicWriteFile(dir + "/base.obj", std::string("v 0 0 0\nv 1 0 0\nv 0 1 0\ng body\nf 1 2 3\n"));
  EXPECT_NE(test::ErrorOf([&] { ImportMakeHuman(dir); }).find("rig.game_engine.json: file not found"), std::string::npos);
  AtomicWriteFile(dir + "/rig.game_engine.json", std::string("{\"pelvis\": {\"parent\": \"\"}}"));
  AtomicWriteFile(dir + "/weights.game_engine.json", std::string("{\"weights\": {}}"));
  EXPECT_NE(test::ErrorOf([&] { ImportMakeHuman(dir); }).find("bone 'pelvis' has no 'head' object"), std::string::npos);
}

}  // namespace
}  // namespace glamr

// The COCO face keypoints chosen on a body: on the head, nose in front on the midline, eyes
// above it and to each side (the model's left at +x), ears at the sides behind the eyes.
#include "synth/coco_export.h"

#include <gtest/gtest.h>

#include "src/body/default_body.h"
#include "tests/test_util.h"

namespace glamr::synth {
namespace {

TEST(CocoExport, FaceVerticesOfTheDefaultBodySitWhereAFaceIs) {
  const BodyModel& m = DefaultBodyModel();
  const std::array<int, kCocoFaceKeypoints> f = CocoFaceVertices(m);
  const RowMatX3d& v = m.v_template;
  const JointMat J = m.j_regressor * v;
  const Eigen::RowVector3d head = J.row(15), nose = v.row(f[0]), le = v.row(f[1]), re = v.row(f[2]), lear = v.row(f[3]),
                           rear = v.row(f[4]);
  EXPECT_LT(std::abs(nose.x()), 0.01);
  EXPECT_GT(nose.z(), head.z() + 0.05);  // in front of the head joint (the model faces +z)
  EXPECT_GT(le.x(), 0.01);
  EXPECT_LT(re.x(), -0.01);
  EXPECT_GT(le.y(), nose.y());
  EXPECT_NEAR(le.x(), -re.x(), 0.01);  // the default body is symmetric
  EXPECT_GT(lear.x(), le.x());
  EXPECT_LT(rear.x(), re.x());
  EXPECT_LT(lear.z(), le.z() - 0.03);  // behind the eyes
  for (int i : f) {
    Eigen::Index j = 0;
    m.weights.row(i).maxCoeff(&j);
    EXPECT_EQ(j, 15) << "vertex " << i;
  }
  EXPECT_EQ(kCocoFromSmplJoint[13], 4);  // left_knee <- L_knee
  EXPECT_STREQ(kCocoKeypointNames[13], "left_knee");
}

TEST(CocoExport, AModelWithoutAHeadIsAnError) {
  BodyModel m = DefaultBodyModel();
  m.weights.col(15).setZero();
  m.weights.col(12).setOnes();
  EXPECT_NE(test::ErrorOf([&] { CocoFaceVertices(m); }).find("no face keypoints"), std::string::npos);
}

}  // namespace
}  // namespace glamr::synth

#include "render/camera.h"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include "src/core/error.h"

namespace glamr::render {
namespace {

TEST(Camera, LookAtLooksAtTheTargetWithWorldUpUp) {
  const Eigen::Vector3d eye(3, -2, 1.5), target(0, 1, 0.9);
  Camera c;
  c.width = 640;
  c.height = 480;
  c.K = CenteredIntrinsics(500, c.width, c.height);
  c.cam_from_world = LookAt(eye, target);
  EXPECT_NEAR((c.R() * c.R().transpose() - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
  EXPECT_NEAR(c.R().determinant(), 1, 1e-12);
  EXPECT_NEAR((c.center_world() - eye).norm(), 0, 1e-12);
  const Eigen::Vector2d p = ProjectToPixel(c, target);
  EXPECT_NEAR(p.x(), 319.5, 1e-9);
  EXPECT_NEAR(p.y(), 239.5, 1e-9);
  // A point above the target appears higher in the image (smaller v).
  EXPECT_LT(ProjectToPixel(c, target + Eigen::Vector3d(0, 0, 0.5)).y(), p.y());
  EXPECT_TRUE(ProjectToPixel(c, eye - (target - eye)).array().isNaN().all());  // behind
  EXPECT_THROW(LookAt(eye, eye), Error);
  EXPECT_THROW(LookAt(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, -1)), Error);
}

TEST(Camera, FocalFromFov) {
  EXPECT_NEAR(FocalFromVerticalFov(90.0, 480), 240.0, 1e-9);
  EXPECT_THROW(FocalFromVerticalFov(0.0, 480), Error);
}

TEST(Camera, FollowCameraSmoothsTheTargetAndKeepsItsOffset) {
  std::vector<Eigen::Vector3d> targets;
  for (int t = 0; t < 60; ++t) targets.emplace_back(0.04 * t, 0.0, 0.9 + ((t % 2) ? 0.05 : -0.05));  // bouncing
  FollowCameraOptions o;
  o.azimuth_deg = 90;  // camera on the +y side
  const auto cams = FollowCameraPath(targets, CenteredIntrinsics(300, 320, 240), 320, 240, o);
  ASSERT_EQ(cams.size(), targets.size());
  for (int t = 10; t < 50; ++t) {
    const Eigen::Vector3d c = cams[static_cast<size_t>(t)].center_world();
    EXPECT_NEAR(c.x(), 0.04 * t, 1e-9);  // moving average of a linear path is exact
    EXPECT_NEAR(c.y(), o.distance_m, 1e-9);
    EXPECT_NEAR(c.z(), 0.9 + o.height_m, 0.01);  // the bounce is averaged away
  }
}

}  // namespace
}  // namespace glamr::render

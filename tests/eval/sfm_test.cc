#include "eval/sfm.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "src/body/default_body.h"
#include "src/core/config.h"
#include "src/core/error.h"
#include "tests/test_util.h"

namespace glamr::eval {
namespace {

// A camera circling the origin at radius 5 m, height 1.5 m, looking at (0, 0, 1).
std::vector<Eigen::Matrix4d> Orbit(int T, double deg_per_frame) {
  std::vector<Eigen::Matrix4d> out;
  for (int t = 0; t < T; ++t) {
    const double a = t * deg_per_frame * M_PI / 180;
    const Eigen::Vector3d c(5 * std::cos(a), 5 * std::sin(a), 1.5), target(0, 0, 1);
    const Eigen::Vector3d fwd = (target - c).normalized(), right = fwd.cross(Eigen::Vector3d::UnitZ()).normalized(),
                          down = fwd.cross(right);
    Eigen::Matrix3d R;
    R << right.transpose(), down.transpose(), fwd.transpose();
    Eigen::Matrix4d C = Eigen::Matrix4d::Identity();
    C.topLeftCorner<3, 3>() = R;
    C.topRightCorner<3, 1>() = -R * c;
    out.push_back(C);
  }
  return out;
}

TEST(CompareCameraPaths, SimilarityAndWorldRotationAreFree) {
  const std::vector<Eigen::Matrix4d> truth = Orbit(30, 1.0);
  // The same path in another world frame (turned, moved) and at another scale: no error.
  Eigen::Matrix4d world_from_other = Eigen::Matrix4d::Identity();
  world_from_other.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, 0.3, 1).normalized()).toRotationMatrix();
  world_from_other.topRightCorner<3, 1>() = Eigen::Vector3d(3, -2, 1);
  std::vector<Eigen::Matrix4d> other;
  for (const Eigen::Matrix4d& C : truth) {
    Eigen::Matrix4d D = C * world_from_other;
    D.topRightCorner<3, 1>() *= 0.3;  // centres scaled by 0.3
    other.push_back(D);
  }
  const CameraPathErrors e = CompareCameraPaths(other, truth);
  EXPECT_LT(e.rot_max_deg, 1e-6);
  EXPECT_LT(e.centre_max_m, 1e-6);
  EXPECT_NEAR(e.path_length_m, 29 * 5 * M_PI / 180, 1e-3);
  // A still camera against the orbit that turns 29 degrees: best aligned to the middle of the
  // turn, 14.5 degrees off at both ends.
  const CameraPathErrors s = CompareCameraPaths(std::vector<Eigen::Matrix4d>(30, truth[0]), truth);
  EXPECT_NEAR(s.rot_max_deg, 14.5, 0.05);
  EXPECT_GT(s.centre_max_m, 1.0);
  EXPECT_THROW(CompareCameraPaths(truth, Orbit(10, 1.0)), Error);
}

TEST(SequenceSfmCameras, RecordsWhyWithoutMasksAndCachesTheRecord) {
  const std::string dir = test::TempDir("sfm-nomasks");
  std::filesystem::create_directories(dir + "/seq/frames");
  Observations obs;
  obs.num_frames = 3;
  obs.num_people = 1;
  obs.K.assign(3, Eigen::Matrix3d::Identity());
  SfmOptions o;
  o.colmap = "/nonexistent/colmap";
  const SfmCameras c = SequenceSfmCameras(DefaultBodyModel(), dir + "/seq", obs, dir + "/cache", o);
  EXPECT_FALSE(c.record.ok);
  EXPECT_NE(c.record.failure.find("frames/"), std::string::npos) << c.record.failure;
  EXPECT_TRUE(c.cam_from_world.empty());
  EXPECT_FALSE(c.record.cached);
  const SfmCameras again = SequenceSfmCameras(DefaultBodyModel(), dir + "/seq", obs, dir + "/cache", o);
  EXPECT_TRUE(again.record.cached);
  EXPECT_EQ(again.record.failure, c.record.failure);
  EXPECT_EQ(ReadJsonFile(dir + "/cache/record.json")["record"]["ok"], false);
}

}  // namespace
}  // namespace glamr::eval

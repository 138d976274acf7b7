// EstimatesBaseline: the linear baseline with another body-pose infiller (ConvAE) and with
// per-frame cameras (SfM).
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "eval/bench_eval.h"
#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/rotation.h"
#include "tests/test_util.h"

namespace glamr::eval {
namespace {

// One person walking along world x at 1 m/s, seen by a camera that dollies along world y; the
// estimates are exact; frames [20, 40) are invisible.
struct DollyCase {
  Observations obs;
  std::vector<Eigen::Matrix4d> cams;
  Eigen::MatrixXd root_world, orient_world;
};

DollyCase MakeDolly(int T) {
  DollyCase d;
  Observations& o = d.obs;
  o.path = "dolly/obs.npz";
  o.num_people = 1;
  o.num_frames = T;
  o.visible = {std::vector<bool>(T, true)};
  for (int t = 20; t < 40; ++t) o.visible[0][t] = false;
  o.K.assign(T, Eigen::Matrix3d::Identity());
  d.root_world = Eigen::MatrixXd::Zero(T, 3);
  d.orient_world = Eigen::MatrixXd::Zero(T, 3);
  Eigen::MatrixXd rc = Eigen::MatrixXd::Zero(T, 3), oc = Eigen::MatrixXd::Zero(T, 3);
  Eigen::Matrix3d R;  // looking along +x, level
  R << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  const Eigen::Vector3d aa = rot::QuatToAxisAngle<double>(Eigen::Vector4d(0.5, 0.5, 0.5, 0.5));
  for (int t = 0; t < T; ++t) {
    d.root_world.row(t) = Eigen::RowVector3d(t / 30.0, 0, 0.95);
    d.orient_world.row(t) = aa.transpose();
    Eigen::Matrix4d C = Eigen::Matrix4d::Identity();
    C.topLeftCorner<3, 3>() = R;
    C.topRightCorner<3, 1>() = -R * Eigen::Vector3d(-4, 0.05 * t, 1.5);
    d.cams.push_back(C);
    if (!o.visible[0][t]) continue;
    rc.row(t) = (R * d.root_world.row(t).transpose() + C.topRightCorner<3, 1>()).transpose();
    oc.row(t) = rot::MatrixToAxisAngle<double>(Eigen::Matrix3d(R * rot::AxisAngleToMatrix<double>(aa))).transpose();
  }
  o.est_root_cam = {rc};
  o.est_orient_cam = {oc};
  o.est_pose_body = {Eigen::MatrixXd::Zero(T, 69)};
  o.est_betas = {Eigen::MatrixXd::Zero(T, 10)};
  o.keypoints_px = {Eigen::MatrixXd::Zero(T, 72)};
  return d;
}

TEST(EstimatesBaseline, PerFrameCamerasAndAnotherPoseInfiller) {
  const DollyCase d = MakeDolly(60);
  // With the true per-frame cameras the world path comes back; the gap is a straight line, as is the truth.
  const std::vector<WorldMotion> m = EstimatesBaseline(DefaultBodyModel(), d.obs, nullptr, d.cams);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_LT((m[0].root_world - d.root_world).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((m[0].root_orient - d.orient_world).cwiseAbs().maxCoeff(), 1e-9);
  // The static camera instead (the linear baseline) sees the dolly as the person drifting sideways.
  const std::vector<WorldMotion> s = EstimatesBaseline(DefaultBodyModel(), d.obs, nullptr);
  const std::vector<WorldMotion> linear = StaticCameraBaseline(DefaultBodyModel(), d.obs, false);
  EXPECT_EQ(s[0].root_world, linear[0].root_world);
  EXPECT_GT(std::abs((s[0].root_world(59, 1) - s[0].root_world(0, 1)) - (d.root_world(59, 1) - d.root_world(0, 1))), 2.0);
  // The pose infiller fills the body pose; visible frames and the trajectory are unchanged.
  int calls = 0;
  const std::vector<WorldMotion> f = EstimatesBaseline(
      DefaultBodyModel(), d.obs,
      [&](const Eigen::MatrixXd& pose, const std::vector<bool>& vis) {
        ++calls;
        Eigen::MatrixXd out = pose;
        for (int t = 0; t < pose.rows(); ++t)
          if (!vis[t]) out.row(t).setConstant(0.1);
        return out;
      },
      d.cams);
  EXPECT_EQ(calls, 1);
  EXPECT_DOUBLE_EQ(f[0].pose_body(30, 5), 0.1);
  EXPECT_DOUBLE_EQ(f[0].pose_body(10, 5), 0.0);
  EXPECT_EQ(f[0].root_world, m[0].root_world);
  EXPECT_THROW(EstimatesBaseline(DefaultBodyModel(), d.obs, nullptr, std::vector<Eigen::Matrix4d>(3, d.cams[0])), Error);
}

}  // namespace
}  // namespace glamr::eval

#include "src/motion/procedural.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/rotation.h"
#include "src/motion/clip_io.h"
#include "src/motion/foot_ground.h"
#include "src/motion/gait_stats.h"
#include "src/motion/import.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

double PathSpeed(const MotionClip& c) {
  double d = 0;
  for (int t = 1; t < c.num_frames(); ++t) d += (c.trans.row(t).head(2) - c.trans.row(t - 1).head(2)).norm();
  return d / c.duration_s();
}

TEST(Procedural, DeterministicBySeed) {
  ProceduralMotionOptions o;
  o.seed = 11;
  o.duration_s = 4;
  o.gait = "mixed";
  const MotionClip a = ProceduralMotion(o), b = ProceduralMotion(o);
  EXPECT_EQ(a.trans, b.trans);
  EXPECT_EQ(a.pose_body, b.pose_body);
  const std::string dir = test::TempDir("proc");
  WriteClipNpz(a, dir + "/a.npz");
  WriteClipNpz(b, dir + "/b.npz");
  EXPECT_EQ(ReadFileBytes(dir + "/a.npz"), ReadFileBytes(dir + "/b.npz"));
  o.seed = 12;
  EXPECT_FALSE(ProceduralMotion(o).trans.isApprox(a.trans));
}

TEST(Procedural, WalksOnTheGroundUprightAndTurns) {
  ProceduralMotionOptions o;
  o.seed = 5;
  o.duration_s = 20;
  o.straight_probability = 0;  // every moving segment curves or turns
  o.pause_probability = 0;
  o.start_standing_probability = 0;
  const MotionClip c = ProceduralMotion(o);
  EXPECT_EQ(c.num_frames(), 600);
  EXPECT_EQ(c.fps, 30);
  EXPECT_EQ(c.licence, "CC0");
  EXPECT_EQ(c.source, "procedural");
  const FootGround feet(DefaultBodyModel());
  const Eigen::VectorXd z = feet.LowestZ(c);
  EXPECT_LT(z.cwiseAbs().maxCoeff(), 1e-9);  // walking: a foot is always on the ground
  EXPECT_GT(PathSpeed(c), 0.8);
  EXPECT_LT(PathSpeed(c), 1.8);
  EXPECT_GT(c.trans.col(2).minCoeff(), 0.75);
  EXPECT_LT(c.trans.col(2).maxCoeff(), 1.0);
  // Upright: the model's y axis stays within 15 degrees of world z; the heading changes.
  for (int t = 0; t < c.num_frames(); ++t) {
    const Mat3 R = rot::AxisAngleToMatrix<double>(c.root_orient.row(t).transpose());
    EXPECT_GT(R.col(1).z(), std::cos(15 * M_PI / 180));
  }
  EXPECT_GT(MeasureGait(c, DefaultBodyModel()).heading_change_deg, 90);
  // Frame 0 facing +x: the model's forward (+z) is world +x to within the pelvis yaw.
  const Mat3 R0 = rot::AxisAngleToMatrix<double>(c.root_orient.row(0).transpose());
  EXPECT_GT(R0.col(2).x(), std::cos(10 * M_PI / 180));
}

TEST(Procedural, StanceFootDoesNotMove) {
  // Whenever an ankle is within 2 mm of its lowest height (the foot flat on the ground, not
  // rolling over its heel or ball) and the other foot is in the air, it moves by less than
  // 3 mm a frame (a skating foot moves 2-4 cm): the foot is planted.
  ProceduralMotionOptions o;
  o.seed = 3;
  o.duration_s = 12;
  const MotionClip c = ProceduralMotion(o);
  const std::vector<JointMat> J = ClipJointsWorld(c, DefaultBodyModel());
  double floor = 1e9;
  for (const JointMat& j : J) floor = std::min({floor, j(7, 2), j(8, 2)});
  int checked = 0;
  for (size_t t = 0; t + 1 < J.size(); ++t)
    for (int a : {7, 8}) {
      const int other = a == 7 ? 8 : 7;
      if (J[t](a, 2) < floor + 0.002 && J[t + 1](a, 2) < floor + 0.002 && J[t](other, 2) > floor + 0.03) {
        EXPECT_LT((J[t + 1].row(a) - J[t].row(a)).norm(), 3e-3) << t;
        ++checked;
      }
    }
  EXPECT_GT(checked, 100);
}

TEST(Procedural, InnerStepOfATurnIsShorterAndTheBodyLeansIn) {
  ProceduralMotionOptions o;
  o.seed = 1;
  o.duration_s = 14;
  o.straight_probability = 0;
  o.pause_probability = 0;
  o.start_standing_probability = 0;
  const MotionClip c = ProceduralMotion(o);
  const std::vector<JointMat> J = ClipJointsWorld(c, DefaultBodyModel());
  // Distance travelled by each ankle while the heading turns left and right: the inner foot
  // (left in a left turn) travels less. The body's up axis tilts toward the inside.
  double left_turn[2] = {0, 0}, right_turn[2] = {0, 0}, lean_left = 0, lean_right = 0;
  int n_left = 0, n_right = 0;
  for (int t = 16; t + 16 < c.num_frames(); ++t) {
    const Quat q0 = rot::AxisAngleToQuat<double>(c.root_orient.row(t - 15).transpose());
    const Quat q1 = rot::AxisAngleToQuat<double>(c.root_orient.row(t + 15).transpose());
    const double turn = rot::WrapAngle(rot::HeadingAngle(q1) - rot::HeadingAngle(q0));  // over one second
    const Mat3 R = rot::AxisAngleToMatrix<double>(c.root_orient.row(t).transpose());
    const double heading = rot::HeadingAngle(rot::AxisAngleToQuat<double>(c.root_orient.row(t).transpose()));
    const double tilt_left = R.col(1).dot(Vec3(-std::sin(heading), std::cos(heading), 0));  // up axis toward the left
    for (int side = 0; side < 2; ++side) {
      const double step = (J[t + 1].row(7 + side) - J[t].row(7 + side)).head<2>().norm();
      if (turn > 0.5) left_turn[side] += step;
      if (turn < -0.5) right_turn[side] += step;
    }
    if (turn > 0.5) lean_left += tilt_left, ++n_left;
    if (turn < -0.5) lean_right += tilt_left, ++n_right;
  }
  ASSERT_GT(n_left, 20);
  ASSERT_GT(n_right, 20);
  EXPECT_LT(left_turn[0], left_turn[1]);
  EXPECT_LT(right_turn[1], right_turn[0]);
  EXPECT_GT(lean_left / n_left, lean_right / n_right);
}

TEST(Procedural, StartsAndStopsWithFeetSideBySide) {
  ProceduralMotionOptions o;
  o.seed = 2;
  o.duration_s = 20;
  o.pause_probability = 0.5;
  const MotionClip c = ProceduralMotion(o);
  const std::vector<JointMat> J = ClipJointsWorld(c, DefaultBodyModel());
  // Frames where the pelvis stands still for half a second: both feet flat beside each other.
  int still = 0;
  for (int t = 15; t + 15 < c.num_frames(); ++t) {
    if ((c.trans.row(t + 15) - c.trans.row(t - 15)).norm() > 1e-6) continue;
    ++still;
    const Eigen::Vector3d d = (J[t].row(7) - J[t].row(8)).transpose();
    EXPECT_LT(std::abs(d.z()), 0.01) << t;
    EXPECT_LT(d.head<2>().norm(), 0.25) << t;
  }
  EXPECT_GT(still, 15);
  EXPECT_GT(PathSpeed(c), 0.2);
}

TEST(Procedural, StaysInsideItsArea) {
  for (uint64_t seed = 0; seed < 6; ++seed) {
    ProceduralMotionOptions o;
    o.seed = seed;
    o.duration_s = 20;
    o.area_radius_m = 1.5;
    o.area_x_m = 1, o.area_y_m = -2;
    o.start_x_m = 1.5, o.start_y_m = -2;
    o.gait = seed % 2 ? "walk" : "mixed";
    const MotionClip c = ProceduralMotion(o);
    for (int t = 0; t < c.num_frames(); ++t) ASSERT_LE(std::hypot(c.trans(t, 0) - 1, c.trans(t, 1) + 2), 1.5) << seed << " " << t;
    EXPECT_GT(PathSpeed(c), 0.15) << seed;
  }
  ProceduralMotionOptions o;
  o.area_radius_m = 1;
  o.start_x_m = 2;
  EXPECT_NE(test::ErrorOf([&] { ProceduralMotion(o); }).find("not inside the area"), std::string::npos);
}

TEST(Procedural, JogIsFasterWithFlight) {
  ProceduralMotionOptions o;
  o.seed = 2;
  o.duration_s = 6;
  o.gait = "jog";
  o.pause_probability = 0;
  o.start_standing_probability = 0;
  const MotionClip c = ProceduralMotion(o);
  EXPECT_GT(PathSpeed(c), 1.8);
  const FootGround feet(DefaultBodyModel());
  const Eigen::VectorXd z = feet.LowestZ(c);
  EXPECT_GT(z.maxCoeff(), 0.02);   // both feet leave the ground
  EXPECT_GT(z.minCoeff(), -1e-9);  // never below it
  o.gait = "swim";
  EXPECT_THROW(ProceduralMotion(o), Error);
}

// Real walks from ../shared/mocap set the thresholds: CMU subject 07 walks straight, Bandai
// walks with a 90 degree turn.
TEST(Procedural, GaitWithinTheRangeOfRealWalks) {
  std::string root;
  GLAMR_REQUIRE_SHARED("mocap", root);
  std::vector<std::string> files;
  for (const char* f : {"cmu/bvh/07/07_01.bvh", "cmu/bvh/07/07_02.bvh", "cmu/bvh/07/07_03.bvh",
                        "bandai/dataset-2/dataset-2_walk-turn-left_normal_001.bvh.gz",
                        "bandai/dataset-2/dataset-2_walk-turn-right_normal_001.bvh.gz"})
    files.push_back(root + "/" + f);
  double ankle_max = 0, p99_max = 0, turn_mean_max = 0, step_min = 1e9, step_max = 0;
  for (const MotionSourceFile& f : FindMotionFiles(files)) {
    const MotionClip c = ImportMotionFile(f, nullptr).clip;
    const GaitStats g = MeasureGait(c, DefaultBodyModel());
    std::printf("real %s: lower ankle %.3f m/s, turn %.1f (p99 %.1f) deg/s, step %.2f m\n", f.rel.c_str(), g.lower_ankle_speed_median_mps,
                g.turn_rate_mean_deg_s, g.turn_rate_p99_deg_s, g.step_length_median_m);
    ankle_max = std::max(ankle_max, g.lower_ankle_speed_median_mps);
    p99_max = std::max(p99_max, g.turn_rate_p99_deg_s);
    turn_mean_max = std::max(turn_mean_max, g.turn_rate_mean_deg_s);
    step_min = std::min(step_min, g.step_length_median_m);
    step_max = std::max(step_max, g.step_length_median_m);
  }
  ASSERT_GT(step_max, 0);
  for (uint64_t seed = 0; seed < 6; ++seed) {
    ProceduralMotionOptions o;
    o.seed = seed;
    o.duration_s = 10;
    const GaitStats g = MeasureGait(ProceduralMotion(o), DefaultBodyModel());
    std::printf("procedural %d: lower ankle %.3f m/s, turn %.1f (p99 %.1f) deg/s, step %.2f m\n", static_cast<int>(seed),
                g.lower_ankle_speed_median_mps, g.turn_rate_mean_deg_s, g.turn_rate_p99_deg_s, g.step_length_median_m);
    EXPECT_LE(g.lower_ankle_speed_median_mps, ankle_max) << seed;  // feet as planted as in real walks
    EXPECT_LE(g.turn_rate_p99_deg_s, 1.5 * p99_max) << seed;     // turns no sharper than real ones
    EXPECT_LE(g.turn_rate_mean_deg_s, 1.5 * turn_mean_max) << seed;
    EXPECT_GE(g.step_length_median_m, 0.8 * step_min) << seed;   // real step lengths
    EXPECT_LE(g.step_length_median_m, 1.2 * step_max) << seed;
  }
}

TEST(GaitStats, SkatingFeetAndCirclingAreSeen) {
  // A rigid body sliding along x at 1 m/s while turning at 90 deg/s about its pelvis: both
  // ankles move, no footfall is planted and the turn rate is measured.
  const JointMat rest = RestJoints(DefaultBodyModel(), Eigen::VectorXd());
  std::vector<JointMat> J;
  for (int t = 0; t < 90; ++t) {
    const double a = 0.5 * M_PI * t / 30.0;
    JointMat p = JointMat::Zero();
    p.row(0) = rot::MatrixToAxisAngle<double>(rot::AxisAngleToMatrix<double>(Vec3(0, 0, a)) *
                                              rot::QuatToMatrix<double>(Quat(0.5, 0.5, 0.5, 0.5)))
                   .transpose();
    J.push_back(ForwardKinematics(rest, kSmplParents, p, Vec3(t / 30.0, 0, 0.9)));
  }
  const GaitStats g = MeasureGait(J, 30);
  EXPECT_GT(g.lower_ankle_speed_median_mps, 0.8);
  EXPECT_NEAR(g.root_speed_mean_mps, 1.0, 1e-9);
  EXPECT_NEAR(g.turn_rate_mean_deg_s, 90, 3);
  EXPECT_NEAR(g.heading_change_deg, 90.0 * 89 / 30, 3);  // 89 frame intervals
  EXPECT_EQ(MeasureGait(std::vector<JointMat>(1, rest), 30).frames, 1);
}

}  // namespace
}  // namespace glamr

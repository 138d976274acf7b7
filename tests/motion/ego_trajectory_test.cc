#include "src/motion/ego_trajectory.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "src/core/error.h"

namespace glamr {
namespace {

// World root orientation (axis-angle) of a body with heading phi and a small tilt.
Vec3 RootAA(double phi, const Vec3& tilt_aa) {
  const Quat q = rot::QuatMul(rot::QuatFromHeading(phi), rot::QuatMul(rot::AxisAngleToQuat(tilt_aa), BaseOrientation()));
  return rot::QuatToAxisAngle(q);
}

// A wandering trajectory: heading random walk (crossing +-pi), forward/side steps, bobbing
// height and tilt.
void RandomTrajectory(int n, unsigned seed, Eigen::MatrixXd* trans, Eigen::MatrixXd* orient) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  trans->resize(n, 3);
  orient->resize(n, 3);
  double phi = 2.5, x = 3, y = -1;
  for (int t = 0; t < n; ++t) {
    phi += 0.08 + 0.05 * g(rng);
    x += 0.04 * std::cos(phi) + 0.01 * g(rng);
    y += 0.04 * std::sin(phi) + 0.01 * g(rng);
    trans->row(t) << x, y, 0.9 + 0.05 * std::sin(0.3 * t);
    orient->row(t) = RootAA(phi, Vec3(0.2 * g(rng), 0.2 * g(rng), 0.1 * g(rng))).transpose();
  }
}

double MaxRotationError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  double e = 0;
  for (Eigen::Index t = 0; t < a.rows(); ++t)
    e = std::max(e, rot::GeodesicAngle<double>(rot::AxisAngleToMatrix<double>(a.row(t).transpose()),
                                               rot::AxisAngleToMatrix<double>(b.row(t).transpose())));
  return e;
}

TEST(EgoTrajectory, BaseOrientationFacesPlusXWithHeadingZero) {
  const Mat3 B = rot::QuatToMatrix(BaseOrientation());
  EXPECT_TRUE(B.isApprox((Mat3() << 0, 0, 1, 1, 0, 0, 0, 1, 0).finished(), 1e-12));
  // The model's forward (+z) and up (+y) go to world +x and +z.
  EXPECT_TRUE((B * Vec3(0, 0, 1)).isApprox(Vec3(1, 0, 0), 1e-12));
  EXPECT_TRUE((B * Vec3(0, 1, 0)).isApprox(Vec3(0, 0, 1), 1e-12));
  EXPECT_NEAR(RootHeading(BaseOrientation()), 0.0, 1e-12);
  EXPECT_NEAR(RootHeading(rot::AxisAngleToQuat<double>(RootAA(1.2, Vec3::Zero()))), 1.2, 1e-12);
}

TEST(EgoTrajectory, RoundTripGlobalEgoGlobal) {
  Eigen::MatrixXd trans, orient;
  RandomTrajectory(400, 7, &trans, &orient);
  const Eigen::MatrixXd ego = GlobalToEgo(trans, orient);
  ASSERT_EQ(ego.rows(), 400);
  ASSERT_EQ(ego.cols(), kEgoDim);
  Eigen::MatrixXd trans2, orient2;
  EgoToGlobal(ego, &trans2, &orient2);
  EXPECT_LT((trans2 - trans).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(MaxRotationError(orient, orient2), 1e-6);
}

TEST(EgoTrajectory, RoundTripEgoGlobalEgo) {
  // A valid ego trajectory (unit (cos, sin), heading-free tilt) survives the other direction.
  Eigen::MatrixXd trans, orient;
  RandomTrajectory(100, 11, &trans, &orient);
  const Eigen::MatrixXd ego = GlobalToEgo(trans, orient);
  Eigen::MatrixXd trans2, orient2;
  EgoToGlobal(ego, &trans2, &orient2);
  EXPECT_LT((GlobalToEgo(trans2, orient2) - ego).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(EgoTrajectory, EtaHasNoHeading) {
  Eigen::MatrixXd trans, orient;
  RandomTrajectory(50, 3, &trans, &orient);
  const Eigen::MatrixXd ego = GlobalToEgo(trans, orient);
  for (int t = 0; t < 50; ++t) {
    const Mat3 eta = rot::SixDToMatrix<double>(ego.row(t).segment<6>(kEgoEta).transpose());
    EXPECT_NEAR(rot::HeadingAngle(rot::MatrixToQuat(eta)), 0.0, 1e-9) << "frame " << t;
    EXPECT_NEAR(ego.row(t).segment<2>(kEgoDphi).norm(), 1.0, 1e-12);
  }
}

TEST(EgoTrajectory, MovingOrTurningChangesOnlyFrameZero) {
  Eigen::MatrixXd trans, orient;
  RandomTrajectory(120, 5, &trans, &orient);
  const Eigen::MatrixXd ego = GlobalToEgo(trans, orient);
  for (double alpha : {0.0, 0.7, -2.9, M_PI}) {
    const Mat3 Rz = rot::AxisAngleToMatrix(Vec3(0, 0, alpha));
    const Vec3 shift(-4.0, 2.5, 0.0);
    Eigen::MatrixXd trans2 = trans, orient2 = orient;
    for (int t = 0; t < 120; ++t) {
      trans2.row(t) = (Rz * trans.row(t).transpose() + shift).transpose();
      orient2.row(t) = rot::MatrixToAxisAngle<double>(Rz * rot::AxisAngleToMatrix<double>(orient.row(t).transpose())).transpose();
    }
    const Eigen::MatrixXd ego2 = GlobalToEgo(trans2, orient2);
    EXPECT_LT((ego2.bottomRows(119) - ego.bottomRows(119)).cwiseAbs().maxCoeff(), 1e-9) << "alpha " << alpha;
    // Frame 0: new absolute xy and heading, same height and tilt.
    const Vec3 xy0 = Rz * trans.row(0).transpose() + shift;
    EXPECT_NEAR(ego2(0, kEgoDxy), xy0.x(), 1e-9);
    EXPECT_NEAR(ego2(0, kEgoDxy + 1), xy0.y(), 1e-9);
    const double phi0 = std::atan2(ego(0, kEgoDphi + 1), ego(0, kEgoDphi));
    const double phi0_2 = std::atan2(ego2(0, kEgoDphi + 1), ego2(0, kEgoDphi));
    EXPECT_NEAR(rot::WrapAngle(phi0_2 - phi0 - alpha), 0.0, 1e-9);
    EXPECT_LT((ego2.row(0).segment<7>(kEgoZ) - ego.row(0).segment<7>(kEgoZ)).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(EgoTrajectory, StraightWalkGivesConstantStep) {
  // Facing heading 1.1 and walking forward 1.2 m/s at 30 fps: (dx, dy) = (0.04, 0) every frame.
  const int n = 90;
  const double phi = 1.1, step = 1.2 / 30.0;
  Eigen::MatrixXd trans(n, 3), orient(n, 3);
  for (int t = 0; t < n; ++t) {
    trans.row(t) << 1 + t * step * std::cos(phi), -2 + t * step * std::sin(phi), 0.93;
    orient.row(t) = RootAA(phi, Vec3::Zero()).transpose();
  }
  const Eigen::MatrixXd ego = GlobalToEgo(trans, orient);
  for (int t = 1; t < n; ++t) {
    EXPECT_NEAR(ego(t, kEgoDxy), step, 1e-12) << t;
    EXPECT_NEAR(ego(t, kEgoDxy + 1), 0.0, 1e-12) << t;
    EXPECT_NEAR(ego(t, kEgoDphi), 1.0, 1e-12) << t;
    EXPECT_NEAR(ego(t, kEgoDphi + 1), 0.0, 1e-12) << t;
  }
  EXPECT_NEAR(ego(0, kEgoDxy), 1.0, 1e-12);
  EXPECT_NEAR(ego(0, kEgoDxy + 1), -2.0, 1e-12);
  EXPECT_NEAR(std::atan2(ego(0, kEgoDphi + 1), ego(0, kEgoDphi)), phi, 1e-12);
  for (int t = 0; t < n; ++t) EXPECT_NEAR(ego(t, kEgoZ), 0.93, 1e-12);
  // No tilt: eta is the identity.
  Vec6 id;
  id << 1, 0, 0, 0, 1, 0;
  EXPECT_LT((ego.row(n / 2).segment<6>(kEgoEta).transpose() - id).cwiseAbs().maxCoeff(), 1e-12);
  // A side step to the body's left (+90 degrees from heading) gives dy > 0.
  Eigen::MatrixXd side = trans;
  for (int t = 0; t < n; ++t) side.row(t) << t * step * -std::sin(phi), t * step * std::cos(phi), 0.93;
  const Eigen::MatrixXd ego_side = GlobalToEgo(side, orient);
  EXPECT_NEAR(ego_side(5, kEgoDxy), 0.0, 1e-12);
  EXPECT_NEAR(ego_side(5, kEgoDxy + 1), step, 1e-12);
}

TEST(EgoTrajectory, HeadingsCrossingPiAccumulateWithoutJumps) {
  // Turning in place at 0.2 rad per frame through +-pi several times.
  const int n = 100;
  const double rate = 0.2, phi_start = 3.0;
  Eigen::MatrixXd trans = Eigen::MatrixXd::Zero(n, 3), orient(n, 3);
  for (int t = 0; t < n; ++t) orient.row(t) = RootAA(phi_start + rate * t, Vec3(0.1, 0, 0)).transpose();
  const Eigen::MatrixXd ego = GlobalToEgo(trans, orient);
  for (int t = 1; t < n; ++t) EXPECT_NEAR(std::atan2(ego(t, kEgoDphi + 1), ego(t, kEgoDphi)), rate, 1e-9) << t;
  Eigen::MatrixXd trans2, orient2;
  Eigen::VectorXd heading;
  EgoToGlobal(ego, &trans2, &orient2, &heading);
  ASSERT_EQ(heading.size(), n);
  for (int t = 0; t < n; ++t) EXPECT_NEAR(heading[t], phi_start + rate * t, 1e-9) << t;
  EXPECT_LT(MaxRotationError(orient, orient2), 1e-9);
}

TEST(EgoTrajectory, SetEgoStartMovesTheWholeTrajectory) {
  Eigen::MatrixXd trans, orient;
  RandomTrajectory(60, 9, &trans, &orient);
  Eigen::MatrixXd ego = GlobalToEgo(trans, orient);
  SetEgoStart(&ego, 0, 0, 0);
  Eigen::MatrixXd trans2, orient2;
  EgoToGlobal(ego, &trans2, &orient2);
  EXPECT_NEAR(trans2(0, 0), 0.0, 1e-12);
  EXPECT_NEAR(trans2(0, 1), 0.0, 1e-12);
  EXPECT_NEAR(RootHeading(rot::AxisAngleToQuat<double>(orient2.row(0).transpose())), 0.0, 1e-9);
  // Distances from the start are preserved.
  for (int t = 0; t < 60; t += 7)
    EXPECT_NEAR((trans2.row(t) - trans2.row(0)).norm(), (trans.row(t) - trans.row(0)).norm(), 1e-9);
}

TEST(EgoTrajectory, BadShapesThrow) {
  EXPECT_THROW(GlobalToEgo(Eigen::MatrixXd::Zero(5, 3), Eigen::MatrixXd::Zero(4, 3)), Error);
  EXPECT_THROW(GlobalToEgo(Eigen::MatrixXd::Zero(5, 2), Eigen::MatrixXd::Zero(5, 3)), Error);
  Eigen::MatrixXd tr, ro;
  EXPECT_THROW(EgoToGlobal(Eigen::MatrixXd::Zero(5, 10), &tr, &ro), Error);
}

}  // namespace
}  // namespace glamr

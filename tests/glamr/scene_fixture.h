// Test sequences for Stage IV and the pipeline, built in code until `glamr synth` exists: the
// default body walks a procedural path, a known camera films it, joints are projected with K to
// give keypoints, and the camera-frame estimates are exact. Header-only so that the benchmark
// can use it too.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "src/body/body_model.h"
#include "src/body/default_body.h"
#include "src/core/npy.h"
#include "src/core/rotation.h"
#include "src/glamr/global_opt.h"
#include "src/motion/clip.h"
#include "src/motion/ego_trajectory.h"
#include "src/motion/procedural.h"

namespace glamr::test {

struct SceneOptions {
  int frames = 90;
  int people = 1;
  uint64_t seed = 1;
  double cam_distance_m = 4.5;   // from the people's midpoint at frame 0
  double cam_height_m = 0.9;     // camera centre height (0.9: level with the pelvis)
  double look_height_m = 0.9;    // height of the point the camera looks at
  double cam_speed_m_s = 0.0;    // dolly speed of the camera centre along world y
  double person_spacing_m = 1.5;  // people side by side along world y
  bool cam_follows = true;        // false: the camera keeps looking where the people were at frame 0
  bool cam_in_front = false;      // the camera stands cam_distance_m ahead of the walk, facing it (people walk in depth)
};

struct Scene {
  double fps = 30;
  int T = 0;
  std::vector<MotionClip> truth;  // world pelvis positions (default body, betas 0)
  std::vector<Eigen::Matrix4d> cam_from_world;
  Eigen::Matrix3d K;
  std::vector<Eigen::MatrixXd> joints_world;  // T x 72
  std::vector<Eigen::MatrixXd> est_root_cam, est_orient_cam, keypoints;  // T x 3, T x 3, T x 72
};

inline Eigen::Matrix4d LookAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& target) {
  const Eigen::Vector3d fwd = (target - centre).normalized();
  const Eigen::Vector3d right = fwd.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = fwd.cross(right);
  Eigen::Matrix3d R;
  R.row(0) = right.transpose();
  R.row(1) = down.transpose();
  R.row(2) = fwd.transpose();
  Eigen::Matrix4d C = Eigen::Matrix4d::Identity();
  C.topLeftCorner<3, 3>() = R;
  C.topRightCorner<3, 1>() = -R * centre;
  return C;
}

inline Scene MakeScene(const SceneOptions& o) {
  Scene s;
  s.T = o.frames;
  s.K << 600, 0, 150, 0, 600, 300, 0, 0, 1;
  const BodyModel& body = DefaultBodyModel();
  for (int i = 0; i < o.people; ++i) {
    ProceduralMotionOptions po;
    po.seed = o.seed + 17 * i;
    po.duration_s = o.frames / 30.0 + 0.1;
    po.start_y_m = i * o.person_spacing_m;
    po.max_turn_rate_deg_s = 25;
    MotionClip c = ProceduralMotion(po);
    c.trans.conservativeResize(o.frames, 3);
    c.root_orient.conservativeResize(o.frames, 3);
    c.pose_body.conservativeResize(o.frames, 69);
    s.truth.push_back(c);
  }
  // Camera: to the side of the walking direction, panning to keep the people's midpoint centred.
  Eigen::Vector3d mid0 = Eigen::Vector3d::Zero();
  for (const MotionClip& c : s.truth) mid0 += c.trans.row(0).transpose() / o.people;
  const double h0 = RootHeading(rot::AxisAngleToQuat<double>(s.truth[0].root_orient.row(0).transpose()));
  const Eigen::Vector3d side(-std::sin(h0), std::cos(h0), 0);
  const Eigen::Vector3d fwd(std::cos(h0), std::sin(h0), 0);
  for (int t = 0; t < o.frames; ++t) {
    Eigen::Vector3d mid = Eigen::Vector3d::Zero();
    for (const MotionClip& c : s.truth) mid += c.trans.row(t).transpose() / o.people;
    Eigen::Vector3d centre = o.cam_in_front ? Eigen::Vector3d(mid0 + o.cam_distance_m * fwd + 0.5 * side)
                                            : Eigen::Vector3d(mid0 - o.cam_distance_m * side + fwd * 1.0);
    centre += fwd * (o.cam_speed_m_s * t / 30.0);
    centre.z() = o.cam_height_m;
    Eigen::Vector3d target = o.cam_follows ? mid : mid0;
    target.z() = o.look_height_m;
    s.cam_from_world.push_back(LookAt(centre, target));
  }
  for (int i = 0; i < o.people; ++i) {
    const MotionClip& c = s.truth[i];
    BodyPoser poser(body, Eigen::VectorXd::Zero(10));
    Eigen::MatrixXd J(o.frames, 72), rc(o.frames, 3), oc(o.frames, 3), kp(o.frames, 72);
    for (int t = 0; t < o.frames; ++t) {
      JointMat pose = JointMat::Zero();
      pose.row(0) = c.root_orient.row(t);
      for (int j = 1; j < kNumJoints; ++j) pose.row(j) = c.pose_body.row(t).segment<3>(3 * (j - 1));
      const JointMat X = poser.Joints(pose, c.trans.row(t).transpose());
      const Eigen::Matrix3d R = s.cam_from_world[t].topLeftCorner<3, 3>();
      const Eigen::Vector3d tc = s.cam_from_world[t].topRightCorner<3, 1>();
      for (int j = 0; j < kNumJoints; ++j) {
        J.row(t).segment<3>(3 * j) = X.row(j);
        const Eigen::Vector3d xc = R * X.row(j).transpose() + tc;
        const Eigen::Vector3d uv = s.K * (xc / xc.z());
        kp(t, 3 * j) = uv.x(), kp(t, 3 * j + 1) = uv.y(), kp(t, 3 * j + 2) = 1.0;
      }
      rc.row(t) = (R * X.row(0).transpose() + tc).transpose();
      oc.row(t) = rot::MatrixToAxisAngle<double>(R * rot::AxisAngleToMatrix<double>(c.root_orient.row(t).transpose())).transpose();
    }
    s.joints_world.push_back(J);
    s.est_root_cam.push_back(rc);
    s.est_orient_cam.push_back(oc);
    s.keypoints.push_back(kp);
  }
  return s;
}

// A wrong start for the optimiser: the true ego trajectory with slower steps, a heading drift
// and a height offset, accumulated from `start` xy/heading offsets relative to the truth.
inline void PerturbedTrajectory(const MotionClip& truth, double dx0, double dy0, double dheading0, Eigen::MatrixXd* trans,
                                Eigen::MatrixXd* orient) {
  Eigen::MatrixXd ego = GlobalToEgo(truth.trans, truth.root_orient);
  for (int t = 1; t < ego.rows(); ++t) {
    ego(t, kEgoDxy) *= 0.85;
    ego(t, kEgoDxy + 1) *= 0.85;
    const double dphi = std::atan2(ego(t, kEgoDphi + 1), ego(t, kEgoDphi)) + 0.004;
    ego(t, kEgoDphi) = std::cos(dphi), ego(t, kEgoDphi + 1) = std::sin(dphi);
    ego(t, kEgoZ) += 0.04;
  }
  ego(0, kEgoZ) += 0.04;
  const double h0 = std::atan2(ego(0, kEgoDphi + 1), ego(0, kEgoDphi));
  SetEgoStart(&ego, ego(0, kEgoDxy) + dx0, ego(0, kEgoDxy + 1) + dy0, h0 + dheading0);
  EgoToGlobal(ego, trans, orient);
}

// Stage IV input for a scene: exact estimates and keypoints, the exact ego trajectory as the
// prediction, a perturbed initial trajectory (person i > 0 also offset by `offset_others`), and
// cameras initialised from person 0 as the pipeline does.
inline GlobalOptInput MakeOptInput(const Scene& s, double offset_others_m = 0.0) {
  GlobalOptInput in;
  in.fps = s.fps;
  in.K = {s.K};
  for (int i = 0; i < static_cast<int>(s.truth.size()); ++i) {
    GlobalOptPerson p;
    const MotionClip& c = s.truth[i];
    p.pose_body = c.pose_body;
    p.betas = Eigen::MatrixXd::Zero(s.T, 10);
    PerturbedTrajectory(c, i > 0 ? offset_others_m : 0.0, i > 0 ? -0.5 * offset_others_m : 0.0, i > 0 ? 0.3 : 0.0,
                        &p.init_root_world, &p.init_orient_world);
    p.ego_pred = GlobalToEgo(c.trans, c.root_orient);
    p.visible.assign(s.T, true);
    p.est_root_cam = s.est_root_cam[i];
    p.est_orient_cam = s.est_orient_cam[i];
    p.keypoints_px = s.keypoints[i];
    in.people.push_back(p);
  }
  for (int t = 0; t < s.T; ++t) {
    const GlobalOptPerson& p = in.people[0];
    in.init_cam_from_world.push_back(CameraFromPersonPose(p.init_root_world.row(t).transpose(), p.init_orient_world.row(t).transpose(),
                                                          p.est_root_cam.row(t).transpose(), p.est_orient_cam.row(t).transpose()));
  }
  return in;
}

// Largest camera rotation error (degrees) and largest camera centre error (m) over frames.
inline double MaxCamRotErrorDeg(const std::vector<Eigen::Matrix4d>& a, const std::vector<Eigen::Matrix4d>& b) {
  double m = 0;
  for (size_t t = 0; t < a.size(); ++t)
    m = std::max(m, rot::GeodesicAngle<double>(Mat3(a[t].topLeftCorner<3, 3>()), Mat3(b[t].topLeftCorner<3, 3>())));
  return m * 180.0 / M_PI;
}
inline double MaxRootError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).rowwise().norm().maxCoeff();
}

// Writes the scene's observations as an obs.npz of docs/dataset-format.md (visibility from
// `visible`, P x T; all frames when empty).
inline void WriteObsNpz(const Scene& s, const std::string& path, const std::vector<std::vector<bool>>& visible = {}) {
  const int64_t P = static_cast<int64_t>(s.truth.size()), T = s.T;
  std::vector<double> K, kp, rc, oc, pb, betas;
  std::vector<bool> vis;
  for (int t = 0; t < T; ++t)
    for (int a = 0; a < 9; ++a) K.push_back(s.K(a / 3, a % 3));
  for (int64_t i = 0; i < P; ++i)
    for (int t = 0; t < T; ++t) {
      const bool v = visible.empty() || visible[i][t];
      vis.push_back(v);
      for (int c = 0; c < 72; ++c) kp.push_back(v ? s.keypoints[i](t, c) : 0.0);
      for (int c = 0; c < 3; ++c) rc.push_back(v ? s.est_root_cam[i](t, c) : 0.0);
      for (int c = 0; c < 3; ++c) oc.push_back(v ? s.est_orient_cam[i](t, c) : 0.0);
      for (int c = 0; c < 69; ++c) pb.push_back(v ? s.truth[i].pose_body(t, c) : 0.0);
      for (int c = 0; c < 10; ++c) betas.push_back(0.0);
    }
  NpzMap m;
  m["fps"] = NdArray::From<double>({}, {s.fps});
  m["K"] = NdArray::From<double>({T, 3, 3}, K);
  m["image_size"] = NdArray::From<int32_t>({2}, {300, 600});
  m["visible"] = NdArray::From<bool>({P, T}, vis);
  m["keypoints_2d"] = NdArray::From<double>({P, T, 24, 3}, kp);
  m["est_root_cam"] = NdArray::From<double>({P, T, 3}, rc);
  m["est_root_orient_cam"] = NdArray::From<double>({P, T, 3}, oc);
  m["est_pose_body"] = NdArray::From<double>({P, T, 69}, pb);
  m["est_betas"] = NdArray::From<double>({P, T, 10}, betas);
  WriteNpz(path, m);
}

}  // namespace glamr::test

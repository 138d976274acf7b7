#include "src/glamr/global_opt.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <memory>

#include "src/core/error.h"
#include "src/core/rotation.h"
#include "src/motion/ego_trajectory.h"

namespace glamr {
namespace {

// ---------------------------------------------------------------------------------------------
// Small templated pieces for the residuals (quaternions w x y z, as in Ceres and src/core).

// q' = q * conj(b), b = (0.5, 0.5, 0.5, 0.5): the root orientation without the base orientation.
template <class T> void RemoveBase(const T* q, T* qp) {
  const T cb[4] = {T(0.5), T(-0.5), T(-0.5), T(-0.5)};
  ceres::QuaternionProduct(q, cb, qp);
}

// cos and sin of the heading phi = 2 atan2(q'_z, q'_w), without atan2.
template <class T> void HeadingCosSin(const T* qp, T* c, T* s) {
  const T n = qp[0] * qp[0] + qp[3] * qp[3] + T(1e-12);
  *c = (qp[0] * qp[0] - qp[3] * qp[3]) / n;
  *s = T(2) * qp[0] * qp[3] / n;
}

// 6D of eta = q_phi^-1 * q' (columns c0, c1 of its rotation matrix).
template <class T> void Eta6D(const T* qp, T* eta6) {
  const T cphi[4] = {qp[0], T(0), T(0), -qp[3]};  // conj of the (unnormalised) heading quaternion
  T eta[4];
  ceres::QuaternionProduct(cphi, qp, eta);
  T R[9];
  ceres::QuaternionToRotation(eta, R);  // normalises
  eta6[0] = R[0], eta6[1] = R[3], eta6[2] = R[6];
  eta6[3] = R[1], eta6[4] = R[4], eta6[5] = R[7];
}

template <class T> void Conj(const T* q, T* out) {
  out[0] = q[0], out[1] = -q[1], out[2] = -q[2], out[3] = -q[3];
}

// Axis-angle of a * conj(b): the rotation from b to a.
template <class T> void RelativeAngleAxis(const T* a, const T* b, T* aa) {
  T cb[4], d[4];
  Conj(b, cb);
  ceres::QuaternionProduct(a, cb, d);
  ceres::QuaternionToAngleAxis(d, aa);
}

// ---------------------------------------------------------------------------------------------
// Cost functors: one residual meaning each.

// E_2D: r = Pi(K, R_c (R_r o + p) + t_c) - x, pixels; o is the joint's pelvis-relative offset.
// ls: log of the focal-length scale (GlobalOptOptions::optimize_focal), multiplying fx, fy and skew.
struct KeypointCost {
  double o[3], fx, fy, cx, cy, skew, u, v;
  template <class T> bool operator()(const T* qc, const T* tc, const T* qr, const T* pr, const T* ls, T* r) const {
    const T off[3] = {T(o[0]), T(o[1]), T(o[2])};
    T xw[3], xc[3];
    ceres::UnitQuaternionRotatePoint(qr, off, xw);
    for (int k = 0; k < 3; ++k) xw[k] += pr[k];
    ceres::UnitQuaternionRotatePoint(qc, xw, xc);
    for (int k = 0; k < 3; ++k) xc[k] += tc[k];
    // Points behind the camera are clamped to a small depth so the residual stays finite.
    T z = xc[2];
    if (z < T(0.05)) z = T(0.05);
    const T xn = xc[0] / z, yn = xc[1] / z, f = exp(ls[0]);
    r[0] = f * (T(fx) * xn + T(skew) * yn) + T(cx) - T(u);
    r[1] = f * T(fy) * yn + T(cy) - T(v);
    return true;
  }
};

// E_traj orientation: r = w Log(conj(q_est) * q_c * q_r) (geodesic angle as axis-angle).
struct TrajOrientCost {
  double q_est[4], w;
  template <class T> bool operator()(const T* qc, const T* qr, T* r) const {
    T cam_root[4], ce[4], d[4];
    ceres::QuaternionProduct(qc, qr, cam_root);
    const T qe[4] = {T(q_est[0]), T(q_est[1]), T(q_est[2]), T(q_est[3])};
    Conj(qe, ce);
    ceres::QuaternionProduct(ce, cam_root, d);
    ceres::QuaternionToAngleAxis(d, r);
    for (int k = 0; k < 3; ++k) r[k] *= T(w);
    return true;
  }
};

// E_traj translation: r = w (R_c p + t_c - p_est(s)). The estimator's depth was read through
// the given focal length, so under a focal scale s = exp(ls) its depth is s times longer
// (x and y stay: x = u z / f).
struct TrajTransCost {
  double p_est[3], w;
  template <class T> bool operator()(const T* qc, const T* tc, const T* pr, const T* ls, T* r) const {
    T pc[3];
    ceres::UnitQuaternionRotatePoint(qc, pr, pc);
    const T est[3] = {T(p_est[0]), T(p_est[1]), exp(ls[0]) * T(p_est[2])};
    for (int k = 0; k < 3; ++k) r[k] = T(w) * (pc[k] + tc[k] - est[k]);
    return true;
  }
};

// Prior on the log focal scale: r = w ls.
struct FocalPriorCost {
  double w;
  template <class T> bool operator()(const T* ls, T* r) const {
    r[0] = T(w) * ls[0];
    return true;
  }
};

// Ego target of one frame (psi row, eta orthonormalised, (cos, sin) normalised) and weights.
struct EgoTarget {
  double psi[kEgoDim];
};
struct EgoWeights {
  double dxy, z, eta, dphi;  // already square-rooted and scaled (fps included for dxy, dphi)
};

// E_reg at frame 0: only z and eta (x, y and heading of frame 0 are free).
struct EgoFirstCost {
  EgoTarget target;
  EgoWeights w;
  template <class T> bool operator()(const T* q, const T* p, T* r) const {
    T qp[4], eta6[6];
    RemoveBase(q, qp);
    Eta6D(qp, eta6);
    r[0] = T(w.z) * (p[2] - T(target.psi[kEgoZ]));
    for (int k = 0; k < 6; ++k) r[1 + k] = T(w.eta) * (eta6[k] - T(target.psi[kEgoEta + k]));
    return true;
  }
};

// E_reg at frame t >= 1, between the global states at t-1 and t:
//   (dx, dy) = R(-phi_{t-1}) (xy_t - xy_{t-1}), z_t, eta_t, (cos, sin)(phi_t - phi_{t-1}).
struct EgoStepCost {
  EgoTarget target;
  EgoWeights w;
  template <class T> bool operator()(const T* q0, const T* p0, const T* q1, const T* p1, T* r) const {
    T qp0[4], qp1[4], c0, s0, c1, s1, eta6[6];
    RemoveBase(q0, qp0);
    RemoveBase(q1, qp1);
    HeadingCosSin(qp0, &c0, &s0);
    HeadingCosSin(qp1, &c1, &s1);
    Eta6D(qp1, eta6);
    const T ddx = p1[0] - p0[0], ddy = p1[1] - p0[1];
    const T dx = c0 * ddx + s0 * ddy, dy = -s0 * ddx + c0 * ddy;
    const T cd = c1 * c0 + s1 * s0, sd = s1 * c0 - c1 * s0;
    r[0] = T(w.dxy) * (dx - T(target.psi[kEgoDxy]));
    r[1] = T(w.dxy) * (dy - T(target.psi[kEgoDxy + 1]));
    r[2] = T(w.z) * (p1[2] - T(target.psi[kEgoZ]));
    for (int k = 0; k < 6; ++k) r[3 + k] = T(w.eta) * (eta6[k] - T(target.psi[kEgoEta + k]));
    r[9] = T(w.dphi) * (cd - T(target.psi[kEgoDphi]));
    r[10] = T(w.dphi) * (sd - T(target.psi[kEgoDphi + 1]));
    return true;
  }
};

// E_reg at frame t >= 1 with a fixed heading path (the authors' dheading mask): the step is
// measured in the frame of the path's heading h_{t-1} plus the person's free yaw offset delta,
//   (dx, dy) = R(-(h_{t-1} + delta)) (xy_t - xy_{t-1}), z_t, eta_t; no dphi residual.
struct EgoStepPathCost {
  EgoTarget target;
  EgoWeights w;
  double heading_prev;
  template <class T> bool operator()(const T* delta, const T* p0, const T* q1, const T* p1, T* r) const {
    using std::cos;
    using std::sin;
    T qp1[4], eta6[6];
    RemoveBase(q1, qp1);
    Eta6D(qp1, eta6);
    const T h = T(heading_prev) + delta[0];
    const T c0 = cos(h), s0 = sin(h);
    const T ddx = p1[0] - p0[0], ddy = p1[1] - p0[1];
    r[0] = T(w.dxy) * (c0 * ddx + s0 * ddy - T(target.psi[kEgoDxy]));
    r[1] = T(w.dxy) * (-s0 * ddx + c0 * ddy - T(target.psi[kEgoDxy + 1]));
    r[2] = T(w.z) * (p1[2] - T(target.psi[kEgoZ]));
    for (int k = 0; k < 6; ++k) r[3 + k] = T(w.eta) * (eta6[k] - T(target.psi[kEgoEta + k]));
    return true;
  }
};

// Root-orientation smoothness: r = w Log(q_t * conj(q_{t-1})).
struct RotSmoothCost {
  double w;
  template <class T> bool operator()(const T* q0, const T* q1, T* r) const {
    RelativeAngleAxis(q1, q0, r);
    for (int k = 0; k < 3; ++k) r[k] *= T(w);
    return true;
  }
};

// E_reg without the egocentric representation (GlobalOptOptions::world_trajectory_reg):
// r = (w_p (p_t - p_pred), w_q Log(q_t * conj(q_pred))), the world root pose against a target.
struct WorldTrajCost {
  double p_pred[3], q_pred[4], w_pos, w_orient;
  template <class T> bool operator()(const T* q, const T* p, T* r) const {
    const T qp[4] = {T(q_pred[0]), T(q_pred[1]), T(q_pred[2]), T(q_pred[3])};
    for (int k = 0; k < 3; ++k) r[k] = T(w_pos) * (p[k] - T(p_pred[k]));
    RelativeAngleAxis(q, qp, r + 3);
    for (int k = 3; k < 6; ++k) r[k] *= T(w_orient);
    return true;
  }
};

// E_cam smoothness: rotation w_r Log(R_t R_{t-1}^T) and centre w_c (C_t - C_{t-1}), C = -R^T t.
struct CamSmoothCost {
  double w_rot, w_centre;
  template <class T> bool operator()(const T* q0, const T* t0, const T* q1, const T* t1, T* r) const {
    RelativeAngleAxis(q1, q0, r);
    for (int k = 0; k < 3; ++k) r[k] *= T(w_rot);
    T cq0[4], cq1[4], c0[3], c1[3];
    Conj(q0, cq0);
    Conj(q1, cq1);
    ceres::UnitQuaternionRotatePoint(cq0, t0, c0);
    ceres::UnitQuaternionRotatePoint(cq1, t1, c1);
    for (int k = 0; k < 3; ++k) r[3 + k] = T(w_centre) * (c0[k] - c1[k]);  // (-c1) - (-c0)
    return true;
  }
};

// E_cam angular acceleration: w (Log(R_2 R_1^T) - Log(R_1 R_0^T)).
struct CamRotAccelCost {
  double w;
  template <class T> bool operator()(const T* q0, const T* q1, const T* q2, T* r) const {
    T a[3], b[3];
    RelativeAngleAxis(q1, q0, a);
    RelativeAngleAxis(q2, q1, b);
    for (int k = 0; k < 3; ++k) r[k] = T(w) * (b[k] - a[k]);
    return true;
  }
};

// E_cam up-vector: |C^y + Y|^2 = 2 (1 + <C^y, Y>), C^y the camera's +y axis in the world.
struct CamUpCost {
  double w;
  template <class T> bool operator()(const T* q, T* r) const {
    T cq[4];
    Conj(q, cq);
    const T ey[3] = {T(0), T(1), T(0)};
    T y_world[3];
    ceres::UnitQuaternionRotatePoint(cq, ey, y_world);
    r[0] = T(w) * y_world[0];
    r[1] = T(w) * y_world[1];
    r[2] = T(w) * (y_world[2] + T(1));
    return true;
  }
};

// ---------------------------------------------------------------------------------------------
// Cameras stored relative to the anchor person (person 0): the variable is cam_from_anchor(t)
// and cam_from_world(t) = cam_from_anchor(t) * anchor_from_world(t). Moving the anchor then
// carries its camera along, so the camera-frame evidence does not resist a change of the
// anchor's world trajectory; the optimum is the same, the valley the solver follows is straight
// (docs/pipeline.md, "Camera parameterisation").

// q_c = q_rel * conj(q_a), t_c = t_rel - R(q_c) p_a.
template <class T> void CamFromAnchor(const T* q_rel, const T* t_rel, const T* q_a, const T* p_a, T* q_c, T* t_c) {
  T cqa[4], rp[3];
  Conj(q_a, cqa);
  ceres::QuaternionProduct(q_rel, cqa, q_c);
  ceres::UnitQuaternionRotatePoint(q_c, p_a, rp);
  for (int k = 0; k < 3; ++k) t_c[k] = t_rel[k] - rp[k];
}

// The anchor's own camera-frame terms see only cam_from_anchor: its pose in the world cancels.
struct AnchorKeypointCost {
  KeypointCost c;
  template <class T> bool operator()(const T* q_rel, const T* t_rel, const T* ls, T* r) const {
    const T qi[4] = {T(1), T(0), T(0), T(0)}, pz[3] = {T(0), T(0), T(0)};
    return c(q_rel, t_rel, qi, pz, ls, r);
  }
};
struct AnchorTrajOrientCost {
  TrajOrientCost c;
  template <class T> bool operator()(const T* q_rel, T* r) const {
    const T qi[4] = {T(1), T(0), T(0), T(0)};
    return c(q_rel, qi, r);
  }
};
struct AnchorTrajTransCost {
  TrajTransCost c;
  template <class T> bool operator()(const T* q_rel, const T* t_rel, const T* ls, T* r) const {
    const T pz[3] = {T(0), T(0), T(0)};
    return c(q_rel, t_rel, pz, ls, r);
  }
};
// Another person's camera-frame terms through the anchor-relative camera.
struct RelKeypointCost {
  KeypointCost c;
  template <class T>
  bool operator()(const T* q_rel, const T* t_rel, const T* q_a, const T* p_a, const T* qr, const T* pr, const T* ls,
                  T* r) const {
    T qc[4], tc[3];
    CamFromAnchor(q_rel, t_rel, q_a, p_a, qc, tc);
    return c(qc, tc, qr, pr, ls, r);
  }
};
struct RelTrajOrientCost {
  TrajOrientCost c;
  template <class T> bool operator()(const T* q_rel, const T* q_a, const T* qr, T* r) const {
    T cqa[4], qc[4];
    Conj(q_a, cqa);
    ceres::QuaternionProduct(q_rel, cqa, qc);
    return c(qc, qr, r);
  }
};
struct RelTrajTransCost {
  TrajTransCost c;
  template <class T>
  bool operator()(const T* q_rel, const T* t_rel, const T* q_a, const T* p_a, const T* pr, const T* ls, T* r) const {
    T qc[4], tc[3];
    CamFromAnchor(q_rel, t_rel, q_a, p_a, qc, tc);
    return c(qc, tc, pr, ls, r);
  }
};

struct RelCamSmoothCost {
  CamSmoothCost c;
  template <class T>
  bool operator()(const T* qr0, const T* tr0, const T* qa0, const T* pa0, const T* qr1, const T* tr1, const T* qa1, const T* pa1,
                  T* r) const {
    T q0[4], t0[3], q1[4], t1[3];
    CamFromAnchor(qr0, tr0, qa0, pa0, q0, t0);
    CamFromAnchor(qr1, tr1, qa1, pa1, q1, t1);
    return c(q0, t0, q1, t1, r);
  }
};
struct RelCamRotAccelCost {
  CamRotAccelCost c;
  template <class T> bool operator()(const T* qr0, const T* qa0, const T* qr1, const T* qa1, const T* qr2, const T* qa2, T* r) const {
    T c0[4], c1[4], c2[4], q0[4], q1[4], q2[4];
    Conj(qa0, c0);
    Conj(qa1, c1);
    Conj(qa2, c2);
    ceres::QuaternionProduct(qr0, c0, q0);
    ceres::QuaternionProduct(qr1, c1, q1);
    ceres::QuaternionProduct(qr2, c2, q2);
    return c(q0, q1, q2, r);
  }
};
struct RelCamUpCost {
  CamUpCost c;
  template <class T> bool operator()(const T* q_rel, const T* q_a, T* r) const {
    T cqa[4], qc[4];
    Conj(q_a, cqa);
    ceres::QuaternionProduct(q_rel, cqa, qc);
    return c(qc, r);
  }
};

// E_pen: hinge max(0, 2 radius - |X_a,j - X_b,k|) for every pair of proxy joints of two people.
constexpr std::array<int, 10> kPenJoints = {0, 3, 6, 9, 12, 15, 4, 5, 16, 17};
constexpr int kNumPen = static_cast<int>(kPenJoints.size());
struct PenetrationCost {
  double oa[kNumPen][3], ob[kNumPen][3], min_dist, w;
  template <class T> bool operator()(const T* qa, const T* pa, const T* qb, const T* pb, T* r) const {
    using std::sqrt;
    T xa[kNumPen][3], xb[kNumPen][3];
    for (int j = 0; j < kNumPen; ++j) {
      const T a[3] = {T(oa[j][0]), T(oa[j][1]), T(oa[j][2])};
      const T b[3] = {T(ob[j][0]), T(ob[j][1]), T(ob[j][2])};
      ceres::UnitQuaternionRotatePoint(qa, a, xa[j]);
      ceres::UnitQuaternionRotatePoint(qb, b, xb[j]);
      for (int k = 0; k < 3; ++k) xa[j][k] += pa[k], xb[j][k] += pb[k];
    }
    for (int j = 0; j < kNumPen; ++j)
      for (int k = 0; k < kNumPen; ++k) {
        T d2 = T(1e-12);
        for (int c = 0; c < 3; ++c) d2 += (xa[j][c] - xb[k][c]) * (xa[j][c] - xb[k][c]);
        const T gap = T(min_dist) - sqrt(d2);
        r[j * kNumPen + k] = gap > T(0) ? T(w) * gap : T(0);
      }
    return true;
  }
};

// Geman-McClure robustifier on a squared residual s: rho(s) = sigma^2 s / (sigma^2 + s).
class GemanMcClureLoss : public ceres::LossFunction {
 public:
  explicit GemanMcClureLoss(double sigma) : s2_(sigma * sigma) {}
  void Evaluate(double s, double rho[3]) const override {
    const double d = s2_ + s;
    rho[0] = s2_ * s / d;
    rho[1] = s2_ * s2_ / (d * d);
    rho[2] = -2.0 * s2_ * s2_ / (d * d * d);
  }

 private:
  double s2_;
};

// Gauge manifold for one orientation: unit quaternions moved only by world x and y rotations
// applied on the left, x (+) d = Exp(d0, d1, 0) * x, so the scene's world-yaw freedom is removed.
class NoWorldYawQuaternionManifold : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return 2; }
  bool Plus(const double* x, const double* delta, double* out) const override {
    const double aa[3] = {delta[0], delta[1], 0.0};
    double dq[4];
    ceres::AngleAxisToQuaternion(aa, dq);
    ceres::QuaternionProduct(dq, x, out);
    return true;
  }
  bool PlusJacobian(const double* x, double* J) const override {
    // d/dv of (1, v/2) * x at v = 0: 0.5 [-x_v^T ; x_w I - [x_v]_x], first two columns.
    const double w = x[0], a = x[1], b = x[2], c = x[3];
    const double full[4][3] = {{-a, -b, -c}, {w, c, -b}, {-c, w, a}, {b, -a, w}};
    for (int r = 0; r < 4; ++r)
      for (int k = 0; k < 2; ++k) J[2 * r + k] = 0.5 * full[r][k];
    return true;
  }
  bool Minus(const double* y, const double* x, double* delta) const override {
    double cx[4], d[4], aa[3];
    Conj(x, cx);
    ceres::QuaternionProduct(y, cx, d);
    ceres::QuaternionToAngleAxis(d, aa);
    delta[0] = aa[0];
    delta[1] = aa[1];
    return true;
  }
  bool MinusJacobian(const double* x, double* J) const override {
    // The columns of PlusJacobian are orthogonal with norm 1/2: its pseudo-inverse is 4 J^T.
    double P[8];
    PlusJacobian(x, P);
    for (int k = 0; k < 2; ++k)
      for (int r = 0; r < 4; ++r) J[4 * k + r] = 4.0 * P[2 * r + k];
    return true;
  }
};

// Joint template and joint shape directions: rest joints = Jt + JS * betas without the mesh.
struct JointShapeBasis {
  JointMat template_joints;
  Eigen::MatrixXd dirs;  // 72 x B, row 3 j + k
};
JointShapeBasis MakeJointShapeBasis(const BodyModel& body) {
  JointShapeBasis b;
  b.template_joints = body.j_regressor * body.v_template;
  const int n = body.num_vertices(), nb = body.num_betas();
  b.dirs = Eigen::MatrixXd::Zero(3 * kNumJoints, nb);
  for (int j = 0; j < kNumJoints; ++j)
    for (int i = 0; i < n; ++i) {
      const double w = body.j_regressor(j, i);
      if (w == 0.0) continue;
      for (int k = 0; k < 3; ++k) b.dirs.row(3 * j + k) += w * body.shapedirs.row(3 * i + k);
    }
  return b;
}
JointMat RestJointsFromBasis(const JointShapeBasis& b, const Eigen::VectorXd& betas) {
  JointMat J = b.template_joints;
  const int nb = std::min<int>(static_cast<int>(betas.size()), static_cast<int>(b.dirs.cols()));
  if (nb > 0) {
    const Eigen::VectorXd d = b.dirs.leftCols(nb) * betas.head(nb);
    for (int j = 0; j < kNumJoints; ++j)
      for (int k = 0; k < 3; ++k) J(j, k) += d(3 * j + k);
  }
  return J;
}
JointMat OffsetsFromRest(const JointMat& rest, const std::array<int, kNumJoints>& parents, const Eigen::VectorXd& pose69) {
  JointMat pose = JointMat::Zero();
  for (int j = 1; j < kNumJoints; ++j) pose.row(j) = pose69.segment<3>(3 * (j - 1)).transpose();
  JointMat X = ForwardKinematics(rest, parents, pose, Eigen::Vector3d::Zero());
  const Eigen::RowVector3d pelvis = X.row(0);
  for (int j = 0; j < kNumJoints; ++j) X.row(j) -= pelvis;
  return X;
}

ceres::LinearSolverType ParseLinearSolver(const std::string& name) {
  if (name == "sparse_normal_cholesky") return ceres::SPARSE_NORMAL_CHOLESKY;
  if (name == "sparse_schur") return ceres::SPARSE_SCHUR;
  if (name == "iterative_schur") return ceres::ITERATIVE_SCHUR;
  if (name == "dense_qr") return ceres::DENSE_QR;
  throw MakeError("Stage IV option linear_solver: unknown '", name,
                  "' (sparse_normal_cholesky, sparse_schur, iterative_schur, dense_qr)");
}

void CheckRows(const Eigen::MatrixXd& m, int rows, int cols, int person, const char* field) {
  if (m.rows() != rows || m.cols() != cols)
    throw MakeError("Stage IV input: people[", person, "].", field, " is ", m.rows(), " x ", m.cols(), ", expected ",
                    rows, " x ", cols);
}

}  // namespace

Eigen::Vector3d RestPelvis(const BodyModel& body, const Eigen::VectorXd& betas) {
  return RestJoints(body, betas).row(0).transpose();
}

JointMat PelvisRelativeJoints(const BodyModel& body, const Eigen::VectorXd& betas, const Eigen::VectorXd& pose_body69) {
  if (pose_body69.size() != 69) throw MakeError("PelvisRelativeJoints: pose_body has ", pose_body69.size(), " numbers, expected 69");
  return OffsetsFromRest(RestJoints(body, betas), body.parents, pose_body69);
}

Eigen::Matrix4d CameraFromPersonPose(const Eigen::Vector3d& root_world, const Eigen::Vector3d& orient_world_aa,
                                     const Eigen::Vector3d& root_cam, const Eigen::Vector3d& orient_cam_aa) {
  const Mat3 R_world_person = rot::AxisAngleToMatrix(orient_world_aa);
  const Mat3 R_cam_person = rot::AxisAngleToMatrix(orient_cam_aa);
  const Mat3 R_cam_world = R_cam_person * R_world_person.transpose();
  Eigen::Matrix4d cam_from_world = Eigen::Matrix4d::Identity();
  cam_from_world.topLeftCorner<3, 3>() = R_cam_world;
  cam_from_world.topRightCorner<3, 1>() = root_cam - R_cam_world * root_world;
  return cam_from_world;
}

std::string FocalScaleBoundsError(double min, double max) {
  if (min >= 0.01 && min <= max && max <= 100) return "";
  return MakeError("focal_scale_min ", min, " and focal_scale_max ", max, " must satisfy 0.01 <= min <= max <= 100").what();
}

GlobalOptResult OptimizeGlobal(const BodyModel& body, const GlobalOptInput& input, const GlobalOptOptions& options) {
  const auto t_start = std::chrono::steady_clock::now();
  const int P = static_cast<int>(input.people.size());
  if (P == 0) throw Error("Stage IV input: no people");
  const int T = static_cast<int>(input.people[0].pose_body.rows());
  if (T < 1) throw Error("Stage IV input: people[0].pose_body has no frames");
  if (static_cast<int>(input.init_cam_from_world.size()) != T)
    throw MakeError("Stage IV input: init_cam_from_world has ", input.init_cam_from_world.size(), " cameras, expected ", T);
  if (input.K.size() != 1 && static_cast<int>(input.K.size()) != T)
    throw MakeError("Stage IV input: K has ", input.K.size(), " matrices, expected 1 or ", T);
  if (!(input.fps > 0)) throw MakeError("Stage IV input: fps is ", input.fps, ", expected > 0");
  for (int i = 0; i < P; ++i) {
    const GlobalOptPerson& p = input.people[i];
    CheckRows(p.pose_body, T, 69, i, "pose_body");
    if (p.betas.size() != 0 && p.betas.rows() != T) CheckRows(p.betas, T, static_cast<int>(p.betas.cols()), i, "betas");
    CheckRows(p.init_root_world, T, 3, i, "init_root_world");
    CheckRows(p.init_orient_world, T, 3, i, "init_orient_world");
    CheckRows(p.ego_pred, T, kEgoDim, i, "ego_pred");
    CheckRows(p.est_root_cam, T, 3, i, "est_root_cam");
    CheckRows(p.est_orient_cam, T, 3, i, "est_orient_cam");
    if (p.keypoints_px.size() != 0) CheckRows(p.keypoints_px, T, 3 * kNumJoints, i, "keypoints_px");
    if (static_cast<int>(p.visible.size()) != T)
      throw MakeError("Stage IV input: people[", i, "].visible has ", p.visible.size(), " frames, expected ", T);
    if (p.travel_heading.size() != 0 && p.travel_heading.size() != T)
      throw MakeError("Stage IV input: people[", i, "].travel_heading has ", p.travel_heading.size(), " frames, expected ", T);
    for (int t = 0; t < p.travel_heading.size(); ++t)
      if (!std::isfinite(p.travel_heading(t)))
        throw MakeError("Stage IV input: people[", i, "].travel_heading[", t, "] is not finite");
  }
  const bool path0 = input.people[0].travel_heading.size() != 0;
  const GlobalOptWeights& W = options.weights;
  const double fs = W.scale_by_fps ? input.fps : 1.0;

  // Variables.
  std::vector<std::vector<double>> q_root(P, std::vector<double>(4 * T)), p_root(P, std::vector<double>(3 * T));
  std::vector<double> q_cam(4 * T), t_cam(3 * T);
  for (int i = 0; i < P; ++i)
    for (int t = 0; t < T; ++t) {
      const Quat q = rot::AxisAngleToQuat<double>(input.people[i].init_orient_world.row(t).transpose());
      for (int k = 0; k < 4; ++k) q_root[i][4 * t + k] = q(k);
      for (int k = 0; k < 3; ++k) p_root[i][3 * t + k] = input.people[i].init_root_world(t, k);
    }
  // With relative cameras, q_cam / t_cam hold cam_from_anchor(t).
  const bool rel = options.optimize_cameras && options.cameras_relative_to_anchor;
  for (int t = 0; t < T; ++t) {
    Eigen::Matrix4d C = input.init_cam_from_world[t];
    C.topLeftCorner<3, 3>() = rot::ProjectToRotation<double>(C.topLeftCorner<3, 3>());
    if (rel) {
      Eigen::Matrix4d world_from_anchor = Eigen::Matrix4d::Identity();
      world_from_anchor.topLeftCorner<3, 3>() = rot::AxisAngleToMatrix<double>(input.people[0].init_orient_world.row(t).transpose());
      world_from_anchor.topRightCorner<3, 1>() = input.people[0].init_root_world.row(t).transpose();
      C = C * world_from_anchor;
    }
    const Quat q = rot::MatrixToQuat<double>(rot::ProjectToRotation<double>(C.topLeftCorner<3, 3>()));
    for (int k = 0; k < 4; ++k) q_cam[4 * t + k] = q(k);
    for (int k = 0; k < 3; ++k) t_cam[3 * t + k] = C(k, 3);
  }

  ceres::Problem::Options popts;
  popts.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  popts.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(popts);
  ceres::QuaternionManifold quat_manifold;
  NoWorldYawQuaternionManifold gauge_quat_manifold;
  ceres::SubsetManifold gauge_pos_manifold(3, {0, 1});
  for (int i = 0; i < P; ++i)
    for (int t = 0; t < T; ++t) {
      const bool gauge = i == 0 && t == 0;
      problem.AddParameterBlock(&q_root[i][4 * t], 4,
                                gauge && !path0 ? static_cast<ceres::Manifold*>(&gauge_quat_manifold) : &quat_manifold);
      problem.AddParameterBlock(&p_root[i][3 * t], 3, gauge ? &gauge_pos_manifold : nullptr);
    }
  // Yaw offsets of the fixed heading paths; person 0's is the gauge.
  std::vector<double> delta(P, 0.0);
  for (int i = 0; i < P; ++i)
    if (input.people[i].travel_heading.size() != 0) {
      problem.AddParameterBlock(&delta[i], 1);
      if (i == 0) problem.SetParameterBlockConstant(&delta[i]);
    }
  for (int t = 0; t < T; ++t) {
    problem.AddParameterBlock(&q_cam[4 * t], 4, &quat_manifold);
    problem.AddParameterBlock(&t_cam[3 * t], 3);
  }
  // The log of the focal-length scale (GlobalOptOptions::optimize_focal; held at 0 otherwise).
  double log_focal = 0.0;
  problem.AddParameterBlock(&log_focal, 1);
  if (options.optimize_focal) {
    const std::string bad = FocalScaleBoundsError(options.focal_scale_min, options.focal_scale_max);
    if (!bad.empty()) throw MakeError("Stage IV: ", bad);
    const double lo = std::log(options.focal_scale_min), hi = std::log(options.focal_scale_max);
    log_focal = std::clamp(0.0, lo, hi);
    if (hi > lo) {
      problem.SetParameterLowerBound(&log_focal, 0, lo);
      problem.SetParameterUpperBound(&log_focal, 0, hi);
    } else {
      problem.SetParameterBlockConstant(&log_focal);  // a known focal scale
    }
    if (W.focal_prior > 0)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<FocalPriorCost, 1, 1>(new FocalPriorCost{std::sqrt(W.focal_prior)}),
                               nullptr, &log_focal);
  } else {
    problem.SetParameterBlockConstant(&log_focal);
  }

  const double NT = static_cast<double>(P) * T;
  const JointShapeBasis basis = MakeJointShapeBasis(body);
  std::vector<std::vector<JointMat>> offsets(P, std::vector<JointMat>(T));
  for (int i = 0; i < P; ++i)
    for (int t = 0; t < T; ++t) {
      const GlobalOptPerson& p = input.people[i];
      const Eigen::VectorXd betas = p.betas.cols() > 0 ? Eigen::VectorXd(p.betas.row(t).transpose()) : Eigen::VectorXd();
      offsets[i][t] = OffsetsFromRest(RestJointsFromBasis(basis, betas), body.parents, p.pose_body.row(t).transpose());
    }

  // E_2D and E_traj.
  auto gm = std::make_unique<GemanMcClureLoss>(W.kp2d_sigma_px);
  ceres::ScaledLoss kp_loss(gm.release(), W.kp2d / (NT * kNumJoints), ceres::TAKE_OWNERSHIP);
  for (int i = 0; i < P; ++i) {
    const GlobalOptPerson& p = input.people[i];
    for (int t = 0; t < T; ++t) {
      if (!p.visible[t]) continue;
      double* qc = &q_cam[4 * t];
      double* tc = &t_cam[3 * t];
      double* qr = &q_root[i][4 * t];
      double* pr = &p_root[i][3 * t];
      double* qa = &q_root[0][4 * t];
      double* pa = &p_root[0][3 * t];
      if (W.kp2d > 0 && p.keypoints_px.size() != 0) {
        const Eigen::Matrix3d& K = input.K.size() == 1 ? input.K[0] : input.K[t];
        for (int j = 0; j < kNumJoints; ++j) {
          const double conf = p.keypoints_px(t, 3 * j + 2);
          if (!(conf >= W.kp2d_min_conf)) continue;
          KeypointCost c;
          for (int k = 0; k < 3; ++k) c.o[k] = offsets[i][t](j, k);
          c.fx = K(0, 0), c.fy = K(1, 1), c.cx = K(0, 2), c.cy = K(1, 2), c.skew = K(0, 1);
          c.u = p.keypoints_px(t, 3 * j), c.v = p.keypoints_px(t, 3 * j + 1);
          if (!rel)
            problem.AddResidualBlock(new ceres::AutoDiffCostFunction<KeypointCost, 2, 4, 3, 4, 3, 1>(new KeypointCost(c)),
                                     &kp_loss, qc, tc, qr, pr, &log_focal);
          else if (i == 0)
            problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AnchorKeypointCost, 2, 4, 3, 1>(new AnchorKeypointCost{c}),
                                     &kp_loss, qc, tc, &log_focal);
          else
            problem.AddResidualBlock(
                new ceres::AutoDiffCostFunction<RelKeypointCost, 2, 4, 3, 4, 3, 4, 3, 1>(new RelKeypointCost{c}), &kp_loss, qc, tc,
                qa, pa, qr, pr, &log_focal);
        }
      }
      if (W.traj_orient > 0) {
        TrajOrientCost c;
        const Quat qe = rot::AxisAngleToQuat<double>(p.est_orient_cam.row(t).transpose());
        for (int k = 0; k < 4; ++k) c.q_est[k] = qe(k);
        c.w = std::sqrt(W.traj_orient / NT);
        if (!rel)
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<TrajOrientCost, 3, 4, 4>(new TrajOrientCost(c)), nullptr, qc, qr);
        else if (i == 0)
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AnchorTrajOrientCost, 3, 4>(new AnchorTrajOrientCost{c}), nullptr,
                                   qc);
        else
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RelTrajOrientCost, 3, 4, 4, 4>(new RelTrajOrientCost{c}), nullptr,
                                   qc, qa, qr);
      }
      if (W.traj_trans > 0) {
        TrajTransCost c;
        for (int k = 0; k < 3; ++k) c.p_est[k] = p.est_root_cam(t, k);
        c.w = std::sqrt(W.traj_trans / NT);
        if (!rel)
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<TrajTransCost, 3, 4, 3, 3, 1>(new TrajTransCost(c)), nullptr,
                                   qc, tc, pr, &log_focal);
        else if (i == 0)
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AnchorTrajTransCost, 3, 4, 3, 1>(new AnchorTrajTransCost{c}),
                                   nullptr, qc, tc, &log_focal);
        else
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RelTrajTransCost, 3, 4, 3, 4, 3, 3, 1>(new RelTrajTransCost{c}),
                                   nullptr, qc, tc, qa, pa, pr, &log_focal);
      }
    }
  }

  // E_reg (and the optional root smoothness), between consecutive states.
  EgoWeights ew;
  ew.dxy = std::sqrt(W.reg_dxy / NT) * fs;
  ew.z = std::sqrt(W.reg_z / NT);
  ew.eta = std::sqrt(W.reg_eta / NT);
  ew.dphi = std::sqrt(W.reg_dphi / NT) * fs;
  const bool use_reg = !options.world_trajectory_reg && (W.reg_dxy > 0 || W.reg_z > 0 || W.reg_eta > 0 || W.reg_dphi > 0);
  EgoWeights ew_seen = ew;  // steps between two visible frames
  ew_seen.dxy *= std::sqrt(W.reg_dxy_visible_scale);
  for (int i = 0; i < P && options.world_trajectory_reg && (W.reg_world_pos > 0 || W.reg_world_orient > 0); ++i) {
    for (int t = 0; t < T; ++t) {
      WorldTrajCost c;
      const Quat q = rot::AxisAngleToQuat<double>(input.people[i].init_orient_world.row(t).transpose());
      for (int k = 0; k < 3; ++k) c.p_pred[k] = input.people[i].init_root_world(t, k);
      for (int k = 0; k < 4; ++k) c.q_pred[k] = q(k);
      c.w_pos = std::sqrt(W.reg_world_pos / NT);
      c.w_orient = std::sqrt(W.reg_world_orient / NT);
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<WorldTrajCost, 6, 4, 3>(new WorldTrajCost(c)), nullptr,
                               &q_root[i][4 * t], &p_root[i][3 * t]);
    }
  }
  for (int i = 0; i < P; ++i) {
    const Eigen::MatrixXd& ego = input.people[i].ego_pred;
    const std::vector<bool>& seen = input.people[i].visible;
    for (int t = 0; t < T && use_reg; ++t) {
      const EgoWeights& ew_t = t > 0 && static_cast<int>(seen.size()) == T && seen[t - 1] && seen[t] ? ew_seen : ew;
      EgoTarget target;
      for (int k = 0; k < kEgoDim; ++k) target.psi[k] = ego(t, k);
      // Clean targets: eta orthonormalised, (cos, sin) of unit length.
      const Vec6 e6 = ego.row(t).segment<6>(kEgoEta).transpose();
      const Vec6 e6n = rot::MatrixTo6D<double>(rot::SixDToMatrix<double>(e6));
      for (int k = 0; k < 6; ++k) target.psi[kEgoEta + k] = e6n(k);
      const double n = std::hypot(ego(t, kEgoDphi), ego(t, kEgoDphi + 1));
      if (n > 1e-12) target.psi[kEgoDphi] /= n, target.psi[kEgoDphi + 1] /= n;
      if (t == 0) {
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<EgoFirstCost, 7, 4, 3>(new EgoFirstCost{target, ew}), nullptr,
                                 &q_root[i][0], &p_root[i][0]);
      } else if (input.people[i].travel_heading.size() != 0) {
        EgoStepPathCost c{target, ew_t, input.people[i].travel_heading(t - 1)};
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<EgoStepPathCost, 9, 1, 3, 4, 3>(new EgoStepPathCost(c)), nullptr,
                                 &delta[i], &p_root[i][3 * (t - 1)], &q_root[i][4 * t], &p_root[i][3 * t]);
      } else {
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<EgoStepCost, 11, 4, 3, 4, 3>(new EgoStepCost{target, ew_t}),
                                 nullptr, &q_root[i][4 * (t - 1)], &p_root[i][3 * (t - 1)], &q_root[i][4 * t],
                                 &p_root[i][3 * t]);
      }
    }
    if ((W.root_smooth > 0 || W.root_smooth_visible > 0) && T > 1) {
      // Across occluded frames root_smooth; between two visible frames root_smooth_visible
      // (E_traj holds the orientation there relative to the camera, not in the world).
      const double w_occ = std::sqrt(W.root_smooth / (P * (T - 1.0))) * fs;
      const double w_vis = std::sqrt(W.root_smooth_visible / (P * (T - 1.0))) * fs;
      const std::vector<bool>& vis = input.people[i].visible;
      for (int t = 1; t < T; ++t) {
        const double w = vis[t - 1] && vis[t] ? w_vis : w_occ;
        if (w > 0)
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RotSmoothCost, 3, 4, 4>(new RotSmoothCost{w}), nullptr,
                                   &q_root[i][4 * (t - 1)], &q_root[i][4 * t]);
      }
    }
  }

  // E_cam.
  if (options.optimize_cameras) {
    if ((W.cam_rot_smooth > 0 || W.cam_centre_smooth > 0) && T > 1) {
      const CamSmoothCost c_seen{std::sqrt(W.cam_rot_smooth / (T - 1.0)) * fs, std::sqrt(W.cam_centre_smooth / (T - 1.0)) * fs};
      const CamSmoothCost c_unseen{c_seen.w_rot * std::sqrt(W.cam_rot_smooth_unseen_scale), c_seen.w_centre};
      for (int t = 1; t < T; ++t) {
        // A step is seen when some person is visible on both of its frames.
        bool seen = false;
        for (int i = 0; i < P && !seen; ++i) {
          const std::vector<bool>& v = input.people[i].visible;
          seen = static_cast<int>(v.size()) == T && v[t - 1] && v[t];
        }
        const CamSmoothCost& c = seen ? c_seen : c_unseen;
        if (rel)
          problem.AddResidualBlock(
              new ceres::AutoDiffCostFunction<RelCamSmoothCost, 6, 4, 3, 4, 3, 4, 3, 4, 3>(new RelCamSmoothCost{c}), nullptr,
              &q_cam[4 * (t - 1)], &t_cam[3 * (t - 1)], &q_root[0][4 * (t - 1)], &p_root[0][3 * (t - 1)], &q_cam[4 * t],
              &t_cam[3 * t], &q_root[0][4 * t], &p_root[0][3 * t]);
        else
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<CamSmoothCost, 6, 4, 3, 4, 3>(new CamSmoothCost(c)), nullptr,
                                   &q_cam[4 * (t - 1)], &t_cam[3 * (t - 1)], &q_cam[4 * t], &t_cam[3 * t]);
      }
    }
    if (W.cam_rot_accel > 0 && T > 2) {
      const CamRotAccelCost c{std::sqrt(W.cam_rot_accel / (T - 2.0)) * fs * fs};
      for (int t = 1; t + 1 < T; ++t) {
        if (rel)
          problem.AddResidualBlock(
              new ceres::AutoDiffCostFunction<RelCamRotAccelCost, 3, 4, 4, 4, 4, 4, 4>(new RelCamRotAccelCost{c}), nullptr,
              &q_cam[4 * (t - 1)], &q_root[0][4 * (t - 1)], &q_cam[4 * t], &q_root[0][4 * t], &q_cam[4 * (t + 1)],
              &q_root[0][4 * (t + 1)]);
        else
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<CamRotAccelCost, 3, 4, 4, 4>(new CamRotAccelCost(c)), nullptr,
                                   &q_cam[4 * (t - 1)], &q_cam[4 * t], &q_cam[4 * (t + 1)]);
      }
    }
    if (W.cam_up > 0) {
      const double w = std::sqrt(W.cam_up / (2.0 * T));
      for (int t = 0; t < T; ++t) {
        if (rel)
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RelCamUpCost, 3, 4, 4>(new RelCamUpCost{CamUpCost{w}}), nullptr,
                                   &q_cam[4 * t], &q_root[0][4 * t]);
        else
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<CamUpCost, 3, 4>(new CamUpCost{w}), nullptr, &q_cam[4 * t]);
      }
    }
  } else {
    for (int t = 0; t < T; ++t) {
      problem.SetParameterBlockConstant(&q_cam[4 * t]);
      problem.SetParameterBlockConstant(&t_cam[3 * t]);
    }
  }

  // E_pen.
  if (W.pen > 0 && P > 1) {
    const double w = std::sqrt(W.pen / (T * P * (P - 1) / 2.0));
    for (int a = 0; a < P; ++a)
      for (int b = a + 1; b < P; ++b)
        for (int t = 0; t < T; ++t) {
          auto* c = new PenetrationCost;
          for (int j = 0; j < kNumPen; ++j)
            for (int k = 0; k < 3; ++k) {
              c->oa[j][k] = offsets[a][t](kPenJoints[j], k);
              c->ob[j][k] = offsets[b][t](kPenJoints[j], k);
            }
          c->min_dist = 2 * W.pen_radius_m;
          c->w = w;
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PenetrationCost, kNumPen * kNumPen, 4, 3, 4, 3>(c), nullptr,
                                   &q_root[a][4 * t], &p_root[a][3 * t], &q_root[b][4 * t], &p_root[b][3 * t]);
        }
  }

  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ParseLinearSolver(options.linear_solver);
  so.max_num_iterations = options.max_iterations;
  so.num_threads = std::max(1, options.num_threads);
  so.minimizer_progress_to_stdout = options.verbose;
  so.logging_type = options.verbose ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  so.function_tolerance = 1e-10;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-10;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (summary.termination_type == ceres::FAILURE)
    throw MakeError("Stage IV: Ceres failed: ", summary.message);

  GlobalOptResult out;
  out.root_world.resize(P);
  out.orient_world.resize(P);
  for (int i = 0; i < P; ++i) {
    out.root_world[i].resize(T, 3);
    out.orient_world[i].resize(T, 3);
    for (int t = 0; t < T; ++t) {
      const Quat q(q_root[i][4 * t], q_root[i][4 * t + 1], q_root[i][4 * t + 2], q_root[i][4 * t + 3]);
      out.orient_world[i].row(t) = rot::QuatToAxisAngle<double>(q).transpose();
      for (int k = 0; k < 3; ++k) out.root_world[i](t, k) = p_root[i][3 * t + k];
    }
  }
  out.cam_from_world.resize(T);
  for (int t = 0; t < T; ++t) {
    double qc[4], tc[3];
    if (rel) {
      CamFromAnchor(&q_cam[4 * t], &t_cam[3 * t], &q_root[0][4 * t], &p_root[0][3 * t], qc, tc);
    } else {
      for (int k = 0; k < 4; ++k) qc[k] = q_cam[4 * t + k];
      for (int k = 0; k < 3; ++k) tc[k] = t_cam[3 * t + k];
    }
    const Quat q(qc[0], qc[1], qc[2], qc[3]);
    Eigen::Matrix4d C = Eigen::Matrix4d::Identity();
    C.topLeftCorner<3, 3>() = rot::QuatToMatrix<double>(rot::QuatNormalize<double>(q));
    for (int k = 0; k < 3; ++k) C(k, 3) = tc[k];
    out.cam_from_world[t] = C;
  }
  // E_reg's step residual on visible steps, unweighted (m/s), at the optimum.
  {
    double sum = 0;
    int n = 0;
    EgoWeights unit{fs, 0, 0, 0};
    for (int i = 0; i < P && !options.world_trajectory_reg; ++i) {
      const GlobalOptPerson& p = input.people[i];
      for (int t = 1; t < T; ++t) {
        if (!(p.visible[t - 1] && p.visible[t])) continue;
        EgoTarget target;
        for (int k = 0; k < kEgoDim; ++k) target.psi[k] = p.ego_pred(t, k);
        double r[11];
        if (p.travel_heading.size() != 0)
          EgoStepPathCost{target, unit, p.travel_heading(t - 1)}(&delta[i], &p_root[i][3 * (t - 1)], &q_root[i][4 * t], &p_root[i][3 * t], r);
        else
          EgoStepCost{target, unit}(&q_root[i][4 * (t - 1)], &p_root[i][3 * (t - 1)], &q_root[i][4 * t], &p_root[i][3 * t], r);
        sum += r[0] * r[0] + r[1] * r[1];
        ++n;
      }
    }
    out.visible_step_rms = n > 0 ? std::sqrt(sum / n) : 0.0;
  }
  out.focal_scale = std::exp(log_focal);
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.iterations = static_cast<int>(summary.iterations.size());
  out.report = summary.BriefReport();
  out.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return out;
}

}  // namespace glamr

// GLAMR's egocentric trajectory (paper section 3.2, ../shared/notes/glamr-reference.md Stage III):
// a root trajectory (world pelvis positions tau_t, world root orientations gamma_t) written as
// per-frame changes in the person's heading frame, 11 numbers a frame:
//
//   psi_t = [dx, dy | z | eta (6D, 6 numbers) | cos dphi, sin dphi]
//
//   q'_t     = q_t * conj(b)            remove the base orientation b = (0.5, 0.5, 0.5, 0.5)
//   phi_t    = 2 atan2(q'_z, q'_w)      heading: twist of q'_t about world z (0 = facing +x)
//   q_phi_t  = normalize(q'_w, 0, 0, q'_z)
//   (dx, dy) = R(-phi_{t-1}) (xy_t - xy_{t-1})   step in the previous frame's heading frame
//   z        = absolute root height tau_t^z
//   eta      = q_phi_t^-1 * q'_t        tilt left after removing heading, as 6D (first two
//                                       columns of its rotation matrix, c0 then c1)
//   dphi     = phi_t - phi_{t-1}, stored as (cos, sin) so that wrapping never matters
//
// Frame 0 is the exception: its (dx, dy) slots hold the absolute xy and its (cos, sin) slots
// the absolute heading phi_0. Everything after frame 0 is invariant to moving the whole
// trajectory in xy or turning it about world z; only frame 0 changes.
//
// EgoToGlobal inverts it by accumulation: phi_t = phi_{t-1} + atan2(sin, cos),
// xy_t = xy_{t-1} + R(phi_{t-1}) (dx, dy), q_t = q_phi_t * eta_t * b. Headings accumulate
// without wrapping, so a trajectory that turns through +-pi has no jumps.
//
// Layout: an ego trajectory is a T x 11 matrix (one row per frame, columns as above; the
// kEgo* constants name them). The root orientation is the clip's (axis-angle, T x 3, SMPL
// canonical frame to the z-up world, base orientation included), the translation the world
// pelvis position (T x 3).
//
// For Stage IV (Ceres residuals) the accumulation is also available as a header template,
// EgoToGlobalT, written only with +, -, *, /, sqrt, sin, cos and atan2 so that it works with
// ceres::Jet; it returns rotation matrices instead of axis-angle.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "src/core/rotation.h"

namespace glamr {

constexpr int kEgoDim = 11;
constexpr int kEgoDxy = 0;   // dx, dy (frame 0: absolute x, y)
constexpr int kEgoZ = 2;     // absolute root height
constexpr int kEgoEta = 3;   // 6 numbers: eta's rotation matrix columns c0, c1
constexpr int kEgoDphi = 9;  // cos dphi, sin dphi (frame 0: cos phi_0, sin phi_0)

// GLAMR's base orientation b (w, x, y, z) = (0.5, 0.5, 0.5, 0.5): 120 degrees about (1, 1, 1),
// maps the model's y-up canonical frame (facing +z) to the z-up world (facing +x).
Quat BaseOrientation();

// Heading phi in (-pi, pi] of a world root orientation q (base orientation included).
double RootHeading(const Quat& q_world);

// The global trajectory of a clip as an ego trajectory (T x 11). trans and root_orient are
// T x 3 with the same T >= 1; throws glamr::Error naming the mismatch otherwise.
Eigen::MatrixXd GlobalToEgo(const Eigen::MatrixXd& trans, const Eigen::MatrixXd& root_orient);

// The global trajectory of an ego trajectory (T x 11): world pelvis positions and root
// orientations (axis-angle, base orientation included), both T x 3. `heading`, when given,
// receives the accumulated (unwrapped) heading phi_t of every frame. Throws glamr::Error when
// ego does not have 11 columns. A degenerate 6D (zero first column) or (cos, sin) = (0, 0)
// gives an arbitrary but finite rotation.
void EgoToGlobal(const Eigen::MatrixXd& ego, Eigen::MatrixXd* trans, Eigen::MatrixXd* root_orient,
                 Eigen::VectorXd* heading = nullptr);

// Same as GlobalToEgo and EgoToGlobal with quaternion orientations (T x 4, w x y z).
Eigen::MatrixXd GlobalToEgoQuat(const Eigen::MatrixXd& trans, const Eigen::MatrixXd& root_quat);

// Replaces frame 0's absolute slots with a chosen start: xy and heading phi_0 (radians).
// Prediction uses it to start a predicted trajectory anywhere.
void SetEgoStart(Eigen::MatrixXd* ego, double x, double y, double heading);

// ---------------------------------------------------------------------------------------------
// Templated accumulation for automatic differentiation.
//
// ego: num_frames x 11 numbers, row-major (frame t at ego + 11 t). Writes, per frame t,
// trans (3 numbers at trans + 3 t) and the world root rotation matrix (9 numbers, row-major,
// at rot + 9 t): R_t = R_z(phi_t) * R(eta_t) * B. heading (may be null) receives phi_t.
template <class T> void EgoToGlobalT(const T* ego, int num_frames, T* trans, T* rot, T* heading = nullptr) {
  using std::atan2;
  using std::cos;
  using std::sin;
  using std::sqrt;
  // B = rotation matrix of the base orientation: maps x->y, y->z, z->x (a cyclic permutation).
  const double kB[9] = {0, 0, 1, 1, 0, 0, 0, 1, 0};
  T phi = T(0), x = T(0), y = T(0);
  for (int t = 0; t < num_frames; ++t) {
    const T* p = ego + kEgoDim * t;
    const T dphi = atan2(p[kEgoDphi + 1], p[kEgoDphi]);
    if (t == 0) {
      x = p[kEgoDxy];
      y = p[kEgoDxy + 1];
      phi = dphi;
    } else {
      const T c = cos(phi), s = sin(phi);  // R(phi_{t-1})
      x += c * p[kEgoDxy] - s * p[kEgoDxy + 1];
      y += s * p[kEgoDxy] + c * p[kEgoDxy + 1];
      phi += dphi;
    }
    trans[3 * t + 0] = x;
    trans[3 * t + 1] = y;
    trans[3 * t + 2] = p[kEgoZ];
    if (heading) heading[t] = phi;
    // eta from 6D by Gram-Schmidt: c0 = a/|a|, c1 = (b - (c0.b) c0)/|..|, c2 = c0 x c1.
    const T* a = p + kEgoEta;
    const T* b = p + kEgoEta + 3;
    const T na = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2] + T(1e-24));
    T c0[3] = {a[0] / na, a[1] / na, a[2] / na};
    const T d = c0[0] * b[0] + c0[1] * b[1] + c0[2] * b[2];
    T c1[3] = {b[0] - d * c0[0], b[1] - d * c0[1], b[2] - d * c0[2]};
    const T n1 = sqrt(c1[0] * c1[0] + c1[1] * c1[1] + c1[2] * c1[2] + T(1e-24));
    for (T& v : c1) v /= n1;
    const T c2[3] = {c0[1] * c1[2] - c0[2] * c1[1], c0[2] * c1[0] - c0[0] * c1[2], c0[0] * c1[1] - c0[1] * c1[0]};
    T eta[9];  // row-major, columns c0, c1, c2
    for (int r = 0; r < 3; ++r) {
      eta[3 * r + 0] = c0[r];
      eta[3 * r + 1] = c1[r];
      eta[3 * r + 2] = c2[r];
    }
    // H = R_z(phi) * eta, then R = H * B.
    const T c = cos(phi), s = sin(phi);
    T h[9];
    for (int col = 0; col < 3; ++col) {
      h[0 + col] = c * eta[0 + col] - s * eta[3 + col];
      h[3 + col] = s * eta[0 + col] + c * eta[3 + col];
      h[6 + col] = eta[6 + col];
    }
    T* R = rot + 9 * t;
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 3; ++col)
        R[3 * r + col] = h[3 * r + 0] * kB[0 + col] + h[3 * r + 1] * kB[3 + col] + h[3 * r + 2] * kB[6 + col];
  }
}

}  // namespace glamr

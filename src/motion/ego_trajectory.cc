#include "src/motion/ego_trajectory.h"

#include <Eigen/Dense>
#include <vector>

#include "src/core/error.h"

namespace glamr {
namespace {

// q' = q * conj(b): the root orientation without the base orientation.
Quat WithoutBase(const Quat& q_world) { return rot::QuatMul(rot::QuatNormalize(q_world), rot::QuatConj(BaseOrientation())); }

void CheckRows(const Eigen::MatrixXd& trans, const Eigen::MatrixXd& orient, int orient_cols, const char* what) {
  if (trans.cols() != 3) throw MakeError(what, ": trans must be T x 3, got ", trans.rows(), " x ", trans.cols());
  if (orient.cols() != orient_cols)
    throw MakeError(what, ": root orientation must be T x ", orient_cols, ", got ", orient.rows(), " x ", orient.cols());
  if (trans.rows() != orient.rows())
    throw MakeError(what, ": trans has ", trans.rows(), " frames but the root orientation has ", orient.rows());
}

}  // namespace

Quat BaseOrientation() { return Quat(0.5, 0.5, 0.5, 0.5); }

double RootHeading(const Quat& q_world) { return rot::HeadingAngle(WithoutBase(q_world)); }

Eigen::MatrixXd GlobalToEgoQuat(const Eigen::MatrixXd& trans, const Eigen::MatrixXd& root_quat) {
  CheckRows(trans, root_quat, 4, "GlobalToEgo");
  const Eigen::Index n = trans.rows();
  Eigen::MatrixXd ego(n, kEgoDim);
  double prev_phi = 0;
  for (Eigen::Index t = 0; t < n; ++t) {
    const Quat qp = WithoutBase(root_quat.row(t).transpose());
    const double phi = rot::HeadingAngle(qp);
    const Quat q_phi = rot::HeadingQuat(qp);
    const Quat eta = rot::QuatMul(rot::QuatConj(q_phi), qp);
    if (t == 0) {
      ego(t, kEgoDxy) = trans(t, 0);
      ego(t, kEgoDxy + 1) = trans(t, 1);
      ego(t, kEgoDphi) = std::cos(phi);
      ego(t, kEgoDphi + 1) = std::sin(phi);
    } else {
      const double dx_w = trans(t, 0) - trans(t - 1, 0), dy_w = trans(t, 1) - trans(t - 1, 1);
      const double c = std::cos(prev_phi), s = std::sin(prev_phi);  // R(-phi_{t-1})
      ego(t, kEgoDxy) = c * dx_w + s * dy_w;
      ego(t, kEgoDxy + 1) = -s * dx_w + c * dy_w;
      const double dphi = phi - prev_phi;
      ego(t, kEgoDphi) = std::cos(dphi);
      ego(t, kEgoDphi + 1) = std::sin(dphi);
    }
    ego(t, kEgoZ) = trans(t, 2);
    ego.row(t).segment<6>(kEgoEta) = rot::MatrixTo6D(rot::QuatToMatrix(eta)).transpose();
    prev_phi = phi;
  }
  return ego;
}

Eigen::MatrixXd GlobalToEgo(const Eigen::MatrixXd& trans, const Eigen::MatrixXd& root_orient) {
  CheckRows(trans, root_orient, 3, "GlobalToEgo");
  Eigen::MatrixXd quats(root_orient.rows(), 4);
  for (Eigen::Index t = 0; t < root_orient.rows(); ++t)
    quats.row(t) = rot::AxisAngleToQuat<double>(root_orient.row(t).transpose()).transpose();
  return GlobalToEgoQuat(trans, quats);
}

void EgoToGlobal(const Eigen::MatrixXd& ego, Eigen::MatrixXd* trans, Eigen::MatrixXd* root_orient, Eigen::VectorXd* heading) {
  if (ego.cols() != kEgoDim) throw MakeError("EgoToGlobal: ego trajectory must be T x ", kEgoDim, ", got ", ego.rows(), " x ", ego.cols());
  const int n = static_cast<int>(ego.rows());
  // Row-major copies for the templated kernel.
  const Eigen::Matrix<double, Eigen::Dynamic, kEgoDim, Eigen::RowMajor> ego_rm = ego;
  std::vector<double> tr(3 * n), rm(9 * n), ph(n);
  EgoToGlobalT<double>(ego_rm.data(), n, tr.data(), rm.data(), ph.data());
  trans->resize(n, 3);
  root_orient->resize(n, 3);
  if (heading) heading->resize(n);
  for (int t = 0; t < n; ++t) {
    trans->row(t) << tr[3 * t], tr[3 * t + 1], tr[3 * t + 2];
    const Mat3 R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(rm.data() + 9 * t);
    root_orient->row(t) = rot::MatrixToAxisAngle(R).transpose();
    if (heading) (*heading)[t] = ph[t];
  }
}

void SetEgoStart(Eigen::MatrixXd* ego, double x, double y, double heading) {
  if (ego->rows() < 1 || ego->cols() != kEgoDim) throw MakeError("SetEgoStart: ego trajectory must be T x ", kEgoDim, " with T >= 1");
  (*ego)(0, kEgoDxy) = x;
  (*ego)(0, kEgoDxy + 1) = y;
  (*ego)(0, kEgoDphi) = std::cos(heading);
  (*ego)(0, kEgoDphi + 1) = std::sin(heading);
}

}  // namespace glamr

#include "eval/kinetic.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <complex>
#include <limits>

#include "src/core/error.h"

namespace glamr::eval {
namespace {

using Complex = std::complex<double>;

// Principal square root of a general square matrix through its complex Schur form
// A = U T U^*: the upper-triangular root R of T is filled column by column from
// R_jj = sqrt(T_jj) and R_ij (R_ii + R_jj) = T_ij - sum_{i<k<j} R_ik R_kj. A singular A with a
// repeated zero eigenvalue gives 0/0 here, which the caller detects as a non-finite result.
Eigen::MatrixXcd MatrixSqrt(const Eigen::MatrixXd& a) {
  Eigen::ComplexSchur<Eigen::MatrixXcd> schur(a.cast<Complex>());
  const Eigen::MatrixXcd& t = schur.matrixT();
  const Eigen::Index n = t.rows();
  Eigen::MatrixXcd r = Eigen::MatrixXcd::Zero(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    r(j, j) = std::sqrt(t(j, j));
    for (Eigen::Index i = j - 1; i >= 0; --i) {
      Complex s = t(i, j);
      for (Eigen::Index k = i + 1; k < j; ++k) s -= r(i, k) * r(k, j);
      r(i, j) = s / (r(i, i) + r(j, j));
    }
  }
  return schur.matrixU() * r * schur.matrixU().adjoint();
}

bool AllFinite(const Eigen::MatrixXcd& m) { return m.real().allFinite() && m.imag().allFinite(); }

}  // namespace

Eigen::VectorXd KineticFeatures(const std::vector<Eigen::MatrixX3d>& joints, const KineticOptions& options) {
  const int frames = static_cast<int>(joints.size());
  if (frames < 3) throw MakeError("KineticFeatures: field joints has ", frames, " frames, at least 3 are needed");
  if (!(options.fps > 0.0)) throw MakeError("KineticFeatures: options fps must be positive, got ", options.fps);
  if (options.up_axis < 0 || options.up_axis > 2) {
    throw MakeError("KineticFeatures: options up_axis must be 0, 1 or 2, got ", options.up_axis);
  }
  if (options.sliding_window < 0) {
    throw MakeError("KineticFeatures: options sliding_window must be >= 0, got ", options.sliding_window);
  }
  const Eigen::Index num_joints = joints[0].rows();
  if (num_joints == 0) throw MakeError("KineticFeatures: frame 0 of field joints has no joints");
  for (int t = 0; t < frames; ++t) {
    if (joints[t].rows() != num_joints) {
      throw MakeError("KineticFeatures: frame ", t, " of field joints has ", joints[t].rows(), " joints, frame 0 has ",
                      num_joints);
    }
  }
  if (options.root_relative && (options.root_joint < 0 || options.root_joint >= num_joints)) {
    throw MakeError("KineticFeatures: options root_joint ", options.root_joint, " outside ", num_joints, " joints");
  }

  std::vector<Eigen::MatrixX3d> p = joints;
  if (options.root_relative) {
    for (auto& frame : p) {
      const Eigen::RowVector3d root = frame.row(options.root_joint);
      frame.rowwise() -= root;
    }
  }
  const double dt = 1.0 / options.fps;
  const int up = options.up_axis;
  const int h0 = up == 0 ? 1 : 0;
  const int h1 = up == 2 ? 1 : 2;
  const int w = options.sliding_window;

  Eigen::VectorXd features(3 * num_joints);
  for (Eigen::Index j = 0; j < num_joints; ++j) {
    double sum_h2 = 0.0, sum_v2 = 0.0, sum_acc = 0.0;
    for (int i = 1; i < frames; ++i) {
      // Windowed mean displacement around frame i.
      Eigen::RowVector3d disp = Eigen::RowVector3d::Zero();
      int count = 0;
      for (int k = i - w; k <= i + w; ++k) {
        if (k - 1 < 0 || k >= frames) continue;
        disp += p[k].row(j) - p[k - 1].row(j);
        ++count;
      }
      const Eigen::RowVector3d vel = disp / (count * dt);
      sum_h2 += vel[h0] * vel[h0] + vel[h1] * vel[h1];
      sum_v2 += vel[up] * vel[up];

      // Windowed mean acceleration around frame i.
      Eigen::RowVector3d acc = Eigen::RowVector3d::Zero();
      int acc_count = 0;
      for (int k = i - w; k <= i + w; ++k) {
        if (k - 1 < 0 || k + 1 >= frames) continue;
        const Eigen::RowVector3d v_next = (p[k + 1].row(j) - p[k].row(j)) / dt;
        const Eigen::RowVector3d v_prev = options.fairmotion_precedence_slip
                                              ? Eigen::RowVector3d(p[k].row(j) - p[k - 1].row(j) / dt)
                                              : Eigen::RowVector3d((p[k].row(j) - p[k - 1].row(j)) / dt);
        acc += (v_next - v_prev) / dt;
        ++acc_count;
      }
      if (acc_count > 0) sum_acc += (acc / acc_count).norm();
    }
    const double n = static_cast<double>(frames - 1);
    features[3 * j + 0] = sum_h2 / n;
    features[3 * j + 1] = sum_v2 / n;
    features[3 * j + 2] = sum_acc / n;
  }
  return features;
}

double FrechetDistance(const Eigen::VectorXd& mu1, const Eigen::MatrixXd& sigma1, const Eigen::VectorXd& mu2,
                       const Eigen::MatrixXd& sigma2) {
  const Eigen::Index d = mu1.size();
  if (mu2.size() != d || sigma1.rows() != d || sigma1.cols() != d || sigma2.rows() != d || sigma2.cols() != d) {
    throw MakeError("FrechetDistance: mu1 has ", d, " entries, mu2 ", mu2.size(), ", sigma1 is ", sigma1.rows(), " x ",
                    sigma1.cols(), ", sigma2 ", sigma2.rows(), " x ", sigma2.cols());
  }
  Eigen::MatrixXcd covmean = MatrixSqrt(sigma1 * sigma2);
  if (!AllFinite(covmean)) {
    const Eigen::MatrixXd offset = 1e-5 * Eigen::MatrixXd::Identity(d, d);
    covmean = MatrixSqrt((sigma1 + offset) * (sigma2 + offset));
    if (!AllFinite(covmean)) return std::numeric_limits<double>::quiet_NaN();
  }
  const double tr_covmean = covmean.trace().real();
  return (mu1 - mu2).squaredNorm() + sigma1.trace() + sigma2.trace() - 2.0 * tr_covmean;
}

Eigen::MatrixXd StackFeatures(const std::vector<Eigen::VectorXd>& features) {
  if (features.empty()) throw MakeError("StackFeatures: no feature vectors given");
  Eigen::MatrixXd out(features.size(), features[0].size());
  for (size_t i = 0; i < features.size(); ++i) {
    if (features[i].size() != features[0].size()) {
      throw MakeError("StackFeatures: feature vector ", i, " has ", features[i].size(), " entries, vector 0 has ",
                      features[0].size());
    }
    out.row(i) = features[i].transpose();
  }
  return out;
}

}  // namespace glamr::eval

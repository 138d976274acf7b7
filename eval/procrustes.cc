#include "eval/procrustes.h"

#include <Eigen/Dense>

#include "src/core/error.h"

namespace glamr::eval {

Eigen::MatrixX3d Similarity::Apply(const Eigen::MatrixX3d& points) const {
  Eigen::MatrixX3d out = (scale * points) * rotation.transpose();
  out.rowwise() += translation.transpose();
  return out;
}

Similarity FitSimilarity(const Eigen::MatrixX3d& src, const Eigen::MatrixX3d& tgt, bool with_scale) {
  if (src.rows() != tgt.rows()) {
    throw MakeError("FitSimilarity: src has ", src.rows(), " points but tgt has ", tgt.rows());
  }
  if (src.rows() == 0) throw MakeError("FitSimilarity: no points to align (src is empty)");
  if (!src.allFinite() || !tgt.allFinite()) throw MakeError("FitSimilarity: src or tgt holds a non-finite value");

  const double n = static_cast<double>(src.rows());
  const Eigen::RowVector3d mean_src = src.colwise().mean();
  const Eigen::RowVector3d mean_tgt = tgt.colwise().mean();
  const Eigen::MatrixX3d src_c = src.rowwise() - mean_src;
  const Eigen::MatrixX3d tgt_c = tgt.rowwise() - mean_tgt;
  const double var_src = src_c.squaredNorm() / n;

  Similarity out;
  if (var_src <= 1e-24) {
    // No spread: any rotation fits equally well; keep the identity and align the centroids.
    out.translation = (mean_tgt - mean_src).transpose();
    return out;
  }
  // Cross-covariance tgt x src; its SVD gives the optimal rotation (reflection excluded).
  const Mat3 cov = tgt_c.transpose() * src_c / n;
  Eigen::JacobiSVD<Mat3> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Vec3 d = Vec3::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) d[2] = -1.0;
  out.rotation = svd.matrixU() * d.asDiagonal() * svd.matrixV().transpose();
  out.scale = with_scale ? svd.singularValues().dot(d) / var_src : 1.0;
  out.translation = mean_tgt.transpose() - out.scale * out.rotation * mean_src.transpose();
  return out;
}

Eigen::MatrixX3d StackFrames(const std::vector<Eigen::MatrixX3d>& frames, int begin, int end) {
  if (begin < 0 || end > static_cast<int>(frames.size()) || begin > end) {
    throw MakeError("StackFrames: frame range [", begin, ", ", end, ") outside a sequence of ", frames.size(),
                    " frames");
  }
  Eigen::Index rows = 0;
  for (int t = begin; t < end; ++t) rows += frames[t].rows();
  Eigen::MatrixX3d out(rows, 3);
  Eigen::Index r = 0;
  for (int t = begin; t < end; ++t) {
    out.middleRows(r, frames[t].rows()) = frames[t];
    r += frames[t].rows();
  }
  return out;
}

}  // namespace glamr::eval

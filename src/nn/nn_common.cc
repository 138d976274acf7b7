#include "src/nn/nn_common.h"

#include <cmath>

#include "src/core/error.h"
#include "src/core/rotation.h"

namespace glamr::nn {

Eigen::MatrixXd AxisAngleRowsTo6D(const Eigen::MatrixXd& aa) {
  if (aa.cols() % 3 != 0) throw MakeError("AxisAngleRowsTo6D: ", aa.cols(), " columns is not a multiple of 3");
  const Eigen::Index joints = aa.cols() / 3;
  Eigen::MatrixXd out(aa.rows(), 6 * joints);
  for (Eigen::Index t = 0; t < aa.rows(); ++t)
    for (Eigen::Index j = 0; j < joints; ++j) {
      const Vec3 v(aa(t, 3 * j), aa(t, 3 * j + 1), aa(t, 3 * j + 2));
      out.block<1, 6>(t, 6 * j) = rot::MatrixTo6D(rot::AxisAngleToMatrix(v)).transpose();
    }
  return out;
}

Eigen::MatrixXd SixDRowsToAxisAngle(const Eigen::MatrixXd& d6) {
  if (d6.cols() % 6 != 0) throw MakeError("SixDRowsToAxisAngle: ", d6.cols(), " columns is not a multiple of 6");
  const Eigen::Index joints = d6.cols() / 6;
  Eigen::MatrixXd out(d6.rows(), 3 * joints);
  for (Eigen::Index t = 0; t < d6.rows(); ++t)
    for (Eigen::Index j = 0; j < joints; ++j) {
      const Vec6 v = d6.block<1, 6>(t, 6 * j).transpose();
      out.block<1, 3>(t, 3 * j) = rot::MatrixToAxisAngle(rot::SixDToMatrix(v)).transpose();
    }
  return out;
}

Eigen::MatrixXd FrameIndexEncoding(const std::vector<double>& frame_index, int dim) {
  if (dim <= 0 || dim % 2 != 0) throw MakeError("FrameIndexEncoding: dim ", dim, " must be positive and even");
  Eigen::MatrixXd out(static_cast<Eigen::Index>(frame_index.size()), dim);
  for (size_t i = 0; i < frame_index.size(); ++i)
    for (int k = 0; k < dim / 2; ++k) {
      const double w = std::pow(10000.0, -2.0 * k / dim);
      out(static_cast<Eigen::Index>(i), 2 * k) = std::sin(frame_index[i] * w);
      out(static_cast<Eigen::Index>(i), 2 * k + 1) = std::cos(frame_index[i] * w);
    }
  return out;
}

}  // namespace glamr::nn

namespace glamr::nn {

uint64_t NormalStream::NextBits() {
  uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double NormalStream::Uniform() { return static_cast<double>(NextBits() >> 11) * (1.0 / 9007199254740992.0); }

int NormalStream::UniformInt(int lo, int hi) {
  const uint64_t span = static_cast<uint64_t>(hi - lo) + 1;
  return lo + static_cast<int>(NextBits() % span);
}

double NormalStream::Next() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u1 = Uniform();
  while (u1 <= 0.0) u1 = Uniform();
  const double u2 = Uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double a = 2.0 * M_PI * u2;
  spare_ = r * std::sin(a);
  has_spare_ = true;
  return r * std::cos(a);
}

}  // namespace glamr::nn

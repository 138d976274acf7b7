// Least-squares alignment of corresponding 3D point sets (Umeyama 1991), with or without scale.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "src/core/rotation.h"

namespace glamr::eval {

// A similarity transform tgt_from_src: y = scale * rotation * x + translation.
struct Similarity {
  double scale = 1.0;
  Mat3 rotation = Mat3::Identity();
  Vec3 translation = Vec3::Zero();

  // Applies the transform to every row of a (N x 3) point matrix.
  Eigen::MatrixX3d Apply(const Eigen::MatrixX3d& points) const;
};

// The similarity tgt_from_src minimising sum_i ||tgt_i - (s R src_i + t)||^2 over rotations R
// (det +1), translations t and, when with_scale, scales s > 0 (s = 1 otherwise). Rows of src
// and tgt are corresponding points. Throws glamr::Error when the shapes differ or there are no
// points. When src has no spread (all points equal) the rotation is the identity and the scale
// 1, so the result is the translation between the centroids.
Similarity FitSimilarity(const Eigen::MatrixX3d& src, const Eigen::MatrixX3d& tgt, bool with_scale);

// Stacks frames [begin, end) of a point sequence into one ((end-begin)*P x 3) matrix.
Eigen::MatrixX3d StackFrames(const std::vector<Eigen::MatrixX3d>& frames, int begin, int end);

}  // namespace glamr::eval

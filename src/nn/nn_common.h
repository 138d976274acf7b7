// Helpers shared by the networks of src/nn that need no LibTorch: rotation features of SMPL body
// poses and the sinusoidal frame-index code. Torch-side versions live in nn_common_torch.h,
// which only src/nn/*.cc may include.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace glamr::nn {

// T x 3J axis-angle rows (J joints) to T x 6J rows of 6D features (first two rotation-matrix
// columns of each joint, c0 then c1). Throws when the column count is not a multiple of 3.
Eigen::MatrixXd AxisAngleRowsTo6D(const Eigen::MatrixXd& aa);
// Inverse of AxisAngleRowsTo6D: Gram-Schmidt of each joint's two columns, then axis-angle with
// angle in [0, pi]. Throws when the column count is not a multiple of 6.
Eigen::MatrixXd SixDRowsToAxisAngle(const Eigen::MatrixXd& d6);

// Sinusoidal code of frame indices (not positions): row i holds
// [sin(t_i w_0), cos(t_i w_0), sin(t_i w_1), ...] with w_k = 10000^(-2k/dim). dim must be even.
Eigen::MatrixXd FrameIndexEncoding(const std::vector<double>& frame_index, int dim);

}  // namespace glamr::nn

namespace glamr::nn {

// Threads LibTorch may use in this process (intra-op: training, ConvAE); defined in glamr_nn.
void SetNumThreads(int threads);

// Standard normal numbers from a seed, identical on every platform (SplitMix64 and
// Box-Muller; std::normal_distribution differs between standard libraries).
class NormalStream {
 public:
  explicit NormalStream(uint64_t seed) : state_(seed) {}
  double Next();
  // Uniform in [0, 1).
  double Uniform();
  // Uniform integer in [lo, hi] (hi >= lo).
  int UniformInt(int lo, int hi);

 private:
  uint64_t NextBits();
  uint64_t state_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace glamr::nn

namespace glamr::nn {

// A network weights file (.pt of either network): its format, whether it stores the checksum of
// its weights, and that checksum (8 hex digits; "" when absent).
struct WeightsFileInfo {
  std::string format;
  bool has_checksum = false;
  std::string checksum;
};
// Loads the file as its network (which verifies a stored checksum): throws naming the file when
// it is unreadable, of an unknown format, or its weights do not match the stored checksum.
WeightsFileInfo InspectWeightsFile(const std::string& path);
// Rewrites a weights file with the checksum of its weights (the same tensors, config and
// metadata), atomically; a file that has one is verified and left as it is. Returns the checksum.
std::string StampWeightsFile(const std::string& path);

}  // namespace glamr::nn

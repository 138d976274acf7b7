// The convolutional-autoencoder motion infiller of Kaufmann et al. 2020 ("Convolutional
// Autoencoders for Human Motion Infilling", 3DV), the ConvAE baseline of the GLAMR paper's
// Tables 1 and 3: a window of body poses with the occluded frames zeroed (plus a visibility
// channel) is encoded by strided 1-D temporal convolutions and decoded back to the full
// window; deterministic, one output. Trained with the infiller's data and occlusions
// (convae_train.h), and run over a sequence with the infiller's sliding windows.
//
// LibTorch stays behind the pimpl: this header needs only Eigen and the standard library.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace glamr::nn {

// Sizes and window layout (the window is the infiller's: context, infill, look-ahead frames).
struct ConvAeConfig {
  int channels = 96;  // width of every hidden convolution
  int levels = 2;     // stride-2 downsamplings (the bottleneck has window / 2^levels frames)
  int kernel = 5;     // temporal kernel size (odd)
  int context = 10, infill = 30, lookahead = 10;

  int window() const { return context + infill + lookahead; }
};

// A trained (or freshly initialised) ConvAE. Movable, not copyable.
class ConvAe {
 public:
  // Randomly initialised weights, deterministic in `seed`. Throws on invalid sizes.
  explicit ConvAe(const ConvAeConfig& config = {}, uint64_t seed = 0);
  ~ConvAe();
  ConvAe(ConvAe&&) noexcept;
  ConvAe& operator=(ConvAe&&) noexcept;

  // Reads weights written by Save; throws naming the file when it is not a ConvAE checkpoint.
  static ConvAe Load(const std::string& path);
  // Writes weights, configuration and `metadata` (free text) atomically.
  void Save(const std::string& path, const std::string& metadata = "") const;

  const ConvAeConfig& config() const;
  const std::string& metadata() const;
  int64_t num_parameters() const;

  struct Impl;
  Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

// Fills the frames where visible[t] is false (T x 69 axis-angle body pose in and out). Windows
// slide by config().infill frames as in nn::Infill, each window's context being the previous
// window's output; visible frames are kept and each gap is rotated to meet them
// (CorrectGapBoundaries). Throws on mismatched sizes.
Eigen::MatrixXd InfillConvAe(const ConvAe& model, const Eigen::MatrixXd& pose_body, const std::vector<bool>& visible);

}  // namespace glamr::nn

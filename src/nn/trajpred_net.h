// The trajectory predictor's LibTorch network. Internal to src/nn: include it only from
// src/nn/*.cc.
//
// Tensors are batch-first: (N, T, E). Features are TrajInputFeatures (69 numbers a frame).
// Network outputs are whitened: Decode returns psi directly (raw * scale + offset, so that a
// zero output means "stand still, upright, facing ahead"), and the posterior sees its target
// through the inverse map.
#pragma once

#include <torch/torch.h>

#include "src/nn/trajpred.h"
#include "src/nn/trajpred_backend.h"

namespace glamr::nn {

struct TrajGaussian {
  torch::Tensor mu, logvar;  // (N, latent)
};

class TrajPredNetImpl : public torch::nn::Module {
 public:
  explicit TrajPredNetImpl(const TrajPredConfig& config);

  // Context encoder: per-frame MLP, two bidirectional LSTM layers. (N, T, 69) -> (N, T, 2H).
  torch::Tensor Context(const torch::Tensor& features);
  // q(z | target, C): target (N, T, D) in output units (psi, or [xyz, 6D] for no-ego).
  TrajGaussian Posterior(const torch::Tensor& target, const torch::Tensor& context);
  // p(z | C): time-averaged context through an MLP.
  TrajGaussian Prior(const torch::Tensor& context);
  // Per-frame MLP on [z, context_t]; (N, T, D) in output units.
  torch::Tensor Decode(const torch::Tensor& z, const torch::Tensor& context);

  const TrajPredConfig& config() const { return config_; }

 private:
  torch::Tensor Whiten(const torch::Tensor& out) const;  // output units -> network units

  TrajPredConfig config_;
  torch::nn::Sequential context_mlp_{nullptr}, posterior_mlp_{nullptr}, prior_mlp_{nullptr}, decoder_{nullptr};
  torch::nn::LSTM context_lstm_{nullptr}, posterior_lstm_{nullptr};
  torch::nn::Linear posterior_out_{nullptr}, prior_out_{nullptr};
  torch::Tensor out_scale_, out_offset_;  // buffers (D)
};
TORCH_MODULE(TrajPredNet);

// Global trajectory of a batch of network outputs, frame 0 as stored in the output (psi's
// absolute slots, or the no-ego frame's values). trans (N, T, 3), rot (N, T, 3, 3) world root
// rotations including the base orientation; dphi (N, T) per-frame heading change (ego only,
// frame 0 = 0; undefined tensor for no-ego).
void OutputToGlobal(const TrajPredConfig& config, const torch::Tensor& out, torch::Tensor* trans, torch::Tensor* rot,
                    torch::Tensor* dphi);
// Squared geodesic angle between rotation batches (..., 3, 3) -> (...), stable near 0.
torch::Tensor SquaredGeodesic(const torch::Tensor& A, const torch::Tensor& B);
// The base orientation's matrix (3, 3).
torch::Tensor BaseMatrix();

// A randomly initialised network (torch::manual_seed(seed) first), in eval mode.
TrajPredNet NewTrajPredNet(const TrajPredConfig& config, uint64_t seed);
// The torch network of a predictor's weights, and a predictor of a torch network's weights.
TrajPredNet ToTorchNet(const TrajPredictor& predictor);
TrajPredictor FromTorchNet(const TrajPredNetImpl& net, const std::string& metadata);

// The torch network as a TrajPredBackend: PredictWith on it runs the same inference as
// PredictTrajectory with LibTorch's layers (tests).
class TorchTrajPredBackend : public TrajPredBackend {
 public:
  explicit TorchTrajPredBackend(TrajPredNetImpl& net) : net_(net) {}
  const TrajPredConfig& config() const override { return net_.config(); }
  MatF Context(const MatF& features) const override;
  void Prior(const MatF& context, MatF* mu, MatF* logvar) const override;
  MatF Decode(const MatF& z, const MatF& context) const override;

 private:
  TrajPredNetImpl& net_;
};

}  // namespace glamr::nn

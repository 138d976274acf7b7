// The infiller's LibTorch network. Internal to src/nn: include it only from src/nn/*.cc.
//
// Tensors are sequence-first, (S, N, E), as LibTorch's Transformer layers expect. A window
// holds W frames of 6D body pose (23 joints x 6 = 138 numbers); `visible` is (N, W) bool.
// Every per-frame input is concatenated with the sinusoidal code of its frame index and
// projected to d_model; the code is also added back after the projection, so that attention
// can align frames by time from the first step (a short cut for small CPU training budgets).
#pragma once

#include <torch/torch.h>

#include "src/nn/infiller.h"
#include "src/nn/infiller_backend.h"

namespace glamr::nn {

struct GaussianParams {
  torch::Tensor mu, logvar;  // (N, latent)
};

class InfillerNetImpl : public torch::nn::Module {
 public:
  explicit InfillerNetImpl(const InfillerConfig& config);

  // Context encoder over the visible frames only: occluded frames are excluded from
  // attention by the key-padding mask. A learned summary token, never masked, is prepended
  // so that a window with no visible frame is still defined. Returns the memory
  // (W + 1, N, d) and its key-padding mask (N, W + 1), true = ignored.
  std::pair<torch::Tensor, torch::Tensor> EncodeContext(const torch::Tensor& pose6d, const torch::Tensor& visible);
  // q(z | X, C): two learned tokens and the full window's frames attend the context.
  GaussianParams Posterior(const torch::Tensor& pose6d_full, const torch::Tensor& memory, const torch::Tensor& memory_mask);
  // p(z | C): two learned tokens attend the context. With several prior modes, mode 0.
  GaussianParams Prior(const torch::Tensor& memory, const torch::Tensor& memory_mask);
  // Every mode (config().prior_modes M): each mode's two tokens attend the context on their
  // own; mu and logvar (M, N, latent).
  GaussianParams PriorModes(const torch::Tensor& memory, const torch::Tensor& memory_mask);
  // z (N, latent) repeated per frame with the frame's time code, attending the context;
  // returns (W, N, 138) 6D pose.
  torch::Tensor Decode(const torch::Tensor& z, const torch::Tensor& memory, const torch::Tensor& memory_mask);

  const InfillerConfig& config() const { return config_; }

 private:
  torch::Tensor TimeCodes(int64_t frames) const;  // (W, 1, d)

  InfillerConfig config_;
  torch::nn::Linear context_in_{nullptr}, posterior_in_{nullptr}, decoder_in_{nullptr};
  torch::Tensor summary_token_, posterior_tokens_, prior_tokens_;
  torch::nn::ModuleList encoder_, posterior_, prior_, decoder_;
  torch::nn::Linear post_mu_{nullptr}, post_logvar_{nullptr}, prior_mu_{nullptr}, prior_logvar_{nullptr};
  torch::nn::Sequential head_{nullptr};
};
TORCH_MODULE(InfillerNet);

// A randomly initialised network (torch::manual_seed(seed) first), in eval mode.
InfillerNet NewInfillerNet(const InfillerConfig& config, uint64_t seed);
// The torch network of an infiller's weights (to train from them, or to compare against), and
// an infiller of a torch network's weights.
InfillerNet ToTorchNet(const Infiller& infiller);
Infiller FromTorchNet(const InfillerNetImpl& net, const std::string& metadata);

// The torch network as an InfillerBackend: InfillWith on it runs the same inference as Infill
// with LibTorch's layers (tests; validation of a network in training).
class TorchInfillerBackend : public InfillerBackend {
 public:
  explicit TorchInfillerBackend(InfillerNetImpl& net) : net_(net) {}
  const InfillerConfig& config() const override { return net_.config(); }
  InfillerMemory EncodeContext(const MatF& pose6d, const std::vector<char>& visible, int N) const override;
  void Prior(const InfillerMemory& memory, MatF* mu, MatF* logvar) const override;
  MatF Decode(const MatF& z, const InfillerMemory& memory) const override;

 private:
  InfillerNetImpl& net_;
};

// Training terms on decoded samples (src/nn/infiller_train.cc; InfillerTrainOptions says why).
// y, truth: (W, N, 138) 6D body pose; occ: (W, N) float, 1 on occluded frames.
// Speed: mean over the windows with at least one step between two occluded frames of
// (log((S + 1e-3) / (S* + 1e-3)))^2, S the mean over those steps of the joints' 6D speeds summed
// over the joints, S* the truth's; 0 when no window has such a step.
torch::Tensor InfillerSpeedLoss(const torch::Tensor& y, const torch::Tensor& truth, const torch::Tensor& occ);
// Diversity of K samples y (W, K, B, 138) of B windows, occ (W, B): mean over sample pairs and
// the windows with occluded frames of exp(-D / scale), D the pair's squared 6D distance summed
// over the pose and averaged over the occluded frames. 1 when all samples agree.
torch::Tensor InfillerDiversityLoss(const torch::Tensor& y, const torch::Tensor& occ, double scale);

}  // namespace glamr::nn

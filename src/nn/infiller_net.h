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

namespace glamr::nn {

constexpr int kBodyJoints = 23;
constexpr int kPose6D = 6 * kBodyJoints;  // 138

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
  // p(z | C): two learned tokens attend the context.
  GaussianParams Prior(const torch::Tensor& memory, const torch::Tensor& memory_mask);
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

// Validates sizes; throws glamr::Error naming the offending field.
void CheckInfillerConfig(const InfillerConfig& config);
// JSON text of a configuration, and back (unknown or ill-typed fields throw naming `where`).
std::string InfillerConfigToJson(const InfillerConfig& config);
InfillerConfig InfillerConfigFromJson(const std::string& text, const std::string& where);

struct Infiller::Impl {
  explicit Impl(const InfillerConfig& c) : config(c), net(c) {}
  InfillerConfig config;
  InfillerNet net;
  std::string metadata;
};

}  // namespace glamr::nn

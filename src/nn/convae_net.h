// ConvAE's LibTorch network. Internal to src/nn: include it only from src/nn/*.cc.
//
// Batch-first, channels-first as torch's Conv1d expects: input (B, 139, W), the 138 numbers
// of the 6D body pose (zero at occluded frames) and a visibility channel (1 = known); output
// (B, 138, W), the whole window's 6D pose.
#pragma once

#include <torch/torch.h>

#include <string>

#include "src/nn/convae.h"

namespace glamr::nn {

class ConvAeNetImpl : public torch::nn::Module {
 public:
  explicit ConvAeNetImpl(const ConvAeConfig& config);
  // pose6d (W, B, 138) sequence-first as the infiller's batches, visible (B, W) bool;
  // returns (W, B, 138).
  torch::Tensor Forward(const torch::Tensor& pose6d, const torch::Tensor& visible);

 private:
  ConvAeConfig config_;
  torch::nn::Conv1d in_{nullptr}, out_{nullptr};
  torch::nn::ModuleList down_, up_;
};
TORCH_MODULE(ConvAeNet);

void CheckConvAeConfig(const ConvAeConfig& config);
std::string ConvAeConfigToJson(const ConvAeConfig& config);
ConvAeConfig ConvAeConfigFromJson(const std::string& text, const std::string& where);

struct ConvAe::Impl {
  explicit Impl(const ConvAeConfig& c) : config(c), net(c) {}
  ConvAeConfig config;
  ConvAeNet net;
  std::string metadata;
};

}  // namespace glamr::nn

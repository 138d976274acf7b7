#include "src/nn/infiller_net.h"

#include "src/core/error.h"
#include "src/nn/nn_common_torch.h"

namespace glamr::nn {
namespace {

torch::nn::ModuleList DecoderStack(const InfillerConfig& c, int layers) {
  torch::nn::ModuleList list;
  for (int i = 0; i < layers; ++i)
    list->push_back(torch::nn::TransformerDecoderLayer(
        torch::nn::TransformerDecoderLayerOptions(c.d_model, c.heads).dim_feedforward(c.feedforward).dropout(c.dropout)));
  return list;
}

torch::Tensor RunDecoderStack(torch::nn::ModuleList& stack, torch::Tensor x, const torch::Tensor& memory,
                              const torch::Tensor& memory_mask) {
  for (const auto& m : *stack)
    x = m->as<torch::nn::TransformerDecoderLayer>()->forward(x, memory, {}, {}, {}, memory_mask);
  return x;
}

}  // namespace

InfillerNetImpl::InfillerNetImpl(const InfillerConfig& c) : config_(c) {
  CheckInfillerConfig(c);
  const int64_t d = c.d_model;
  context_in_ = register_module("context_in", torch::nn::Linear(kPose6D + d, d));
  posterior_in_ = register_module("posterior_in", torch::nn::Linear(kPose6D + d, d));
  decoder_in_ = register_module("decoder_in", torch::nn::Linear(c.latent + d, d));
  summary_token_ = register_parameter("summary_token", torch::randn({1, 1, d}) * 0.02);
  posterior_tokens_ = register_parameter("posterior_tokens", torch::randn({2, 1, d}) * 0.02);
  prior_tokens_ = register_parameter("prior_tokens", torch::randn({2, c.prior_modes, d}) * 0.02);
  torch::nn::ModuleList enc;
  for (int i = 0; i < c.encoder_layers; ++i)
    enc->push_back(torch::nn::TransformerEncoderLayer(
        torch::nn::TransformerEncoderLayerOptions(d, c.heads).dim_feedforward(c.feedforward).dropout(c.dropout)));
  encoder_ = register_module("encoder", enc);
  posterior_ = register_module("posterior", DecoderStack(c, c.posterior_layers));
  prior_ = register_module("prior", DecoderStack(c, c.prior_layers));
  decoder_ = register_module("decoder", DecoderStack(c, c.decoder_layers));
  post_mu_ = register_module("post_mu", torch::nn::Linear(d, c.latent));
  post_logvar_ = register_module("post_logvar", torch::nn::Linear(d, c.latent));
  prior_mu_ = register_module("prior_mu", torch::nn::Linear(d, c.latent));
  prior_logvar_ = register_module("prior_logvar", torch::nn::Linear(d, c.latent));
  head_ = register_module("head", torch::nn::Sequential(torch::nn::Linear(d, c.mlp_hidden1), torch::nn::GELU(),
                                                        torch::nn::Linear(c.mlp_hidden1, c.mlp_hidden2), torch::nn::GELU(),
                                                        torch::nn::Linear(c.mlp_hidden2, kPose6D)));
}

torch::Tensor InfillerNetImpl::TimeCodes(int64_t frames) const {
  return FrameIndexCode(torch::arange(frames, torch::kFloat32), config_.d_model).unsqueeze(1);
}

std::pair<torch::Tensor, torch::Tensor> InfillerNetImpl::EncodeContext(const torch::Tensor& pose6d,
                                                                       const torch::Tensor& visible) {
  const int64_t W = pose6d.size(0), N = pose6d.size(1);
  // Occluded frames are zeroed as well as masked so that nothing of them can leak.
  const torch::Tensor vis_f = visible.transpose(0, 1).unsqueeze(-1).to(torch::kFloat32);  // (W, N, 1)
  const torch::Tensor x = pose6d * vis_f;
  const torch::Tensor tc = TimeCodes(W).expand({W, N, config_.d_model});
  torch::Tensor h = context_in_->forward(torch::cat({x, tc}, -1)) + tc;
  h = torch::cat({summary_token_.expand({1, N, config_.d_model}), h}, 0);
  const torch::Tensor mask =
      torch::cat({torch::zeros({N, 1}, torch::kBool), visible.logical_not()}, 1);  // true = ignored
  for (const auto& m : *encoder_) h = m->as<torch::nn::TransformerEncoderLayer>()->forward(h, {}, mask);
  return {h, mask};
}

GaussianParams InfillerNetImpl::Posterior(const torch::Tensor& pose6d_full, const torch::Tensor& memory,
                                          const torch::Tensor& memory_mask) {
  const int64_t W = pose6d_full.size(0), N = pose6d_full.size(1);
  const torch::Tensor tc = TimeCodes(W).expand({W, N, config_.d_model});
  torch::Tensor frames = posterior_in_->forward(torch::cat({pose6d_full, tc}, -1)) + tc;
  torch::Tensor x = torch::cat({posterior_tokens_.expand({2, N, config_.d_model}), frames}, 0);
  x = RunDecoderStack(posterior_, x, memory, memory_mask);
  return {post_mu_->forward(x[0]), post_logvar_->forward(x[1]).clamp(-12.0, 8.0)};
}

GaussianParams InfillerNetImpl::PriorModes(const torch::Tensor& memory, const torch::Tensor& memory_mask) {
  const int64_t N = memory.size(1), M = config_.prior_modes, d = config_.d_model;
  // Sequence k * N + n: mode k's two tokens attending window n's context.
  const torch::Tensor tokens = prior_tokens_.unsqueeze(2).expand({2, M, N, d}).reshape({2, M * N, d});
  torch::Tensor x = RunDecoderStack(prior_, tokens, memory.repeat({1, M, 1}), memory_mask.repeat({M, 1}));
  const int64_t L = config_.latent;
  return {prior_mu_->forward(x[0]).view({M, N, L}), prior_logvar_->forward(x[1]).clamp(-12.0, 8.0).view({M, N, L})};
}

GaussianParams InfillerNetImpl::Prior(const torch::Tensor& memory, const torch::Tensor& memory_mask) {
  const GaussianParams p = PriorModes(memory, memory_mask);
  return {p.mu[0], p.logvar[0]};
}

torch::Tensor InfillerNetImpl::Decode(const torch::Tensor& z, const torch::Tensor& memory, const torch::Tensor& memory_mask) {
  const int64_t W = config_.window(), N = z.size(0);
  const torch::Tensor zr = z.unsqueeze(0).expand({W, N, config_.latent});
  const torch::Tensor tc = TimeCodes(W).expand({W, N, config_.d_model});
  torch::Tensor x = decoder_in_->forward(torch::cat({zr, tc}, -1)) + tc;
  x = RunDecoderStack(decoder_, x, memory, memory_mask);
  return head_->forward(x);
}

}  // namespace glamr::nn

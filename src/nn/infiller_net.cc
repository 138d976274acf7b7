#include "src/nn/infiller_net.h"

#include <nlohmann/json.hpp>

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
  prior_tokens_ = register_parameter("prior_tokens", torch::randn({2, 1, d}) * 0.02);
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

GaussianParams InfillerNetImpl::Prior(const torch::Tensor& memory, const torch::Tensor& memory_mask) {
  const int64_t N = memory.size(1);
  torch::Tensor x = RunDecoderStack(prior_, prior_tokens_.expand({2, N, config_.d_model}), memory, memory_mask);
  return {prior_mu_->forward(x[0]), prior_logvar_->forward(x[1]).clamp(-12.0, 8.0)};
}

torch::Tensor InfillerNetImpl::Decode(const torch::Tensor& z, const torch::Tensor& memory, const torch::Tensor& memory_mask) {
  const int64_t W = config_.window(), N = z.size(0);
  const torch::Tensor zr = z.unsqueeze(0).expand({W, N, config_.latent});
  const torch::Tensor tc = TimeCodes(W).expand({W, N, config_.d_model});
  torch::Tensor x = decoder_in_->forward(torch::cat({zr, tc}, -1)) + tc;
  x = RunDecoderStack(decoder_, x, memory, memory_mask);
  return head_->forward(x);
}

void CheckInfillerConfig(const InfillerConfig& c) {
  auto positive = [](int v, const char* name) {
    if (v <= 0) throw MakeError("infiller config: ", name, " = ", v, " must be positive");
  };
  positive(c.d_model, "d_model");
  positive(c.heads, "heads");
  positive(c.feedforward, "feedforward");
  positive(c.latent, "latent");
  positive(c.encoder_layers, "encoder_layers");
  positive(c.posterior_layers, "posterior_layers");
  positive(c.prior_layers, "prior_layers");
  positive(c.decoder_layers, "decoder_layers");
  positive(c.mlp_hidden1, "mlp_hidden1");
  positive(c.mlp_hidden2, "mlp_hidden2");
  positive(c.infill, "infill");
  if (c.context < 0 || c.lookahead < 0) throw MakeError("infiller config: context and lookahead must be >= 0");
  if (c.d_model % c.heads != 0 || c.d_model % 2 != 0)
    throw MakeError("infiller config: d_model ", c.d_model, " must be even and divisible by heads ", c.heads);
  if (!(c.dropout >= 0.0 && c.dropout < 1.0)) throw MakeError("infiller config: dropout ", c.dropout, " must be in [0, 1)");
}

std::string InfillerConfigToJson(const InfillerConfig& c) {
  nlohmann::json j = {{"d_model", c.d_model},
                      {"heads", c.heads},
                      {"feedforward", c.feedforward},
                      {"latent", c.latent},
                      {"encoder_layers", c.encoder_layers},
                      {"posterior_layers", c.posterior_layers},
                      {"prior_layers", c.prior_layers},
                      {"decoder_layers", c.decoder_layers},
                      {"mlp_hidden1", c.mlp_hidden1},
                      {"mlp_hidden2", c.mlp_hidden2},
                      {"dropout", c.dropout},
                      {"context", c.context},
                      {"infill", c.infill},
                      {"lookahead", c.lookahead}};
  return j.dump();
}

InfillerConfig InfillerConfigFromJson(const std::string& text, const std::string& where) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw MakeError(where, ": infiller config is not JSON (", e.what(), ")");
  }
  if (!j.is_object()) throw MakeError(where, ": infiller config is not a JSON object");
  InfillerConfig c;
  std::vector<std::pair<const char*, int*>> ints = {{"d_model", &c.d_model},
                                                    {"heads", &c.heads},
                                                    {"feedforward", &c.feedforward},
                                                    {"latent", &c.latent},
                                                    {"encoder_layers", &c.encoder_layers},
                                                    {"posterior_layers", &c.posterior_layers},
                                                    {"prior_layers", &c.prior_layers},
                                                    {"decoder_layers", &c.decoder_layers},
                                                    {"mlp_hidden1", &c.mlp_hidden1},
                                                    {"mlp_hidden2", &c.mlp_hidden2},
                                                    {"context", &c.context},
                                                    {"infill", &c.infill},
                                                    {"lookahead", &c.lookahead}};
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = it.key() == "dropout";
    for (const auto& kv : ints) known |= it.key() == kv.first;
    if (!known) throw MakeError(where, ": infiller config field '", it.key(), "' is unknown");
  }
  for (const auto& kv : ints) {
    if (!j.contains(kv.first)) continue;
    if (!j[kv.first].is_number_integer()) throw MakeError(where, ": infiller config field '", kv.first, "' must be an integer");
    *kv.second = j[kv.first].get<int>();
  }
  if (j.contains("dropout")) {
    if (!j["dropout"].is_number()) throw MakeError(where, ": infiller config field 'dropout' must be a number");
    c.dropout = j["dropout"].get<double>();
  }
  try {
    CheckInfillerConfig(c);
  } catch (const Error& e) {
    throw MakeError(where, ": ", e.what());
  }
  return c;
}

}  // namespace glamr::nn

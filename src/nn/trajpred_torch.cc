#include "src/nn/trajpred.h"

#include <nlohmann/json.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "src/body/body_model.h"
#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/rotation.h"
#include "src/motion/ego_trajectory.h"
#include "src/nn/nn_common.h"
#include "src/nn/nn_common_torch.h"
#include "src/nn/trajpred_net.h"

namespace glamr::nn {
namespace {

torch::nn::LSTM BiLstm(int in, int hidden, int layers) {
  return torch::nn::LSTM(torch::nn::LSTMOptions(in, hidden).num_layers(layers).bidirectional(true).batch_first(true));
}

// The output map raw -> raw * scale + offset. Ego: small per-frame steps (dxy, sin dphi) come
// out of the network in units of 1/30 (per-second rates at 30 fps), height around 0.9 m, eta and
// cos dphi around the identity. No-ego: height around 0.9 m, orientation around the base
// orientation (upright, heading 0).
void OutputMap(bool ego, std::vector<float>* scale, std::vector<float>* offset) {
  if (ego) {
    *scale = {1 / 30.f, 1 / 30.f, 1, 1, 1, 1, 1, 1, 1, 1, 1 / 30.f};
    *offset = {0, 0, 0.9f, 1, 0, 0, 0, 1, 0, 1, 0};
  } else {
    *scale = {1, 1, 1, 1, 1, 1, 1, 1, 1};
    *offset = {0, 0, 0.9f, 0, 1, 0, 0, 0, 1};  // 6D of B: columns (0,1,0) and (0,0,1)
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Network

TrajPredNetImpl::TrajPredNetImpl(const TrajPredConfig& c) : config_(c) {
  namespace F = torch::nn;
  const int D = c.output_dim(), H2 = 2 * c.lstm_hidden;
  context_mlp_ = register_module("context_mlp", F::Sequential(F::Linear(c.input_dim(), c.mlp_hidden1), F::ReLU(),
                                                              F::Linear(c.mlp_hidden1, c.mlp_hidden2), F::ReLU()));
  context_lstm_ = register_module("context_lstm", BiLstm(c.mlp_hidden2, c.lstm_hidden, c.lstm_layers));
  posterior_mlp_ = register_module("posterior_mlp", F::Sequential(F::Linear(H2 + D, c.posterior_hidden), F::ReLU()));
  posterior_lstm_ = register_module("posterior_lstm", BiLstm(c.posterior_hidden, c.lstm_hidden, 1));
  posterior_out_ = register_module("posterior_out", F::Linear(H2, 2 * c.latent));
  prior_mlp_ = register_module("prior_mlp", F::Sequential(F::Linear(H2, c.posterior_hidden), F::ReLU()));
  prior_out_ = register_module("prior_out", F::Linear(c.posterior_hidden, 2 * c.latent));
  F::Linear last(c.dec_hidden2, D);
  decoder_ = register_module("decoder", F::Sequential(F::Linear(c.latent + H2, c.dec_hidden1), F::ReLU(),
                                                      F::Linear(c.dec_hidden1, c.dec_hidden2), F::ReLU(), last));
  {
    // Start near the output map's offset: a still, upright person.
    torch::NoGradGuard ng;
    last->weight.mul_(0.1);
    last->bias.zero_();
  }
  std::vector<float> scale, offset;
  OutputMap(c.ego, &scale, &offset);
  out_scale_ = register_buffer("out_scale", torch::tensor(scale));
  out_offset_ = register_buffer("out_offset", torch::tensor(offset));
}

torch::Tensor TrajPredNetImpl::Context(const torch::Tensor& features) {
  return std::get<0>(context_lstm_->forward(context_mlp_->forward(features)));
}

torch::Tensor TrajPredNetImpl::Whiten(const torch::Tensor& out) const { return (out - out_offset_) / out_scale_; }

TrajGaussian TrajPredNetImpl::Posterior(const torch::Tensor& target, const torch::Tensor& context) {
  const torch::Tensor h = posterior_mlp_->forward(torch::cat({context, Whiten(target)}, -1));
  const torch::Tensor pooled = std::get<0>(posterior_lstm_->forward(h)).mean(1);
  const torch::Tensor p = posterior_out_->forward(pooled);
  return {p.narrow(-1, 0, config_.latent), p.narrow(-1, config_.latent, config_.latent)};
}

TrajGaussian TrajPredNetImpl::Prior(const torch::Tensor& context) {
  const torch::Tensor p = prior_out_->forward(prior_mlp_->forward(context.mean(1)));
  return {p.narrow(-1, 0, config_.latent), p.narrow(-1, config_.latent, config_.latent)};
}

torch::Tensor TrajPredNetImpl::Decode(const torch::Tensor& z, const torch::Tensor& context) {
  const torch::Tensor zt = z.unsqueeze(1).expand({z.size(0), context.size(1), z.size(1)});
  return decoder_->forward(torch::cat({zt, context}, -1)) * out_scale_ + out_offset_;
}

torch::Tensor BaseMatrix() {
  return torch::tensor({0.f, 0.f, 1.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}).view({3, 3});
}

torch::Tensor SquaredGeodesic(const torch::Tensor& A, const torch::Tensor& B) {
  const torch::Tensor M = A.transpose(-1, -2).matmul(B);
  auto m = [&](int r, int c) { return M.select(-2, r).select(-1, c); };
  const torch::Tensor tr = m(0, 0) + m(1, 1) + m(2, 2);
  const torch::Tensor vx = m(2, 1) - m(1, 2), vy = m(0, 2) - m(2, 0), vz = m(1, 0) - m(0, 1);
  const torch::Tensor s = torch::sqrt(vx * vx + vy * vy + vz * vz + 1e-12);
  const torch::Tensor ang = torch::atan2(s, tr - 1);
  return ang * ang;
}

void OutputToGlobal(const TrajPredConfig& config, const torch::Tensor& out, torch::Tensor* trans, torch::Tensor* rot,
                    torch::Tensor* dphi) {
  const int64_t T = out.size(1);
  if (!config.ego) {
    *trans = out.narrow(-1, 0, 3);
    *rot = SixDToMatrix(out.narrow(-1, 3, 6));
    *dphi = torch::Tensor();
    return;
  }
  const torch::Tensor ang = torch::atan2(out.select(-1, 10), out.select(-1, 9));  // (N, T)
  const torch::Tensor zero = torch::zeros_like(ang.narrow(1, 0, 1));
  const torch::Tensor steps = torch::cat({zero, ang.narrow(1, 1, T - 1)}, 1);
  const torch::Tensor phi = ang.narrow(1, 0, 1) + torch::cumsum(steps, 1);
  const torch::Tensor phi_prev = torch::cat({zero, phi.narrow(1, 0, T - 1)}, 1);
  const torch::Tensor dx = out.select(-1, 0), dy = out.select(-1, 1);
  const torch::Tensor cp = torch::cos(phi_prev), sp = torch::sin(phi_prev);
  torch::Tensor wx = cp * dx - sp * dy, wy = sp * dx + cp * dy;
  // Frame 0 holds the absolute xy.
  wx = torch::cat({dx.narrow(1, 0, 1), wx.narrow(1, 1, T - 1)}, 1);
  wy = torch::cat({dy.narrow(1, 0, 1), wy.narrow(1, 1, T - 1)}, 1);
  *trans = torch::stack({torch::cumsum(wx, 1), torch::cumsum(wy, 1), out.select(-1, 2)}, -1);
  const torch::Tensor eta = SixDToMatrix(out.narrow(-1, 3, 6));
  const torch::Tensor c = torch::cos(phi), s = torch::sin(phi), o = torch::zeros_like(phi), l = torch::ones_like(phi);
  const torch::Tensor Rz = torch::stack({c, -s, o, s, c, o, o, o, l}, -1).view({out.size(0), T, 3, 3});
  *rot = Rz.matmul(eta).matmul(BaseMatrix().to(out.device()));
  *dphi = steps;
}

// ---------------------------------------------------------------------------------------------
// Predictor

TrajPredNet NewTrajPredNet(const TrajPredConfig& config, uint64_t seed) {
  CheckTrajPredConfig(config);
  torch::manual_seed(seed);
  TrajPredNet net(config);
  net->eval();
  return net;
}

TrajPredictor FromTorchNet(const TrajPredNetImpl& net, const std::string& metadata) {
  return TrajPredictor(std::make_unique<TrajPredictor::Impl>(net.config(), ModuleTensors(net), metadata, "trajectory predictor network"));
}

TrajPredNet ToTorchNet(const TrajPredictor& predictor) {
  if (!predictor.has_weights()) throw MakeError("ToTorchNet: the predictor has no weights (TrajPredictor::None)");
  TrajPredNet net(predictor.config());
  CopyIntoModule(predictor.impl().tensors, "trajectory predictor", net.get());
  net->eval();
  return net;
}

TrajPredictor::TrajPredictor(const TrajPredConfig& config, uint64_t seed)
    : TrajPredictor(FromTorchNet(*NewTrajPredNet(config, seed), "")) {}

void TrajPredictor::Save(const std::string& path, const std::string& metadata) const {
  SaveWeightsFile(*ToTorchNet(*this), kTrajPredFormat, TrajPredConfigToJson(config()), metadata, path);
  if (impl_) impl_->metadata = metadata;
}

namespace {

torch::Tensor Rows(const MatF& m) {
  return torch::from_blob(const_cast<float*>(m.data()), {m.rows(), m.cols()}, torch::kFloat32).clone();
}
MatF FromRows(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().contiguous();
  return Eigen::Map<const MatF>(c.data_ptr<float>(), c.numel() / c.size(-1), c.size(-1));
}

}  // namespace

MatF TorchTrajPredBackend::Context(const MatF& features) const {
  torch::NoGradGuard no_grad;
  return FromRows(net_.Context(Rows(features).unsqueeze(0)));
}

void TorchTrajPredBackend::Prior(const MatF& context, MatF* mu, MatF* logvar) const {
  torch::NoGradGuard no_grad;
  const TrajGaussian p = net_.Prior(Rows(context).unsqueeze(0));
  *mu = FromRows(p.mu);
  *logvar = FromRows(p.logvar);
}

MatF TorchTrajPredBackend::Decode(const MatF& z, const MatF& context) const {
  torch::NoGradGuard no_grad;
  const int64_t N = z.rows();
  const torch::Tensor ctx = Rows(context).unsqueeze(0);
  return FromRows(net_.Decode(Rows(z), ctx.expand({N, ctx.size(1), ctx.size(2)})));
}

void SetTrajPredThreads(int threads) { torch::set_num_threads(std::max(1, threads)); }

}  // namespace glamr::nn

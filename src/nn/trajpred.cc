#include "src/nn/trajpred.h"

#include <nlohmann/json.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "src/body/body_model.h"
#include "src/body/default_body.h"
#include "src/core/checksum.h"
#include "src/core/error.h"
#include "src/core/rotation.h"
#include "src/motion/ego_trajectory.h"
#include "src/nn/nn_common.h"
#include "src/nn/nn_common_torch.h"
#include "src/nn/trajpred_net.h"

namespace glamr::nn {
namespace {

constexpr const char* kFormat = "glamr-trajpred-v1";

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

void CheckTrajPredConfig(const TrajPredConfig& c) {
  auto positive = [](int v, const char* name) {
    if (v < 1) throw MakeError("trajectory predictor config: field '", name, "' = ", v, " must be at least 1");
  };
  positive(c.mlp_hidden1, "mlp_hidden1");
  positive(c.mlp_hidden2, "mlp_hidden2");
  positive(c.lstm_hidden, "lstm_hidden");
  positive(c.lstm_layers, "lstm_layers");
  positive(c.posterior_hidden, "posterior_hidden");
  positive(c.latent, "latent");
  positive(c.dec_hidden1, "dec_hidden1");
  positive(c.dec_hidden2, "dec_hidden2");
}

std::string TrajPredConfigToJson(const TrajPredConfig& c) {
  const nlohmann::json j = {{"ego", c.ego},
                            {"mlp_hidden1", c.mlp_hidden1},
                            {"mlp_hidden2", c.mlp_hidden2},
                            {"lstm_hidden", c.lstm_hidden},
                            {"lstm_layers", c.lstm_layers},
                            {"posterior_hidden", c.posterior_hidden},
                            {"latent", c.latent},
                            {"dec_hidden1", c.dec_hidden1},
                            {"dec_hidden2", c.dec_hidden2}};
  nlohmann::json out = j;
  if (c.visibility_input) out["visibility_input"] = true;  // absent when off: older checkpoints read the same
  return out.dump();
}

TrajPredConfig TrajPredConfigFromJson(const std::string& text, const std::string& where) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw MakeError(where, ": field 'config' is not valid JSON: ", e.what());
  }
  if (!j.is_object()) throw MakeError(where, ": field 'config' is not a JSON object");
  TrajPredConfig c;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    if (k == "ego") {
      if (!it->is_boolean()) throw MakeError(where, ": config field 'ego' must be true or false");
      c.ego = it->get<bool>();
      continue;
    }
    if (k == "visibility_input") {
      if (!it->is_boolean()) throw MakeError(where, ": config field 'visibility_input' must be true or false");
      c.visibility_input = it->get<bool>();
      continue;
    }
    int* dst = k == "mlp_hidden1" ? &c.mlp_hidden1
               : k == "mlp_hidden2" ? &c.mlp_hidden2
               : k == "lstm_hidden" ? &c.lstm_hidden
               : k == "lstm_layers" ? &c.lstm_layers
               : k == "posterior_hidden" ? &c.posterior_hidden
               : k == "latent" ? &c.latent
               : k == "dec_hidden1" ? &c.dec_hidden1
               : k == "dec_hidden2" ? &c.dec_hidden2
                                    : nullptr;
    if (!dst) throw MakeError(where, ": unknown config field '", k, "'");
    if (!it->is_number_integer()) throw MakeError(where, ": config field '", k, "' must be an integer");
    *dst = it->get<int>();
  }
  CheckTrajPredConfig(c);
  return c;
}

// ---------------------------------------------------------------------------------------------
// Predictor

TrajPredictor::TrajPredictor(const TrajPredConfig& config, uint64_t seed) {
  CheckTrajPredConfig(config);
  torch::manual_seed(seed);
  impl_ = std::make_unique<Impl>(config);
  impl_->net->eval();
}

TrajPredictor::~TrajPredictor() = default;
TrajPredictor::TrajPredictor(TrajPredictor&&) noexcept = default;
TrajPredictor& TrajPredictor::operator=(TrajPredictor&&) noexcept = default;

const TrajPredConfig& TrajPredictor::config() const { return impl_->config; }
const std::string& TrajPredictor::metadata() const { return impl_->metadata; }

int64_t TrajPredictor::num_parameters() const {
  int64_t n = 0;
  for (const auto& p : impl_->net->parameters()) n += p.numel();
  return n;
}

void TrajPredictor::Save(const std::string& path, const std::string& metadata) const {
  SaveWeightsFile(*impl_->net, kFormat, TrajPredConfigToJson(impl_->config), metadata, path);
  impl_->metadata = metadata;
}

TrajPredictor TrajPredictor::Load(const std::string& path) {
  return GuardedWeightsRead<TrajPredictor>(path, [&] {
    torch::serialize::InputArchive archive;
    const std::string config = OpenWeightsFile(path, kFormat, "a trajectory-predictor checkpoint", &archive);
    TrajPredictor p(TrajPredConfigFromJson(config, path), 0);
    p.impl_->metadata = ReadWeightsFileModule(archive, kFormat, config, path, p.impl_->net.get());
    p.impl_->net->eval();
    return p;
  });
}

Eigen::MatrixXd TrajInputFeatures(const Eigen::MatrixXd& pose_body) {
  if (pose_body.cols() != 69) throw MakeError("TrajInputFeatures: pose_body has ", pose_body.cols(), " columns, expected 69");
  static const JointMat rest = RestJoints(DefaultBodyModel(), Eigen::VectorXd::Zero(0));
  Eigen::MatrixXd out(pose_body.rows(), 69);
  JointMat pose = JointMat::Zero();
  for (Eigen::Index t = 0; t < pose_body.rows(); ++t) {
    for (int j = 1; j < kNumJoints; ++j) pose.row(j) = pose_body.block<1, 3>(t, 3 * (j - 1));
    const JointMat J = ForwardKinematics(rest, kSmplParents, pose, Eigen::Vector3d::Zero());
    for (int j = 1; j < kNumJoints; ++j) out.block<1, 3>(t, 3 * (j - 1)) = J.row(j) - J.row(0);
  }
  return out;
}

std::vector<TrajSample> PredictTrajectoryFromFeatures(const TrajPredictor& predictor, const Eigen::MatrixXd& features,
                                                      const TrajPredictOptions& options) {
  const TrajPredConfig& c = predictor.config();
  if (features.cols() != kTrajFeatureDim && features.cols() != c.input_dim())
    throw MakeError("PredictTrajectory: features have ", features.cols(), " columns, expected ", kTrajFeatureDim,
                    c.visibility_input ? " (or 70 with the visibility column)" : "");
  if (features.rows() < 1) throw MakeError("PredictTrajectory: the motion has no frames");
  if (c.visibility_input && features.cols() == kTrajFeatureDim) {
    if (!options.visible.empty() && static_cast<Eigen::Index>(options.visible.size()) != features.rows())
      throw MakeError("PredictTrajectory: visibility has ", options.visible.size(), " frames, the motion ", features.rows());
    Eigen::MatrixXd f(features.rows(), c.input_dim());
    f.leftCols(kTrajFeatureDim) = features;
    for (Eigen::Index t = 0; t < features.rows(); ++t) f(t, kTrajFeatureDim) = options.visible.empty() || options.visible[t] ? 1.0 : 0.0;
    return PredictTrajectoryFromFeatures(predictor, f, options);
  }
  if (!options.prior_mean && options.num_samples < 1)
    throw MakeError("PredictTrajectory: num_samples ", options.num_samples, " must be at least 1");
  const int N = options.prior_mean ? 1 : options.num_samples;
  const int64_t T = features.rows();
  TrajPredNet& net = predictor.impl().net;
  torch::NoGradGuard no_grad;
  const torch::Tensor ctx = net->Context(ToTensor(features).unsqueeze(0));
  const TrajGaussian prior = net->Prior(ctx);
  torch::Tensor z = prior.mu.expand({N, c.latent});
  if (!options.prior_mean) {
    NormalStream rng(options.seed);
    std::vector<float> eps(static_cast<size_t>(N) * c.latent);
    for (float& e : eps) e = static_cast<float>(rng.Next());
    z = prior.mu + torch::exp(0.5 * prior.logvar) * torch::tensor(eps).view({N, c.latent});
  }
  const torch::Tensor out = net->Decode(z, ctx.expand({N, T, ctx.size(2)})).contiguous();

  std::vector<TrajSample> samples(N);
  const Mat3 Rz = rot::AxisAngleToMatrix(Vec3(0, 0, options.start_heading));
  const Vec3 start(options.start_x, options.start_y, 0);
  for (int i = 0; i < N; ++i) {
    const Eigen::MatrixXd o = ToEigen(out[i]);
    TrajSample& s = samples[i];
    if (c.ego) {
      s.ego = o;
      SetEgoStart(&s.ego, options.start_x, options.start_y, options.start_heading);
      EgoToGlobal(s.ego, &s.trans, &s.root_orient);
    } else {
      s.trans.resize(T, 3);
      s.root_orient.resize(T, 3);
      for (int64_t t = 0; t < T; ++t) {
        s.trans.row(t) = (Rz * o.block<1, 3>(t, 0).transpose() + start).transpose();
        const Mat3 R = Rz * rot::SixDToMatrix<double>(o.block<1, 6>(t, 3).transpose());
        s.root_orient.row(t) = rot::MatrixToAxisAngle(R).transpose();
      }
      s.ego = GlobalToEgo(s.trans, s.root_orient);
    }
  }
  return samples;
}

std::vector<TrajSample> PredictTrajectory(const TrajPredictor& predictor, const Eigen::MatrixXd& pose_body,
                                          const TrajPredictOptions& options) {
  return PredictTrajectoryFromFeatures(predictor, TrajInputFeatures(pose_body), options);
}

void SetTrajPredThreads(int threads) { torch::set_num_threads(std::max(1, threads)); }

}  // namespace glamr::nn

// The trajectory predictor's inference, torch-free: weights read by weights_reader.h into
// TrajPredEigenNet, and the prediction (PredictWith) on any TrajPredBackend. The network's
// LibTorch definition, the seeded constructor and Save are in trajpred_torch.cc.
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
#include "src/nn/trajpred_backend.h"

namespace glamr::nn {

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

TrajPredictor::TrajPredictor(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
TrajPredictor TrajPredictor::None() { return TrajPredictor(std::unique_ptr<Impl>()); }
TrajPredictor::~TrajPredictor() = default;
TrajPredictor::TrajPredictor(TrajPredictor&&) noexcept = default;
TrajPredictor& TrajPredictor::operator=(TrajPredictor&&) noexcept = default;

const TrajPredConfig& TrajPredictor::config() const {
  static const TrajPredConfig none;
  return impl_ ? impl_->config : none;
}
const std::string& TrajPredictor::metadata() const {
  static const std::string none;
  return impl_ ? impl_->metadata : none;
}

int64_t TrajPredictor::num_parameters() const {
  int64_t n = 0;
  if (impl_)
    for (const NamedTensor& t : impl_->tensors) n += t.numel();
  return n;
}

TrajPredictor TrajPredictor::Load(const std::string& path) {
  WeightsFileContents f = ReadWeightsFileNoTorch(path);
  if (f.format != kTrajPredFormat)
    throw MakeError(path, ": not a trajectory-predictor checkpoint (field 'format' is not '", kTrajPredFormat, "')");
  const TrajPredConfig config = TrajPredConfigFromJson(f.config, path);
  VerifyWeightsFileChecksum(f, path);
  return TrajPredictor(std::make_unique<Impl>(config, std::move(f.tensors), std::move(f.metadata), path));
}

// ---------------------------------------------------------------------------------------------
// The network in Eigen (what TrajPredNetImpl in trajpred_torch.cc computes).

TrajPredEigenNet::TrajPredEigenNet(const TrajPredConfig& c, const NamedTensors& tensors, const std::string& path) : config_(c) {
  CheckTrajPredConfig(c);
  const TensorSource src(tensors, path);
  const int D = c.output_dim(), H2 = 2 * c.lstm_hidden;
  ctx1_.Load(src, "context_mlp.0", c.input_dim(), c.mlp_hidden1);
  ctx2_.Load(src, "context_mlp.2", c.mlp_hidden1, c.mlp_hidden2);
  lstm_.Load(src, "context_lstm", c.mlp_hidden2, c.lstm_hidden, c.lstm_layers);
  prior_mlp_.Load(src, "prior_mlp.0", H2, c.posterior_hidden);
  prior_out_.Load(src, "prior_out", c.posterior_hidden, 2 * c.latent);
  dec1_.Load(src, "decoder.0", c.latent + H2, c.dec_hidden1);
  dec2_.Load(src, "decoder.2", c.dec_hidden1, c.dec_hidden2);
  dec3_.Load(src, "decoder.4", c.dec_hidden2, D);
  out_scale_ = src.Vector("out_scale", D);
  out_offset_ = src.Vector("out_offset", D);
}

MatF TrajPredEigenNet::Context(const MatF& features) const {
  if (features.cols() != config_.input_dim())
    throw MakeError("TrajPredEigenNet::Context: ", features.cols(), " features, expected ", config_.input_dim());
  MatF h = ctx1_.Forward(features);
  ReluInPlace(&h);
  h = ctx2_.Forward(h);
  ReluInPlace(&h);
  return lstm_.Forward(h);
}

void TrajPredEigenNet::Prior(const MatF& context, MatF* mu, MatF* logvar) const {
  MatF h = prior_mlp_.Forward(MatF(context.colwise().mean()));
  ReluInPlace(&h);
  const MatF p = prior_out_.Forward(h);
  *mu = p.leftCols(config_.latent);
  *logvar = p.rightCols(config_.latent);
}

MatF TrajPredEigenNet::Decode(const MatF& z, const MatF& context) const {
  const Eigen::Index N = z.rows(), T = context.rows(), L = config_.latent;
  MatF in(N * T, L + context.cols());
  for (Eigen::Index n = 0; n < N; ++n) {
    in.block(n * T, 0, T, L).rowwise() = z.row(n);
    in.block(n * T, L, T, context.cols()) = context;
  }
  MatF h = dec1_.Forward(in);
  ReluInPlace(&h);
  h = dec2_.Forward(h);
  ReluInPlace(&h);
  MatF out = dec3_.Forward(h);
  for (Eigen::Index r = 0; r < out.rows(); ++r) out.row(r) = out.row(r).cwiseProduct(out_scale_) + out_offset_;
  return out;
}

// ---------------------------------------------------------------------------------------------
// Inference.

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
  if (!predictor.has_weights()) throw MakeError("PredictTrajectory: the predictor has no weights (TrajPredictor::None)");
  return PredictWith(predictor.impl().net, features, options);
}

std::vector<TrajSample> PredictWith(const TrajPredBackend& net, const Eigen::MatrixXd& features, const TrajPredictOptions& options) {
  const TrajPredConfig& c = net.config();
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
    return PredictWith(net, f, options);
  }
  if (!options.prior_mean && options.num_samples < 1)
    throw MakeError("PredictTrajectory: num_samples ", options.num_samples, " must be at least 1");
  const int N = options.prior_mean ? 1 : options.num_samples;
  const int64_t T = features.rows();
  const MatF ctx = net.Context(features.cast<float>());
  MatF mu, logvar;
  net.Prior(ctx, &mu, &logvar);
  MatF z = mu.replicate(N, 1);
  if (!options.prior_mean) {
    NormalStream rng(options.seed);
    MatF eps(N, c.latent);
    for (int i = 0; i < N; ++i)
      for (int k = 0; k < c.latent; ++k) eps(i, k) = static_cast<float>(rng.Next());
    const RowF sigma = (0.5f * logvar).array().exp().matrix();
    for (int i = 0; i < N; ++i) z.row(i) = mu + sigma.cwiseProduct(eps.row(i));
  }
  const MatF out = net.Decode(z, ctx);  // N * T rows

  std::vector<TrajSample> samples(N);
  const Mat3 Rz = rot::AxisAngleToMatrix(Vec3(0, 0, options.start_heading));
  const Vec3 start(options.start_x, options.start_y, 0);
  for (int i = 0; i < N; ++i) {
    const Eigen::MatrixXd o = out.middleRows(static_cast<Eigen::Index>(i) * T, T).cast<double>();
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

}  // namespace glamr::nn

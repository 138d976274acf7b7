// The trajectory predictor's network as the inference logic (PredictTrajectoryFromFeatures)
// sees it, with two implementations: TrajPredEigenNet (torch-free, what TrajPredictor holds)
// and the LibTorch network (TorchTrajPredBackend in trajpred_net.h, for tests against torch).
// Internal to src/nn; torch-free.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "src/nn/eigen_layers.h"
#include "src/nn/trajpred.h"

namespace glamr::nn {

constexpr int kTrajFeatureDim = 69;

class TrajPredBackend {
 public:
  virtual ~TrajPredBackend() = default;
  virtual const TrajPredConfig& config() const = 0;
  // One motion's features (T x input_dim) -> context T x 2H.
  virtual MatF Context(const MatF& features) const = 0;
  // p(z | C): mu and log-variance, 1 x latent each.
  virtual void Prior(const MatF& context, MatF* mu, MatF* logvar) const = 0;
  // z (N x latent) with the context -> N * T rows of the output (psi, or [xyz, 6D] for no-ego).
  virtual MatF Decode(const MatF& z, const MatF& context) const = 0;
};

class TrajPredEigenNet : public TrajPredBackend {
 public:
  TrajPredEigenNet(const TrajPredConfig& config, const NamedTensors& tensors, const std::string& path);
  const TrajPredConfig& config() const override { return config_; }
  MatF Context(const MatF& features) const override;
  void Prior(const MatF& context, MatF* mu, MatF* logvar) const override;
  MatF Decode(const MatF& z, const MatF& context) const override;

 private:
  TrajPredConfig config_;
  LinearF ctx1_, ctx2_;
  BiLstmF lstm_;
  LinearF prior_mlp_, prior_out_;
  LinearF dec1_, dec2_, dec3_;
  RowF out_scale_, out_offset_;
};

// PredictTrajectoryFromFeatures (trajpred.h) on any backend: the one implementation.
std::vector<TrajSample> PredictWith(const TrajPredBackend& net, const Eigen::MatrixXd& features, const TrajPredictOptions& options);

void CheckTrajPredConfig(const TrajPredConfig& config);
std::string TrajPredConfigToJson(const TrajPredConfig& config);
TrajPredConfig TrajPredConfigFromJson(const std::string& text, const std::string& where);

inline constexpr const char* kTrajPredFormat = "glamr-trajpred-v1";

struct TrajPredictor::Impl {
  // Checks every tensor's name and shape (errors name `path`).
  Impl(const TrajPredConfig& c, NamedTensors t, std::string meta, const std::string& path)
      : config(c), metadata(std::move(meta)), tensors(std::move(t)), net(c, tensors, path) {}
  TrajPredConfig config;
  std::string metadata;
  NamedTensors tensors;  // module order, as in the weights file
  TrajPredEigenNet net;
};

}  // namespace glamr::nn

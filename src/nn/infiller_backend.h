// The infiller's network as the inference logic (Infill) sees it, with two implementations:
// InfillerEigenNet (torch-free, what Infiller holds and `glamr run` uses) and the LibTorch
// network (TorchInfillerBackend in infiller_net.h, for tests against torch and for validation
// during training). Internal to src/nn; torch-free.
//
// Windows of N samples are row-major float matrices of N * W rows, sample-major (eigen_layers.h).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "src/nn/eigen_layers.h"
#include "src/nn/infiller.h"

namespace glamr::nn {

constexpr int kBodyJoints = 23;
constexpr int kPose6D = 6 * kBodyJoints;  // 138

// The context encoder's output for N windows: memory N * (W + 1) rows of d_model (the summary
// token first in each window) and its key-padding flags (true = ignored).
struct InfillerMemory {
  MatF memory;
  std::vector<char> ignored;
  int n = 0;
};

class InfillerBackend {
 public:
  virtual ~InfillerBackend() = default;
  virtual const InfillerConfig& config() const = 0;
  // pose6d: N * W rows of 138; visible: N * W flags.
  virtual InfillerMemory EncodeContext(const MatF& pose6d, const std::vector<char>& visible, int N) const = 0;
  // p(z | C): mu and log-variance (clamped to [-12, 8]) of each of the config's prior_modes M
  // modes, N * M x latent each, row n * M + mode.
  virtual void Prior(const InfillerMemory& memory, MatF* mu, MatF* logvar) const = 0;
  // Only mode modes[n] of window n (N entries in [0, M)): N x latent each, row n. What
  // inference needs, one Gaussian per sample; the default picks the rows of the all-modes Prior.
  virtual void PriorOfModes(const InfillerMemory& memory, const std::vector<int>& modes, MatF* mu, MatF* logvar) const;
  // z: N x latent -> N * W rows of 138 (6D pose).
  virtual MatF Decode(const MatF& z, const InfillerMemory& memory) const = 0;
};

// The infiller's network in Eigen, read from a weights file's tensors.
class InfillerEigenNet : public InfillerBackend {
 public:
  InfillerEigenNet(const InfillerConfig& config, const NamedTensors& tensors, const std::string& path);
  const InfillerConfig& config() const override { return config_; }
  InfillerMemory EncodeContext(const MatF& pose6d, const std::vector<char>& visible, int N) const override;
  void Prior(const InfillerMemory& memory, MatF* mu, MatF* logvar) const override;
  // Runs the prior layers on the wanted mode's tokens only (no copy of the memory per mode).
  void PriorOfModes(const InfillerMemory& memory, const std::vector<int>& modes, MatF* mu, MatF* logvar) const override;
  MatF Decode(const MatF& z, const InfillerMemory& memory) const override;

 private:
  // The prior layers on sequence s = the tokens of mode token_mode[s] attending memory window s.
  void PriorOfTokens(const InfillerMemory& memory, const std::vector<int>& token_mode, MatF* mu, MatF* logvar) const;
  MatF RunStack(const std::vector<DecoderLayerF>& stack, MatF x, int N, int L, const InfillerMemory& m) const;

  InfillerConfig config_;
  MatF time_codes_;  // W x d
  LinearF context_in_, decoder_in_;
  MatF summary_token_, prior_tokens_;  // 1 x d, 2 x d
  std::vector<EncoderLayerF> encoder_;
  std::vector<DecoderLayerF> prior_, decoder_;
  LinearF prior_mu_, prior_logvar_;
  LinearF head1_, head2_, head3_;
};

// The frame-index codes of frames 0..W-1 (W x d), as the torch network computes them.
MatF InfillerTimeCodes(int W, int d);

// Infill (infiller.h) on any backend: the one implementation of the windows, samples, both
// passes and the blend.
InfillResult InfillWith(const InfillerBackend& net, const Eigen::MatrixXd& pose_body, const std::vector<bool>& visible,
                        const InfillOptions& options);

// Validates sizes; throws glamr::Error naming the offending field.
void CheckInfillerConfig(const InfillerConfig& config);
// JSON text of a configuration, and back (unknown or ill-typed fields throw naming `where`).
std::string InfillerConfigToJson(const InfillerConfig& config);
InfillerConfig InfillerConfigFromJson(const std::string& text, const std::string& where);

inline constexpr const char* kInfillerFormat = "glamr-infiller-v1";

struct Infiller::Impl {
  // Checks every tensor's name and shape (errors name `path`).
  Impl(const InfillerConfig& c, NamedTensors t, std::string meta, const std::string& path)
      : config(c), metadata(std::move(meta)), tensors(std::move(t)), net(c, tensors, path) {}
  InfillerConfig config;
  std::string metadata;
  NamedTensors tensors;  // module order, as in the weights file
  InfillerEigenNet net;
};

}  // namespace glamr::nn

#include "src/nn/convae.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "src/core/error.h"
#include "src/nn/convae_net.h"
#include "src/nn/infiller.h"  // CorrectGapBoundaries
#include "src/nn/infiller_net.h"  // kPose6D
#include "src/nn/nn_common.h"
#include "src/nn/nn_common_torch.h"

namespace glamr::nn {
namespace {

constexpr const char* kFormat = "glamr-convae-v1";

std::vector<std::pair<const char*, int ConvAeConfig::*>> ConfigFields() {
  return {{"channels", &ConvAeConfig::channels}, {"levels", &ConvAeConfig::levels},   {"kernel", &ConvAeConfig::kernel},
          {"context", &ConvAeConfig::context},   {"infill", &ConvAeConfig::infill},   {"lookahead", &ConvAeConfig::lookahead}};
}

}  // namespace

void CheckConvAeConfig(const ConvAeConfig& c) {
  if (c.channels < 1) throw MakeError("ConvAE config: channels ", c.channels, " must be >= 1");
  if (c.levels < 0 || c.levels > 6) throw MakeError("ConvAE config: levels ", c.levels, " must be in [0, 6]");
  if (c.kernel < 1 || c.kernel % 2 == 0) throw MakeError("ConvAE config: kernel ", c.kernel, " must be odd and >= 1");
  if (c.context < 0 || c.infill < 1 || c.lookahead < 0)
    throw MakeError("ConvAE config: context ", c.context, ", infill ", c.infill, ", lookahead ", c.lookahead,
                    " (need context >= 0, infill >= 1, lookahead >= 0)");
}

std::string ConvAeConfigToJson(const ConvAeConfig& c) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, field] : ConfigFields()) j[name] = c.*field;
  return j.dump();
}

ConvAeConfig ConvAeConfigFromJson(const std::string& text, const std::string& where) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw MakeError(where, ": ConvAE config is not JSON (", e.what(), ")");
  }
  if (!j.is_object()) throw MakeError(where, ": ConvAE config is not a JSON object");
  ConvAeConfig c;
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = false;
    for (const auto& [name, field] : ConfigFields())
      if (it.key() == name) {
        if (!it.value().is_number_integer()) throw MakeError(where, ": ConvAE config field '", name, "' is not an integer");
        c.*field = it.value().get<int>();
        known = true;
      }
    if (!known) throw MakeError(where, ": ConvAE config field '", it.key(), "' is unknown");
  }
  CheckConvAeConfig(c);
  return c;
}

ConvAeNetImpl::ConvAeNetImpl(const ConvAeConfig& c) : config_(c) {
  CheckConvAeConfig(c);
  const int C = c.channels, k = c.kernel, pad = k / 2;
  in_ = register_module("in", torch::nn::Conv1d(torch::nn::Conv1dOptions(kPose6D + 1, C, k).padding(pad)));
  down_ = register_module("down", torch::nn::ModuleList());
  up_ = register_module("up", torch::nn::ModuleList());
  for (int l = 0; l < c.levels; ++l) {
    down_->push_back(torch::nn::Conv1d(torch::nn::Conv1dOptions(C, C, k).stride(2).padding(pad)));
    up_->push_back(torch::nn::Conv1d(torch::nn::Conv1dOptions(C, C, k).padding(pad)));
  }
  out_ = register_module("out", torch::nn::Conv1d(torch::nn::Conv1dOptions(C, kPose6D, k).padding(pad)));
  // Start from the rest pose (identity rotations) at occluded frames, small weights on top.
  torch::NoGradGuard no_grad;
  out_->weight.mul_(0.1);
  out_->bias.copy_(torch::tensor({1.f, 0.f, 0.f, 0.f, 1.f, 0.f}).repeat({kBodyJoints}));
}

torch::Tensor ConvAeNetImpl::Forward(const torch::Tensor& pose6d, const torch::Tensor& visible) {
  namespace F = torch::nn::functional;
  const torch::Tensor vis = visible.to(torch::kFloat32);                  // (B, W)
  const torch::Tensor x0 = pose6d.permute({1, 2, 0}) * vis.unsqueeze(1);  // (B, 138, W), occluded frames zero
  torch::Tensor h = F::leaky_relu(in_->forward(torch::cat({x0, vis.unsqueeze(1)}, 1)), F::LeakyReLUFuncOptions().negative_slope(0.1));
  std::vector<int64_t> lengths;
  for (size_t l = 0; l < down_->size(); ++l) {
    lengths.push_back(h.size(2));
    h = F::leaky_relu(down_[l]->as<torch::nn::Conv1d>()->forward(h), F::LeakyReLUFuncOptions().negative_slope(0.1));
  }
  for (size_t l = 0; l < up_->size(); ++l) {
    const int64_t len = lengths[lengths.size() - 1 - l];
    h = F::interpolate(h, F::InterpolateFuncOptions().size(std::vector<int64_t>{len}).mode(torch::kLinear).align_corners(false));
    h = F::leaky_relu(up_[l]->as<torch::nn::Conv1d>()->forward(h), F::LeakyReLUFuncOptions().negative_slope(0.1));
  }
  // Visible frames pass through (a residual): the convolutions learn the correction there
  // and the whole pose at occluded frames, where the input is zero.
  const torch::Tensor rest = torch::tensor({1.f, 0.f, 0.f, 0.f, 1.f, 0.f}).repeat({kBodyJoints}).view({1, kPose6D, 1});
  return (out_->forward(h) + (x0 - rest * vis.unsqueeze(1))).permute({2, 0, 1});  // (W, B, 138)
}

ConvAe::ConvAe(const ConvAeConfig& config, uint64_t seed) {
  CheckConvAeConfig(config);
  torch::manual_seed(seed);
  impl_ = std::make_unique<Impl>(config);
  impl_->net->eval();
}

ConvAe::~ConvAe() = default;
ConvAe::ConvAe(ConvAe&&) noexcept = default;
ConvAe& ConvAe::operator=(ConvAe&&) noexcept = default;

const ConvAeConfig& ConvAe::config() const { return impl_->config; }
const std::string& ConvAe::metadata() const { return impl_->metadata; }

int64_t ConvAe::num_parameters() const {
  int64_t n = 0;
  for (const auto& p : impl_->net->parameters()) n += p.numel();
  return n;
}

void ConvAe::Save(const std::string& path, const std::string& metadata) const {
  SaveWeightsFile(*impl_->net, kFormat, ConvAeConfigToJson(impl_->config), metadata, path);
  impl_->metadata = metadata;
}

ConvAe ConvAe::Load(const std::string& path) {
  return GuardedWeightsRead<ConvAe>(path, [&] {
    torch::serialize::InputArchive archive;
    const std::string config = OpenWeightsFile(path, kFormat, "a ConvAE checkpoint", &archive);
    ConvAe m(ConvAeConfigFromJson(config, path), 0);
    m.impl_->metadata = ReadWeightsFileModule(archive, kFormat, config, path, m.impl_->net.get());
    m.impl_->net->eval();
    return m;
  });
}

Eigen::MatrixXd InfillConvAe(const ConvAe& model, const Eigen::MatrixXd& pose_body, const std::vector<bool>& visible) {
  const ConvAeConfig& c = model.config();
  const int T = static_cast<int>(pose_body.rows());
  if (pose_body.cols() != 3 * kBodyJoints)
    throw MakeError("InfillConvAe: pose_body has ", pose_body.cols(), " columns, expected ", 3 * kBodyJoints);
  if (static_cast<int>(visible.size()) != T) throw MakeError("InfillConvAe: visible has ", visible.size(), " entries for ", T, " frames");
  if (T == 0 || std::all_of(visible.begin(), visible.end(), [](bool v) { return v; })) return pose_body;

  Eigen::MatrixXd clean = pose_body;
  for (int t = 0; t < T; ++t)
    if (!visible[t]) clean.row(t).setZero();
  const int W = c.window(), stride = c.infill;
  // filled: (T + W, 1, 138) so that the last window can run past the end; known: (1, T + W).
  torch::Tensor filled = torch::zeros({T + W, 1, kPose6D});
  filled.narrow(0, 0, T).copy_(ToTensor(AxisAngleRowsTo6D(clean)).unsqueeze(1));
  torch::Tensor known = torch::zeros({1, T + W}, torch::kBool);
  for (int t = 0; t < T; ++t)
    if (visible[t]) known.narrow(1, t, 1).fill_(true);
  std::vector<bool> done(visible.begin(), visible.end());
  torch::Tensor recon = torch::zeros({T, 1, kPose6D});  // the network's output at visible frames beside gaps

  torch::NoGradGuard no_grad;
  ConvAeNetImpl& net = *model.impl().net;
  net.eval();
  for (int w0 = 0;; w0 += stride) {
    const int lo = w0 == 0 ? 0 : w0 + c.context;
    const bool last = w0 + c.context + c.infill >= T;
    const int hi = last ? T : std::min(T, w0 + c.context + c.infill);
    if (lo >= T) break;
    bool any_missing = false;
    for (int t = lo; t < hi; ++t) any_missing |= !done[t];
    if (any_missing) {
      const torch::Tensor out = net.Forward(filled.narrow(0, w0, W), known.narrow(1, w0, W));  // (W, 1, 138)
      for (int t = lo; t < hi; ++t)
        if (!visible[t]) filled[t].copy_(out[t - w0]);
      for (int t = w0; t < std::min(T, w0 + W); ++t) {
        if (!visible[t]) continue;
        const bool next_to = (t + 1 < T && !visible[t + 1] && t + 1 >= lo && t + 1 < hi) ||
                             (t > 0 && !visible[t - 1] && t - 1 >= lo && t - 1 < hi);
        if (next_to) recon[t].copy_(out[t - w0]);
      }
    }
    for (int t = lo; t < hi; ++t) done[t] = true;
    known.narrow(1, lo, hi - lo).fill_(true);
    if (last) break;
  }
  Eigen::MatrixXd pose = SixDRowsToAxisAngle(ToEigen(filled.narrow(0, 0, T).select(1, 0)));
  const Eigen::MatrixXd rec = SixDRowsToAxisAngle(ToEigen(recon.select(1, 0)));
  for (int t = 0; t < T; ++t)
    if (visible[t]) pose.row(t) = rec.row(t);
  pose = CorrectGapBoundaries(pose, pose_body, visible);
  for (int t = 0; t < T; ++t)
    if (visible[t]) pose.row(t) = pose_body.row(t);
  return pose;
}

}  // namespace glamr::nn

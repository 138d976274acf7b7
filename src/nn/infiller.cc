#include "src/nn/infiller.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "src/core/checksum.h"
#include "src/core/error.h"
#include "src/core/mask.h"
#include "src/core/rotation.h"
#include "src/nn/infiller_net.h"
#include "src/nn/nn_common.h"
#include "src/nn/nn_common_torch.h"

namespace glamr::nn {
namespace {

constexpr const char* kFormat = "glamr-infiller-v1";

}  // namespace

Infiller::Infiller(const InfillerConfig& config, uint64_t seed) {
  CheckInfillerConfig(config);
  torch::manual_seed(seed);
  impl_ = std::make_unique<Impl>(config);
  impl_->net->eval();
}

Infiller::~Infiller() = default;
Infiller::Infiller(Infiller&&) noexcept = default;
Infiller& Infiller::operator=(Infiller&&) noexcept = default;

const InfillerConfig& Infiller::config() const { return impl_->config; }
const std::string& Infiller::metadata() const { return impl_->metadata; }

int64_t Infiller::num_parameters() const {
  int64_t n = 0;
  for (const auto& p : impl_->net->parameters()) n += p.numel();
  return n;
}

void Infiller::Save(const std::string& path, const std::string& metadata) const {
  SaveWeightsFile(*impl_->net, kFormat, InfillerConfigToJson(impl_->config), metadata, path);
  impl_->metadata = metadata;
}

Infiller Infiller::Load(const std::string& path) {
  return GuardedWeightsRead<Infiller>(path, [&] {
    torch::serialize::InputArchive archive;
    const std::string config = OpenWeightsFile(path, kFormat, "an infiller checkpoint", &archive);
    Infiller inf(InfillerConfigFromJson(config, path), 0);
    inf.impl_->metadata = ReadWeightsFileModule(archive, kFormat, config, path, inf.impl_->net.get());
    inf.impl_->net->eval();
    return inf;
  });
}

Eigen::MatrixXd CorrectGapBoundaries(const Eigen::MatrixXd& net, const Eigen::MatrixXd& kept, const std::vector<bool>& visible) {
  const int T = static_cast<int>(visible.size());
  if (net.rows() != T || kept.rows() != T || net.cols() != kept.cols() || net.cols() % 3 != 0)
    throw MakeError("CorrectGapBoundaries: net ", net.rows(), " x ", net.cols(), ", kept ", kept.rows(), " x ", kept.cols(), ", ", T,
                    " visibility flags");
  const int J = static_cast<int>(net.cols() / 3);
  Eigen::MatrixXd out = net;
  auto delta = [&](int t, int j) {
    const Mat3 Rk = rot::AxisAngleToMatrix<double>(kept.block<1, 3>(t, 3 * j).transpose());
    const Mat3 Rn = rot::AxisAngleToMatrix<double>(net.block<1, 3>(t, 3 * j).transpose());
    return rot::MatrixToQuat<double>(Mat3(Rk * Rn.transpose()));
  };
  for (const auto& [a, b] : FalseRuns(visible)) {
    const int L = a - 1, R = b < T ? b : -1;
    if (L < 0 && R < 0) continue;
    for (int j = 0; j < J; ++j) {
      const Quat qL = L >= 0 ? delta(L, j) : delta(R, j);
      const Quat qR = R >= 0 ? delta(R, j) : qL;
      for (int t = a; t < b; ++t) {
        const double u = L >= 0 && R >= 0 ? static_cast<double>(t - L) / (R - L) : 0.0;
        const Mat3 D = rot::QuatToMatrix<double>(rot::Slerp<double>(qL, qR, u));
        const Mat3 Rn = rot::AxisAngleToMatrix<double>(net.block<1, 3>(t, 3 * j).transpose());
        out.block<1, 3>(t, 3 * j) = rot::MatrixToAxisAngle<double>(Mat3(D * Rn)).transpose();
      }
    }
  }
  return out;
}

namespace {

// Blends the forward pass into the (already un-reversed) reversed pass across every gap; a gap
// at the start takes the reversed pass, one at the end the forward pass. Between two visible
// frames, the reversed pass's weight u(t) rises linearly from 0 at the visible frame before
// the gap to 1 at the one after it (kLinear, and short gaps), or from 0 to 1 over blend_frames
// frames centred on the best-matching frame (kBestMatch, InfillOptions).
Eigen::MatrixXd BlendPasses(const Eigen::MatrixXd& fwd, const Eigen::MatrixXd& bwd, const std::vector<bool>& visible,
                            const InfillOptions& o) {
  const int T = static_cast<int>(visible.size());
  Eigen::MatrixXd out = fwd;
  for (const auto& [a, b] : FalseRuns(visible)) {
    const int L = a - 1, R = b < T ? b : -1;
    // Both passes as quaternions, once per gap frame and joint.
    std::vector<Quat> qf(static_cast<size_t>(b - a) * kBodyJoints), qb(qf.size());
    for (int t = a; t < b; ++t)
      for (int j = 0; j < kBodyJoints; ++j) {
        const size_t k = static_cast<size_t>(t - a) * kBodyJoints + j;
        qf[k] = rot::AxisAngleToQuat<double>(fwd.block<1, 3>(t, 3 * j).transpose());
        qb[k] = rot::AxisAngleToQuat<double>(bwd.block<1, 3>(t, 3 * j).transpose());
      }
    const bool best_match = o.blend == InfillOptions::Blend::kBestMatch && L >= 0 && R >= 0 && b - a > 2 * o.blend_frames;
    double centre = 0, half = 0;
    if (best_match) {
      const int len = b - a;
      double best = std::numeric_limits<double>::infinity();
      for (int t = a + len / 4; t < b - len / 4; ++t) {
        double d = 0;  // summed joint rotation angle between the passes
        for (int j = 0; j < kBodyJoints; ++j) {
          const size_t k = static_cast<size_t>(t - a) * kBodyJoints + j;
          d += 2.0 * std::acos(std::min(1.0, std::abs(qf[k].dot(qb[k]))));
        }
        if (d < best) best = d, centre = t;
      }
      half = 0.5 * o.blend_frames;
    }
    for (int t = a; t < b; ++t) {
      double u;
      if (best_match)
        u = std::clamp((t - (centre - half)) / (2.0 * half), 0.0, 1.0);
      else
        u = L >= 0 && R >= 0 ? static_cast<double>(t - L) / (R - L) : (R >= 0 ? 1.0 : 0.0);
      if (u == 0.0) continue;
      if (u == 1.0) {
        out.row(t) = bwd.row(t);
        continue;
      }
      for (int j = 0; j < kBodyJoints; ++j) {
        const size_t k = static_cast<size_t>(t - a) * kBodyJoints + j;
        out.block<1, 3>(t, 3 * j) = rot::QuatToAxisAngle<double>(rot::Slerp<double>(qf[k], qb[k], u)).transpose();
      }
    }
  }
  return out;
}

}  // namespace

InfillResult Infill(const Infiller& infiller, const Eigen::MatrixXd& pose_body, const std::vector<bool>& visible,
                    const InfillOptions& options) {
  const InfillerConfig& c = infiller.config();
  const int T = static_cast<int>(pose_body.rows());
  if (pose_body.cols() != 3 * kBodyJoints)
    throw MakeError("Infill: pose_body has ", pose_body.cols(), " columns, expected ", 3 * kBodyJoints);
  if (static_cast<int>(visible.size()) != T)
    throw MakeError("Infill: visible has ", visible.size(), " entries for ", T, " frames");
  if (!(options.temperature >= 0)) throw MakeError("Infill: temperature ", options.temperature, " must be >= 0");
  if (options.blend_frames < 1) throw MakeError("Infill: blend_frames ", options.blend_frames, " must be at least 1");
  if (options.num_samples < 1 && !options.prior_mean)
    throw MakeError("Infill: num_samples ", options.num_samples, " must be at least 1");
  const int N = options.prior_mean ? 1 : options.num_samples;
  InfillResult result;
  if (T == 0) {
    result.samples.assign(N, Eigen::MatrixXd(0, pose_body.cols()));
    return result;
  }
  if (options.bidirectional) {
    InfillOptions one = options;
    one.bidirectional = false;
    InfillResult fwd = Infill(infiller, pose_body, visible, one);
    one.seed = options.seed + kReverseSeedOffset;
    const Eigen::MatrixXd rev_pose = pose_body.colwise().reverse();
    const std::vector<bool> rev_vis(visible.rbegin(), visible.rend());
    InfillResult bwd = Infill(infiller, rev_pose, rev_vis, one);
    result.windows_run = fwd.windows_run + bwd.windows_run;
    for (int i = 0; i < N; ++i)
      result.samples.push_back(BlendPasses(fwd.samples[i], bwd.samples[i].colwise().reverse(), visible, options));
    return result;
  }

  // Occluded rows are replaced by zeros before anything reads them.
  Eigen::MatrixXd clean = pose_body;
  for (int t = 0; t < T; ++t)
    if (!visible[t]) clean.row(t).setZero();
  const torch::Tensor raw6d = ToTensor(AxisAngleRowsTo6D(clean));  // (T, 138)

  const int W = c.window(), stride = c.infill;
  // filled: (T + W, N, 138) so that the last window can run past the end; known: (N, T + W).
  torch::Tensor filled = torch::zeros({T + W, N, kPose6D});
  filled.narrow(0, 0, T).copy_(raw6d.unsqueeze(1).expand({T, N, kPose6D}));
  torch::Tensor known = torch::zeros({N, T + W}, torch::kBool);
  for (int t = 0; t < T; ++t)
    if (visible[t]) known.narrow(1, t, 1).fill_(true);
  std::vector<bool> done(visible.begin(), visible.end());
  torch::Tensor recon = torch::zeros({T, N, kPose6D});  // network output at visible frames beside gaps

  std::vector<NormalStream> noise;
  for (int i = 0; i < N; ++i) noise.emplace_back(options.seed + static_cast<uint64_t>(i) * 0x9E3779B97F4A7C15ULL);

  torch::NoGradGuard no_grad;
  InfillerNetImpl& net = *infiller.impl().net;
  net.eval();
  for (int w0 = 0;; w0 += stride) {
    // Frames this window writes: its infill span, plus its context for the first window
    // and everything to the end for the last.
    const int lo = w0 == 0 ? 0 : w0 + c.context;
    int hi = std::min(T, w0 + c.context + c.infill);
    const bool last = w0 + c.context + c.infill >= T;
    if (last) hi = T;
    if (lo >= T) break;
    bool any_missing = false;
    for (int t = lo; t < hi; ++t) any_missing |= !done[t];
    if (any_missing) {
      const torch::Tensor x = filled.narrow(0, w0, W);
      const torch::Tensor vis = known.narrow(1, w0, W);
      auto [memory, mask] = net.EncodeContext(x, vis);
      GaussianParams prior = net.Prior(memory, mask);
      torch::Tensor z = prior.mu;
      if (!options.prior_mean) {
        torch::Tensor eps = torch::empty({N, c.latent});
        float* e = eps.data_ptr<float>();
        for (int i = 0; i < N; ++i)
          for (int k = 0; k < c.latent; ++k) e[i * c.latent + k] = static_cast<float>(noise[i].Next());
        z = prior.mu + static_cast<float>(options.temperature) * torch::exp(0.5 * prior.logvar) * eps;
      }
      const torch::Tensor out = net.Decode(z, memory, mask);  // (W, N, 138)
      for (int t = lo; t < hi; ++t) {
        if (options.keep_visible && visible[t]) continue;
        filled[t].copy_(out[t - w0]);
      }
      // The reconstruction of the visible frames next to the gap frames this window wrote.
      for (int t = w0; t < std::min(T, w0 + W); ++t) {
        if (!visible[t]) continue;
        const bool next_to = (t + 1 < T && !visible[t + 1] && t + 1 >= lo && t + 1 < hi) ||
                             (t > 0 && !visible[t - 1] && t - 1 >= lo && t - 1 < hi);
        if (next_to) recon[t].copy_(out[t - w0]);
      }
      ++result.windows_run;
    }
    for (int t = lo; t < hi; ++t) done[t] = true;
    known.narrow(1, lo, hi - lo).fill_(true);
    if (last) break;
  }

  const bool correct = options.boundary_correction && options.keep_visible;
  for (int i = 0; i < N; ++i) {
    Eigen::MatrixXd pose = SixDRowsToAxisAngle(ToEigen(filled.narrow(0, 0, T).select(1, i)));
    if (correct) {
      const Eigen::MatrixXd rec = SixDRowsToAxisAngle(ToEigen(recon.select(1, i)));
      for (int t = 0; t < T; ++t)
        if (visible[t]) pose.row(t) = rec.row(t);
      pose = CorrectGapBoundaries(pose, pose_body, visible);
    }
    for (int t = 0; t < T; ++t)
      if (visible[t] && options.keep_visible) pose.row(t) = pose_body.row(t);
    result.samples.push_back(std::move(pose));
  }
  return result;
}

}  // namespace glamr::nn

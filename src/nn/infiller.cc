// The infiller's inference, torch-free: weights read by weights_reader.h into InfillerEigenNet,
// and the windowed, two-pass infilling (InfillWith) on any InfillerBackend. The seeded
// constructor and Save (LibTorch) are in infiller_torch.cc.
#include "src/nn/infiller.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "src/core/error.h"
#include "src/core/mask.h"
#include "src/core/rotation.h"
#include "src/nn/infiller_backend.h"
#include "src/nn/nn_common.h"

namespace glamr::nn {

Infiller::Infiller(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Infiller::~Infiller() = default;
Infiller::Infiller(Infiller&&) noexcept = default;
Infiller& Infiller::operator=(Infiller&&) noexcept = default;

const InfillerConfig& Infiller::config() const { return impl_->config; }
const std::string& Infiller::metadata() const { return impl_->metadata; }

int64_t Infiller::num_parameters() const {
  int64_t n = 0;
  for (const NamedTensor& t : impl_->tensors) n += t.numel();
  return n;
}

Infiller Infiller::Load(const std::string& path) {
  WeightsFileContents f = ReadWeightsFileNoTorch(path);
  if (f.format != kInfillerFormat) throw MakeError(path, ": not an infiller checkpoint (field 'format' is not '", kInfillerFormat, "')");
  const InfillerConfig config = InfillerConfigFromJson(f.config, path);
  VerifyWeightsFileChecksum(f, path);
  return Infiller(std::make_unique<Impl>(config, std::move(f.tensors), std::move(f.metadata), path));
}

// ---------------------------------------------------------------------------------------------
// The network in Eigen (what InfillerNetImpl in infiller_net.cc computes in eval mode).

MatF InfillerTimeCodes(int W, int d) {
  // As FrameIndexCode: float32 frequencies exp(k * (-2 ln 10000 / d)), interleaved sin/cos.
  MatF tc(W, d);
  const float step = static_cast<float>(-2.0 * std::log(10000.0) / static_cast<double>(d));
  for (int k = 0; k < d / 2; ++k) {
    const float w = std::exp(static_cast<float>(k) * step);
    for (int t = 0; t < W; ++t) {
      const float a = static_cast<float>(t) * w;
      tc(t, 2 * k) = std::sin(a);
      tc(t, 2 * k + 1) = std::cos(a);
    }
  }
  return tc;
}

InfillerEigenNet::InfillerEigenNet(const InfillerConfig& c, const NamedTensors& tensors, const std::string& path) : config_(c) {
  CheckInfillerConfig(c);
  const TensorSource src(tensors, path);
  const int64_t d = c.d_model;
  time_codes_ = InfillerTimeCodes(c.window(), c.d_model);
  context_in_.Load(src, "context_in", kPose6D + d, d);
  decoder_in_.Load(src, "decoder_in", c.latent + d, d);
  summary_token_ = src.Reshaped("summary_token", {1, 1, d}, 1, d);
  prior_tokens_ = src.Reshaped("prior_tokens", {2, c.prior_modes, d}, 2 * c.prior_modes, d);  // row = token * M + mode
  encoder_.resize(c.encoder_layers);
  for (int i = 0; i < c.encoder_layers; ++i) encoder_[i].Load(src, "encoder." + std::to_string(i), d, c.heads, c.feedforward);
  prior_.resize(c.prior_layers);
  for (int i = 0; i < c.prior_layers; ++i) prior_[i].Load(src, "prior." + std::to_string(i), d, c.heads, c.feedforward);
  decoder_.resize(c.decoder_layers);
  for (int i = 0; i < c.decoder_layers; ++i) decoder_[i].Load(src, "decoder." + std::to_string(i), d, c.heads, c.feedforward);
  prior_mu_.Load(src, "prior_mu", d, c.latent);
  prior_logvar_.Load(src, "prior_logvar", d, c.latent);
  head1_.Load(src, "head.0", d, c.mlp_hidden1);
  head2_.Load(src, "head.2", c.mlp_hidden1, c.mlp_hidden2);
  head3_.Load(src, "head.4", c.mlp_hidden2, kPose6D);
}

InfillerMemory InfillerEigenNet::EncodeContext(const MatF& pose6d, const std::vector<char>& visible, int N) const {
  const int W = static_cast<int>(pose6d.rows()) / std::max(N, 1), d = config_.d_model;
  if (pose6d.rows() != static_cast<Eigen::Index>(N) * W || pose6d.cols() != kPose6D || static_cast<Eigen::Index>(visible.size()) != pose6d.rows())
    throw MakeError("InfillerEigenNet::EncodeContext: ", pose6d.rows(), " x ", pose6d.cols(), " input, ", visible.size(), " flags, ", N,
                    " samples");
  MatF in(pose6d.rows(), kPose6D + d);
  for (int n = 0; n < N; ++n)
    for (int t = 0; t < W; ++t) {
      const Eigen::Index r = static_cast<Eigen::Index>(n) * W + t;
      if (visible[r]) in.row(r).head(kPose6D) = pose6d.row(r);
      else in.row(r).head(kPose6D).setZero();  // occluded frames are zeroed as well as masked
      in.row(r).tail(d) = time_codes_.row(t).head(d);
    }
  MatF h0 = context_in_.Forward(in);
  InfillerMemory m;
  m.n = N;
  m.memory.resize(static_cast<Eigen::Index>(N) * (W + 1), d);
  m.ignored.assign(static_cast<size_t>(N) * (W + 1), 0);
  for (int n = 0; n < N; ++n) {
    m.memory.row(static_cast<Eigen::Index>(n) * (W + 1)) = summary_token_;
    for (int t = 0; t < W; ++t) {
      const Eigen::Index r = static_cast<Eigen::Index>(n) * W + t;
      m.memory.row(static_cast<Eigen::Index>(n) * (W + 1) + 1 + t) = h0.row(r) + time_codes_.row(t);
      m.ignored[static_cast<size_t>(n) * (W + 1) + 1 + t] = !visible[r];
    }
  }
  for (const EncoderLayerF& layer : encoder_) m.memory = layer.Forward(m.memory, N, W + 1, m.ignored);
  return m;
}

namespace {
void CheckModes(const std::vector<int>& modes, int N, int M) {
  if (static_cast<int>(modes.size()) != N) throw MakeError("InfillerBackend::PriorOfModes: ", modes.size(), " modes for ", N, " windows");
  for (int k : modes)
    if (k < 0 || k >= M) throw MakeError("InfillerBackend::PriorOfModes: mode ", k, " of a prior with ", M, " modes");
}
}  // namespace

MatF InfillerEigenNet::RunStack(const std::vector<DecoderLayerF>& stack, MatF x, int N, int L, const InfillerMemory& m) const {
  const int Lm = static_cast<int>(m.memory.rows()) / N;
  for (const DecoderLayerF& layer : stack) x = layer.Forward(x, N, L, m.memory, Lm, m.ignored);
  return x;
}

void InfillerEigenNet::PriorOfTokens(const InfillerMemory& m, const std::vector<int>& token_mode, MatF* mu, MatF* logvar) const {
  const int S = static_cast<int>(token_mode.size()), M = config_.prior_modes;
  MatF x(2 * S, config_.d_model);
  for (int s = 0; s < S; ++s) x.row(2 * s) = prior_tokens_.row(token_mode[s]), x.row(2 * s + 1) = prior_tokens_.row(M + token_mode[s]);
  x = RunStack(prior_, std::move(x), S, 2, m);
  MatF first(S, config_.d_model), second(S, config_.d_model);
  for (int s = 0; s < S; ++s) first.row(s) = x.row(2 * s), second.row(s) = x.row(2 * s + 1);
  *mu = prior_mu_.Forward(first);
  *logvar = prior_logvar_.Forward(second).cwiseMax(-12.0f).cwiseMin(8.0f);
}

void InfillerEigenNet::Prior(const InfillerMemory& m, MatF* mu, MatF* logvar) const {
  const int N = m.n, M = config_.prior_modes, NM = N * M;
  std::vector<int> token_mode(static_cast<size_t>(NM));
  for (int s = 0; s < NM; ++s) token_mode[s] = s % M;
  if (M == 1) return PriorOfTokens(m, token_mode, mu, logvar);
  // Each mode's two tokens attend their window's context on their own: N * M sequences of 2,
  // sequence n * M + mode, the memory of window n repeated for each mode.
  const Eigen::Index Lm = m.memory.rows() / N;
  InfillerMemory rep;
  rep.n = NM;
  rep.memory.resize(static_cast<Eigen::Index>(NM) * Lm, m.memory.cols());
  rep.ignored.resize(static_cast<size_t>(NM) * static_cast<size_t>(Lm));
  for (int n = 0; n < N; ++n)
    for (int k = 0; k < M; ++k) {
      const int s = n * M + k;
      rep.memory.middleRows(s * Lm, Lm) = m.memory.middleRows(n * Lm, Lm);
      std::copy(m.ignored.begin() + n * Lm, m.ignored.begin() + (n + 1) * Lm, rep.ignored.begin() + s * Lm);
    }
  PriorOfTokens(rep, token_mode, mu, logvar);
}

void InfillerEigenNet::PriorOfModes(const InfillerMemory& m, const std::vector<int>& modes, MatF* mu, MatF* logvar) const {
  CheckModes(modes, m.n, config_.prior_modes);
  PriorOfTokens(m, modes, mu, logvar);
}

void InfillerBackend::PriorOfModes(const InfillerMemory& m, const std::vector<int>& modes, MatF* mu, MatF* logvar) const {
  const int M = config().prior_modes;
  CheckModes(modes, m.n, M);
  MatF mu_all, logvar_all;
  Prior(m, &mu_all, &logvar_all);
  mu->resize(m.n, mu_all.cols());
  logvar->resize(m.n, logvar_all.cols());
  for (int n = 0; n < m.n; ++n) mu->row(n) = mu_all.row(n * M + modes[n]), logvar->row(n) = logvar_all.row(n * M + modes[n]);
}

MatF InfillerEigenNet::Decode(const MatF& z, const InfillerMemory& m) const {
  const int N = static_cast<int>(z.rows()), W = config_.window(), d = config_.d_model;
  if (z.cols() != config_.latent || N != m.n) throw MakeError("InfillerEigenNet::Decode: z is ", z.rows(), " x ", z.cols());
  MatF in(static_cast<Eigen::Index>(N) * W, config_.latent + d);
  for (int n = 0; n < N; ++n)
    for (int t = 0; t < W; ++t) {
      in.row(static_cast<Eigen::Index>(n) * W + t).head(config_.latent) = z.row(n);
      in.row(static_cast<Eigen::Index>(n) * W + t).tail(d) = time_codes_.row(t);
    }
  MatF x = decoder_in_.Forward(in);
  for (int n = 0; n < N; ++n) x.middleRows(static_cast<Eigen::Index>(n) * W, W) += time_codes_;
  x = RunStack(decoder_, std::move(x), N, W, m);
  MatF h = head1_.Forward(x);
  GeluInPlace(&h);
  h = head2_.Forward(h);
  GeluInPlace(&h);
  return head3_.Forward(h);
}

// ---------------------------------------------------------------------------------------------
// Inference.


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

double TrainedFrameStep(const Infiller& infiller) {
  const nlohmann::json m = nlohmann::json::parse(infiller.metadata(), nullptr, false);
  if (m.is_discarded() || !m.is_object() || !m.contains("frame_step") || !m["frame_step"].is_number()) return 0.0;
  return m["frame_step"].get<double>();
}

namespace {

InfillResult InfillNetwork(const Infiller& infiller, const Eigen::MatrixXd& pose_body, const std::vector<bool>& visible,
                           const InfillOptions& options) {
  if (!options.coarse) return InfillWith(infiller.impl().net, pose_body, visible, options);
  const double trained = TrainedFrameStep(*options.coarse);
  const int T = static_cast<int>(pose_body.rows());
  const int S = options.coarse_step != 0 ? options.coarse_step : static_cast<int>(std::lround(trained));
  if (options.coarse_step == 0 && (S < 2 || trained != S))
    throw MakeError("Infill: the coarse infiller records frame step ", trained,
                    "; train it with `glamr train infiller --frame-step 4` or give coarse_step");
  if (S < 2) throw MakeError("Infill: coarse_step ", S, " must be at least 2");
  if (trained > 0 && trained != S)
    throw MakeError("Infill: the coarse infiller was trained with frame step ", trained, ", not the coarse_step ", S);
  if (options.coarse_min_gap < 1) throw MakeError("Infill: coarse_min_gap ", options.coarse_min_gap, " must be at least 1");
  if (static_cast<int>(visible.size()) != T)
    throw MakeError("Infill: visible has ", visible.size(), " entries for ", T, " frames");
  InfillOptions fine = options;
  fine.coarse = nullptr;
  // The gaps long enough for keyframes; without any, the plain infill.
  std::vector<std::pair<int, int>> gaps;
  for (int t = 0; t < T;) {
    if (visible[static_cast<size_t>(t)]) { ++t; continue; }
    int e = t;
    while (e < T && !visible[static_cast<size_t>(e)]) ++e;
    if (e - t >= options.coarse_min_gap) gaps.emplace_back(t, e);
    t = e;
  }
  if (gaps.empty()) return InfillWith(infiller.impl().net, pose_body, visible, fine);
  const int Tc = (T - 1) / S + 1;
  Eigen::MatrixXd pose_c(Tc, pose_body.cols());
  std::vector<bool> vis_c(static_cast<size_t>(Tc));
  for (int k = 0; k < Tc; ++k) pose_c.row(k) = pose_body.row(k * S), vis_c[static_cast<size_t>(k)] = visible[static_cast<size_t>(k * S)];
  if (std::none_of(vis_c.begin(), vis_c.end(), [](bool b) { return b; })) return InfillWith(infiller.impl().net, pose_body, visible, fine);
  InfillResult coarse = InfillWith(options.coarse->impl().net, pose_c, vis_c, fine);
  InfillResult result;
  result.windows_run = coarse.windows_run;
  for (size_t n = 0; n < coarse.samples.size(); ++n) {
    Eigen::MatrixXd p = pose_body;
    std::vector<bool> v = visible;
    for (const auto& g : gaps)
      for (int k = (g.first + S - 1) / S; k * S < g.second; ++k) p.row(k * S) = coarse.samples[n].row(k), v[static_cast<size_t>(k * S)] = true;
    InfillOptions one = fine;
    one.num_samples = 1;
    one.seed = options.seed + n;
    InfillResult r = InfillWith(infiller.impl().net, p, v, one);
    result.windows_run += r.windows_run;
    result.samples.push_back(std::move(r.samples.at(0)));
  }
  return result;
}

}  // namespace

InfillResult Infill(const Infiller& infiller, const Eigen::MatrixXd& pose_body, const std::vector<bool>& visible,
                    const InfillOptions& options) {
  if (!options.match || options.match_samples == 0 || options.prior_mean) return InfillNetwork(infiller, pose_body, visible, options);
  if (options.match_samples < 0 || options.match_samples > options.num_samples)
    throw MakeError("Infill: match_samples ", options.match_samples, " must be in [0, num_samples = ", options.num_samples, "]");
  if (static_cast<int>(visible.size()) != pose_body.rows())
    throw MakeError("Infill: visible has ", visible.size(), " entries for ", pose_body.rows(), " frames");
  InfillResult result;
  if (options.match_samples < options.num_samples) {
    InfillOptions net = options;
    net.num_samples = options.num_samples - options.match_samples;
    result = InfillNetwork(infiller, pose_body, visible, net);
  }
  MotionMatchOptions mo = options.match_options;
  mo.num_samples = options.match_samples;
  for (Eigen::MatrixXd& s : MotionMatchInfill(*options.match, pose_body, visible, mo)) result.samples.push_back(std::move(s));
  return result;
}

InfillResult InfillWith(const InfillerBackend& net, const Eigen::MatrixXd& pose_body, const std::vector<bool>& visible,
                        const InfillOptions& options) {
  const InfillerConfig& c = net.config();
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
    InfillResult fwd = InfillWith(net, pose_body, visible, one);
    one.seed = options.seed + kReverseSeedOffset;
    const Eigen::MatrixXd rev_pose = pose_body.colwise().reverse();
    const std::vector<bool> rev_vis(visible.rbegin(), visible.rend());
    InfillResult bwd = InfillWith(net, rev_pose, rev_vis, one);
    result.windows_run = fwd.windows_run + bwd.windows_run;
    for (int i = 0; i < N; ++i)
      result.samples.push_back(BlendPasses(fwd.samples[i], bwd.samples[i].colwise().reverse(), visible, options));
    return result;
  }

  // Occluded rows are replaced by zeros before anything reads them.
  Eigen::MatrixXd clean = pose_body;
  for (int t = 0; t < T; ++t)
    if (!visible[t]) clean.row(t).setZero();
  const MatF raw6d = AxisAngleRowsTo6D(clean).cast<float>();  // T x 138

  const int W = c.window(), stride = c.infill;
  // filled: per sample T + W rows so that the last window can run past the end; known: T + W
  // flags, the same for every sample.
  std::vector<MatF> filled(N, MatF::Zero(T + W, kPose6D));
  for (MatF& f : filled) f.topRows(T) = raw6d;
  std::vector<char> known(static_cast<size_t>(T + W), 0);
  for (int t = 0; t < T; ++t) known[t] = visible[t];
  std::vector<bool> done(visible.begin(), visible.end());
  std::vector<MatF> recon(N, MatF::Zero(T, kPose6D));  // network output at visible frames beside gaps

  std::vector<NormalStream> noise;
  for (int i = 0; i < N; ++i) noise.emplace_back(options.seed + static_cast<uint64_t>(i) * 0x9E3779B97F4A7C15ULL);

  // Sample i draws from mode i mod M; the prior mean is mode 0's.
  std::vector<int> sample_modes(static_cast<size_t>(N));
  for (int i = 0; i < N; ++i) sample_modes[i] = options.prior_mean ? 0 : i % c.prior_modes;
  MatF x(static_cast<Eigen::Index>(N) * W, kPose6D);
  std::vector<char> vis(static_cast<size_t>(N) * W);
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
      for (int i = 0; i < N; ++i) {
        x.middleRows(static_cast<Eigen::Index>(i) * W, W) = filled[i].middleRows(w0, W);
        std::copy(known.begin() + w0, known.begin() + w0 + W, vis.begin() + static_cast<std::ptrdiff_t>(i) * W);
      }
      const InfillerMemory memory = net.EncodeContext(x, vis, N);
      MatF mu, logvar;
      net.PriorOfModes(memory, sample_modes, &mu, &logvar);
      MatF z = mu;
      if (!options.prior_mean) {
        MatF eps(N, c.latent);
        for (int i = 0; i < N; ++i)
          for (int k = 0; k < c.latent; ++k) eps(i, k) = static_cast<float>(noise[i].Next());
        const float temp = static_cast<float>(options.temperature);
        z = mu + ((temp * (0.5f * logvar).array().exp()) * eps.array()).matrix();
      }
      const MatF out = net.Decode(z, memory);  // N * W rows
      for (int i = 0; i < N; ++i) {
        const Eigen::Index base = static_cast<Eigen::Index>(i) * W - w0;
        for (int t = lo; t < hi; ++t) {
          if (options.keep_visible && visible[t]) continue;
          filled[i].row(t) = out.row(base + t);
        }
        // The reconstruction of the visible frames next to the gap frames this window wrote.
        for (int t = w0; t < std::min(T, w0 + W); ++t) {
          if (!visible[t]) continue;
          const bool next_to = (t + 1 < T && !visible[t + 1] && t + 1 >= lo && t + 1 < hi) ||
                               (t > 0 && !visible[t - 1] && t - 1 >= lo && t - 1 < hi);
          if (next_to) recon[i].row(t) = out.row(base + t);
        }
      }
      ++result.windows_run;
    }
    for (int t = lo; t < hi; ++t) done[t] = true;
    std::fill(known.begin() + lo, known.begin() + hi, 1);
    if (last) break;
  }

  const bool correct = options.boundary_correction && options.keep_visible;
  for (int i = 0; i < N; ++i) {
    Eigen::MatrixXd pose = SixDRowsToAxisAngle(filled[i].topRows(T).cast<double>());
    if (correct) {
      const Eigen::MatrixXd rec = SixDRowsToAxisAngle(recon[i].cast<double>());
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

// ---------------------------------------------------------------------------------------------
// Configuration.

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
  positive(c.prior_modes, "prior_modes");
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
  if (c.prior_modes != 1) j["prior_modes"] = c.prior_modes;  // absent: one mode (every file written before modes existed)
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
                                                    {"prior_modes", &c.prior_modes},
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

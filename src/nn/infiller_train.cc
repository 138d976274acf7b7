#include "src/nn/infiller_train.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/motion/mirror.h"
#include "src/nn/infiller_batches.h"
#include "src/nn/infiller_net.h"
#include "src/nn/nn_common.h"
#include "src/nn/nn_common_torch.h"

namespace glamr::nn {
namespace {

constexpr const char* kCheckpointFormat = "glamr-infiller-train-v1";

uint64_t Mix(uint64_t a, uint64_t b) {
  uint64_t z = a * 0x9E3779B97F4A7C15ULL + b + 0x632BE59BD9B4E019ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// 6D pose of every usable clip (and its mirror), with a sampler over window starts.
class WindowSource {
 public:
  // frame_step: source frames per window frame (1: the clips' 30 fps; 4: a window of 50 frames
  // spans 197 source frames, as the coarse infiller of long gaps sees them).
  WindowSource(const std::vector<MotionClip>& clips, int window, bool mirror, double frame_step = 1.0)
      : window_(window), step_(frame_step) {
    const int span = this->span();
    for (const MotionClip& clip : clips) {
      if (clip.pose_body.cols() != 3 * kBodyJoints)
        throw MakeError("clip '", clip.name, "': pose_body has ", clip.pose_body.cols(), " columns, expected 69");
      if (clip.num_frames() < span) continue;
      poses_.push_back(ToTensor(AxisAngleRowsTo6D(clip.pose_body)));
      mirrored_.push_back(mirror ? ToTensor(AxisAngleRowsTo6D(MirrorPoseBody(clip.pose_body))) : torch::Tensor());
      total_ += clip.num_frames() - span + 1;
      cumulative_.push_back(total_);
    }
  }
  int64_t num_starts() const { return total_; }
  int span() const { return static_cast<int>(std::ceil((window_ - 1) * step_)) + 1; }  // clip frames a window needs
  size_t num_clips() const { return poses_.size(); }

  // Copies a random window into dst (W, 138); mirrored with probability 1/2 when enabled.
  void Sample(NormalStream& rng, float* dst) const { Sample(rng, dst, window_, 1.0, false); }

  // Copies `frames` frames into dst (frames, 138), the clip resampled at `rate` source frames a
  // frame (linear interpolation of the 6D features; 1: a plain copy), played backwards when
  // `reverse`, mirrored with probability 1/2 when enabled. Clips too short for the request are
  // redrawn; throws when no clip is long enough.
  void Sample(NormalStream& rng, float* dst, int frames, double rate, bool reverse) const {
    rate *= step_;
    const int64_t need = static_cast<int64_t>(std::ceil((frames - 1) * rate)) + 1;
    for (int attempt = 0; attempt < 1000; ++attempt) {
      const int64_t g = static_cast<int64_t>(rng.Uniform() * static_cast<double>(total_));
      const size_t c = static_cast<size_t>(std::upper_bound(cumulative_.begin(), cumulative_.end(), g) - cumulative_.begin());
      const int64_t len = poses_[c].size(0);
      if (len < need) continue;
      const int64_t start = std::min(g - (c == 0 ? 0 : cumulative_[c - 1]), len - need);
      const bool mirror = mirrored_[c].defined() && rng.Uniform() < 0.5;
      const float* src = (mirror ? mirrored_[c] : poses_[c]).data_ptr<float>() + start * kPose6D;
      for (int i = 0; i < frames; ++i) {
        const int k = reverse ? frames - 1 - i : i;
        const double pos = k * rate;
        const int64_t i0 = std::min<int64_t>(static_cast<int64_t>(pos), need - 1), i1 = std::min<int64_t>(i0 + 1, need - 1);
        const float u = static_cast<float>(pos - static_cast<double>(i0));
        float* d = dst + static_cast<size_t>(i) * kPose6D;
        for (int j = 0; j < kPose6D; ++j) d[j] = (1.0f - u) * src[i0 * kPose6D + j] + u * src[i1 * kPose6D + j];
      }
      return;
    }
    throw MakeError("train infiller: no training clip has the ", need, " frames a window needs (time warp ", rate, ")");
  }

 private:
  int window_;
  double step_;
  std::vector<torch::Tensor> poses_, mirrored_;
  std::vector<int64_t> cumulative_;
  int64_t total_ = 0;
};

struct Batch {
  torch::Tensor pose6d;   // (W, B, 138) the truth (posterior input and target)
  torch::Tensor visible;  // (B, W) bool
  torch::Tensor input;    // (W, B, 138) what the context encoder reads (= pose6d but for rollout windows)
  // Rollout windows: their batch indices, the truth of the window one stride earlier
  // (W, R, 138), its known flags (R, W), and which of this window's frames take its output.
  std::vector<int64_t> rollout;
  torch::Tensor prev_pose6d, prev_visible, filled;
};

// The occlusion distribution of training and validation, as stored in checkpoints.
nlohmann::json OcclusionKey(const InfillerTrainOptions& o, double extrapolate_prob) {
  nlohmann::json k = {{"min", o.min_occlusion}, {"max", o.max_occlusion}, {"start_prob", o.start_occlusion_prob},
                      {"extrapolate_prob", extrapolate_prob}};
  // Keys of the later options only when used, so that older checkpoints compare equal.
  if (o.inference_mask_prob > 0)
    k["inference_mask"] = {o.inference_mask_prob, o.inference_gap_min, o.inference_gap_max};
  if (o.time_warp_prob > 0) k["time_warp"] = {o.time_warp_prob, o.time_warp_max};
  if (o.reverse_prob > 0) k["reverse_prob"] = o.reverse_prob;
  if (o.frame_step != 1.0) k["frame_step"] = o.frame_step;
  // The loss terms below change the validation loss too.
  if (o.free_bits > 0) k["free_bits"] = o.free_bits;
  if (o.prior_samples > 0) k["prior_samples"] = {o.prior_samples, o.prior_sample_weight};
  if (o.speed_weight > 0) k["speed_weight"] = o.speed_weight;
  if (o.diversity_weight > 0) k["diversity"] = {o.diversity_weight, o.diversity_scale};
  if (o.mode_kl_weight > 0) k["mode_kl_weight"] = o.mode_kl_weight;
  if (o.kl_weight != 1e-3) k["kl_weight"] = o.kl_weight;
  return k;
}

}  // namespace

std::pair<int, int> SampleOcclusion(const InfillerTrainOptions& o, NormalStream& rng) {
  const int W = o.model.window(), C = std::min(o.model.context, W - 1);
  int len = std::min(W, rng.UniformInt(o.min_occlusion, o.max_occlusion));
  const bool anywhere = rng.Uniform() < o.start_occlusion_prob;
  if (!anywhere && o.extrapolate_prob > 0 && rng.Uniform() < o.extrapolate_prob) {
    const int start = rng.UniformInt(C, std::max(C, W - o.min_occlusion));
    return {start, W - start};
  }
  const int first = anywhere ? 0 : std::min(o.model.context, W - len);
  return {rng.UniformInt(first, W - len), len};
}

std::vector<InferenceWindowPattern> InferenceWindowPatterns(const InfillerConfig& c, int gap_min, int gap_max, int count,
                                                            uint64_t seed) {
  constexpr int T = 300, kMargin = 10;
  const int W = c.window(), C = c.context, I = c.infill;
  gap_max = std::min(gap_max, T - 2 * kMargin);
  if (gap_min < 1 || gap_max < gap_min)
    throw MakeError("train infiller: inference gap lengths [", gap_min, ", ", gap_max, "] are invalid");
  NormalStream rng(seed);
  std::vector<InferenceWindowPattern> out;
  for (int k = 0; k < count; ++k) {
    const int gap = rng.UniformInt(gap_min, gap_max);
    const int g0 = rng.UniformInt(kMargin, T - kMargin - gap);
    std::vector<bool> visible(T, true);
    for (int t = g0; t < g0 + gap; ++t) visible[t] = false;
    std::vector<bool> done = visible;  // known frames: visible, or written by an earlier window
    std::vector<bool> last_known;
    int last_w0 = -1;
    // The loop of Infill (src/nn/infiller.cc): which windows run, and what each one knows.
    for (int w0 = 0;; w0 += I) {
      const int lo = w0 == 0 ? 0 : w0 + C;
      const bool last = w0 + C + I >= T;
      const int hi = last ? T : std::min(T, w0 + C + I);
      if (lo >= T) break;
      bool any_missing = false;
      for (int t = lo; t < hi; ++t) any_missing |= !done[t];
      if (any_missing) {
        InferenceWindowPattern p;
        p.known.assign(W, false);
        p.filled.assign(W, false);
        bool any_filled = false;
        for (int i = 0; i < W; ++i) {
          const int t = w0 + i;
          p.known[i] = t < T && done[t];
          if (i < C && t < T && done[t] && !visible[t]) p.filled[i] = any_filled = true;
        }
        if (any_filled && last_w0 == w0 - I) p.prev_known = last_known;
        if (any_filled && p.prev_known.empty()) std::fill(p.filled.begin(), p.filled.end(), false);
        out.push_back(p);
        last_known = p.known;
        last_w0 = w0;
      }
      for (int t = lo; t < hi; ++t) done[t] = true;
      if (last) break;
    }
  }
  return out;
}

namespace {

Batch MakeBatch(const WindowSource& source, const InfillerTrainOptions& o, int batch, uint64_t seed,
                const std::vector<InferenceWindowPattern>& patterns, bool allow_rollout) {
  const int W = o.model.window(), I = o.model.infill;
  NormalStream rng(seed);
  std::vector<float> buf(static_cast<size_t>(batch) * W * kPose6D);
  std::vector<float> prev_buf, window_buf(static_cast<size_t>(W + I) * kPose6D);
  std::vector<uint8_t> prev_vis, filled;
  torch::Tensor visible = torch::ones({batch, W}, torch::kBool);
  auto vis = visible.accessor<bool, 2>();
  Batch out;
  for (int b = 0; b < batch; ++b) {
    const InferenceWindowPattern* pat = nullptr;
    if (!patterns.empty() && rng.Uniform() < o.inference_mask_prob)
      pat = &patterns[static_cast<size_t>(rng.UniformInt(0, static_cast<int>(patterns.size()) - 1))];
    const bool rollout = allow_rollout && pat && pat->any_filled() && rng.Uniform() < o.rollout_prob;
    double rate = 1.0;
    if (o.time_warp_prob > 0 && rng.Uniform() < o.time_warp_prob)
      rate = std::exp((2.0 * rng.Uniform() - 1.0) * std::log(o.time_warp_max));
    const bool reverse = o.reverse_prob > 0 && rng.Uniform() < o.reverse_prob;
    float* dst = buf.data() + static_cast<size_t>(b) * W * kPose6D;
    if (!rollout) {
      source.Sample(rng, dst, W, rate, reverse);
    } else {
      // W + I frames: the earlier window is [0, W), this one [I, I + W).
      source.Sample(rng, window_buf.data(), W + I, rate, reverse);
      std::copy_n(window_buf.data() + static_cast<size_t>(I) * kPose6D, static_cast<size_t>(W) * kPose6D, dst);
      prev_buf.insert(prev_buf.end(), window_buf.begin(), window_buf.begin() + static_cast<size_t>(W) * kPose6D);
      for (int t = 0; t < W; ++t) {
        prev_vis.push_back(pat->prev_known[t] ? 1 : 0);
        filled.push_back(pat->filled[t] ? 1 : 0);
      }
      out.rollout.push_back(b);
    }
    if (pat) {
      for (int t = 0; t < W; ++t) vis[b][t] = pat->known[t];
    } else {
      const auto [start, len] = SampleOcclusion(o, rng);
      for (int t = start; t < start + len; ++t) vis[b][t] = false;
    }
  }
  // (B, W, 138) -> (W, B, 138)
  out.pose6d = torch::from_blob(buf.data(), {batch, W, kPose6D}, torch::kFloat32).transpose(0, 1).contiguous();
  out.visible = visible;
  out.input = out.pose6d;
  if (!out.rollout.empty()) {
    const int64_t R = static_cast<int64_t>(out.rollout.size());
    out.prev_pose6d = torch::from_blob(prev_buf.data(), {R, W, kPose6D}, torch::kFloat32).transpose(0, 1).contiguous();
    out.prev_visible = torch::from_blob(prev_vis.data(), {R, W}, torch::kUInt8).to(torch::kBool);
    out.filled = torch::from_blob(filled.data(), {R, W}, torch::kUInt8).to(torch::kBool);
  }
  return out;
}

// Rollout windows: infills the earlier window (no gradient, inference mode, a prior sample, as
// Infill does) and writes its output into this window's context frames that the inference
// would have filled itself.
void ApplyRollout(InfillerNetImpl& net, Batch* b, int infill) {
  if (b->rollout.empty()) return;
  torch::NoGradGuard no_grad;
  const bool was_training = net.is_training();
  net.eval();
  auto [memory, mask] = net.EncodeContext(b->prev_pose6d, b->prev_visible);
  const GaussianParams prior = net.Prior(memory, mask);
  const torch::Tensor z = prior.mu + torch::exp(0.5 * prior.logvar) * torch::randn_like(prior.mu);
  const torch::Tensor prev_out = net.Decode(z, memory, mask);  // (W, R, 138)
  if (was_training) net.train();
  const int64_t W = b->pose6d.size(0);
  torch::Tensor input = b->pose6d.clone();
  auto f = b->filled.accessor<bool, 2>();
  for (size_t r = 0; r < b->rollout.size(); ++r)
    for (int64_t t = 0; t + infill < W; ++t)
      if (f[static_cast<int64_t>(r)][t]) input[t][b->rollout[r]].copy_(prev_out[t + infill][static_cast<int64_t>(r)]);
  b->input = input;
}

}  // namespace

torch::Tensor InfillerSpeedLoss(const torch::Tensor& y, const torch::Tensor& truth, const torch::Tensor& occ) {
  constexpr double kEps = 1e-3;
  const int64_t W = y.size(0), N = y.size(1);
  auto speed = [&](const torch::Tensor& x) {  // (W - 1, N): joint speeds summed over the joints
    const torch::Tensor d = (x.slice(0, 1, W) - x.slice(0, 0, W - 1)).view({W - 1, N, -1, 6});
    return (d.pow(2).sum(-1) + 1e-16).sqrt().sum(-1);
  };
  const torch::Tensor steps = occ.slice(0, 1, W) * occ.slice(0, 0, W - 1);  // both frames occluded
  const torch::Tensor n = steps.sum(0);                                        // (N)
  const torch::Tensor has = (n > 0).to(torch::kFloat32);
  const torch::Tensor s = (speed(y) * steps).sum(0) / n.clamp_min(1.0);
  const torch::Tensor s_true = (speed(truth) * steps).sum(0) / n.clamp_min(1.0);
  const torch::Tensor r = torch::log((s + kEps) / (s_true + kEps));
  return (r.pow(2) * has).sum() / has.sum().clamp_min(1.0);
}

torch::Tensor InfillerDiversityLoss(const torch::Tensor& y, const torch::Tensor& occ, double scale) {
  const int64_t K = y.size(1);
  const torch::Tensor n = occ.sum(0);  // (B)
  const torch::Tensor has = (n > 0).to(torch::kFloat32);
  torch::Tensor total = torch::zeros({}, y.options());
  int pairs = 0;
  for (int64_t a = 0; a < K; ++a)
    for (int64_t c = a + 1; c < K; ++c) {
      const torch::Tensor d = ((y.select(1, a) - y.select(1, c)).pow(2).sum(-1) * occ).sum(0) / n.clamp_min(1.0);
      total = total + (torch::exp(-d / scale) * has).sum() / has.sum().clamp_min(1.0);
      ++pairs;
    }
  return pairs ? total / pairs : total;
}

namespace {

struct Losses {
  torch::Tensor total, rec, kl, occluded_rec;
  torch::Tensor kl_dims;  // (latent) KL of each latent dimension, mean over windows
  torch::Tensor prior_best;  // best-of-K prior-sample occluded error (defined when prior_samples > 0)
  torch::Tensor speed, diversity;  // the prior samples' speed and diversity terms (when weighted)
  torch::Tensor mode_kl;           // the other prior modes' KL to mode 0 (when weighted)
};

// Per window (W, B) error -> (B) mean over the window's occluded frames (0 without any).
torch::Tensor OccludedMean(const torch::Tensor& err, const torch::Tensor& occ) {
  return (err * occ).sum(0) / occ.sum(0).clamp_min(1.0);
}

// rec: squared 6D error summed over the pose, mean over frames and windows; kl summed over
// the latent, mean over windows (in the loss each dimension counts at least free_bits nats).
// occluded_rec: rec restricted to the occluded frames. With prior_samples K > 0 every window is
// also decoded from K prior samples and the smallest of their occluded errors is added.
Losses ComputeLosses(InfillerNetImpl& net, const Batch& b, const InfillerTrainOptions& o, bool sample_z) {
  auto [memory, mask] = net.EncodeContext(b.input, b.visible);
  const GaussianParams q = net.Posterior(b.pose6d, memory, mask);
  // Every mode of the prior (one pass); the ELBO's KL is mode 0's.
  const GaussianParams pm = net.PriorModes(memory, mask);
  const GaussianParams p{pm.mu[0], pm.logvar[0]};
  torch::Tensor z = q.mu;
  if (sample_z) z = q.mu + torch::exp(0.5 * q.logvar) * torch::randn_like(q.mu);
  const torch::Tensor y = net.Decode(z, memory, mask);
  const torch::Tensor err = (y - b.pose6d).pow(2).sum(-1);  // (W, B)
  Losses l;
  l.rec = err.mean();
  l.kl_dims = GaussianKlPerDim(q.mu, q.logvar, p.mu, p.logvar).mean(0);
  l.kl = l.kl_dims.sum();
  const torch::Tensor kl_loss = o.free_bits > 0 ? l.kl_dims.clamp_min(o.free_bits).sum() : l.kl;
  l.total = l.rec + o.kl_weight * kl_loss;
  const torch::Tensor occ = b.visible.logical_not().transpose(0, 1).to(torch::kFloat32);
  l.occluded_rec = (err * occ).sum() / occ.sum().clamp_min(1.0);
  if (o.prior_samples > 0) {
    const int64_t K = o.prior_samples, B = b.pose6d.size(1), M = net.config().prior_modes;
    torch::Tensor mu = p.mu.repeat({K, 1}), logvar = p.logvar.repeat({K, 1});
    if (M > 1) {
      // Sample k from mode k mod M: (K B, latent), sample-major as the repeats above.
      const torch::Tensor idx = torch::arange(K, torch::kLong).remainder(M);
      mu = pm.mu.index_select(0, idx).reshape({K * B, -1});
      logvar = pm.logvar.index_select(0, idx).reshape({K * B, -1});
      if (o.mode_kl_weight > 0) {
        const torch::Tensor others_mu = pm.mu.slice(0, 1), others_lv = pm.logvar.slice(0, 1);
        const torch::Tensor m0_mu = pm.mu[0].detach().unsqueeze(0).expand_as(others_mu);
        const torch::Tensor m0_lv = pm.logvar[0].detach().unsqueeze(0).expand_as(others_lv);
        l.mode_kl = GaussianKlPerDim(others_mu.reshape({-1, others_mu.size(2)}), others_lv.reshape({-1, others_lv.size(2)}),
                                     m0_mu.reshape({-1, m0_mu.size(2)}), m0_lv.reshape({-1, m0_lv.size(2)}))
                        .sum(1)
                        .mean();
        l.total = l.total + o.mode_kl_weight * l.mode_kl;
      }
    }
    const torch::Tensor zk = mu + torch::exp(0.5 * logvar) * torch::randn_like(mu);
    const torch::Tensor yk = net.Decode(zk, memory.repeat({1, K, 1}), mask.repeat({K, 1}));  // (W, K B, 138)
    const torch::Tensor errk = (yk - b.pose6d.repeat({1, K, 1})).pow(2).sum(-1);              // (W, K B)
    l.prior_best = std::get<0>(OccludedMean(errk, occ.repeat({1, K})).view({K, B}).min(0)).mean();
    l.total = l.total + o.prior_sample_weight * l.prior_best;
    if (o.speed_weight > 0) {
      l.speed = InfillerSpeedLoss(yk, b.pose6d.repeat({1, K, 1}), occ.repeat({1, K}));
      l.total = l.total + o.speed_weight * l.speed;
    }
    if (o.diversity_weight > 0) {
      l.diversity = InfillerDiversityLoss(yk.view({yk.size(0), K, B, yk.size(2)}), occ, o.diversity_scale);
      l.total = l.total + o.diversity_weight * l.diversity;
    }
  }
  return l;
}

struct ValResult {
  double loss = 0, rec = 0, kl = 0, prior_occluded_rec = 0, prior_best = 0;
  std::vector<double> kl_dims;  // KL of each latent dimension (posterior collapse shows as dims near 0)
};

// Latent dimensions carrying more than this KL (nats) count as active.
constexpr double kActiveDimKl = 0.05;

// Posterior-mean reconstruction + KL (the selection criterion), and the occluded-frame error
// when z is the prior mean (what inference with --prior-mean does).
ValResult Validate(InfillerNetImpl& net, const std::vector<Batch>& batches, const InfillerTrainOptions& o) {
  torch::NoGradGuard no_grad;
  net.eval();
  torch::manual_seed(0x56414cULL);  // the prior samples of the best-of-K term: the same every validation
  ValResult r;
  double n = 0;
  for (const Batch& b : batches) {
    const Losses l = ComputeLosses(net, b, o, /*sample_z=*/false);
    auto [memory, mask] = net.EncodeContext(b.pose6d, b.visible);
    const GaussianParams p = net.Prior(memory, mask);
    const torch::Tensor y = net.Decode(p.mu, memory, mask);
    const torch::Tensor err = (y - b.pose6d).pow(2).sum(-1);
    const torch::Tensor occ = b.visible.logical_not().transpose(0, 1).to(torch::kFloat32);
    const double w = static_cast<double>(b.visible.size(0));
    r.loss += w * l.total.item<double>();
    r.rec += w * l.rec.item<double>();
    r.kl += w * l.kl.item<double>();
    if (l.prior_best.defined()) r.prior_best += w * l.prior_best.item<double>();
    r.prior_occluded_rec += w * ((err * occ).sum() / occ.sum().clamp_min(1.0)).item<double>();
    const torch::Tensor kd = l.kl_dims.to(torch::kFloat64).contiguous();
    if (r.kl_dims.empty()) r.kl_dims.assign(static_cast<size_t>(kd.numel()), 0.0);
    for (int64_t k = 0; k < kd.numel(); ++k) r.kl_dims[static_cast<size_t>(k)] += w * kd.data_ptr<double>()[k];
    n += w;
  }
  if (!o.train_only_prior) net.train();  // prior-only training runs without dropout (below)
  r.loss /= n;
  r.rec /= n;
  r.kl /= n;
  r.prior_occluded_rec /= n;
  r.prior_best /= n;
  for (double& v : r.kl_dims) v /= n;
  return r;
}

struct LogRow {
  int step;
  double seconds, lr, train_loss, train_rec, train_kl;
  double val_loss = NAN, val_rec = NAN, val_kl = NAN, val_prior_occluded_rec = NAN;
};

std::string Num(double v) {
  if (std::isnan(v)) return "";
  char b[64];
  std::snprintf(b, sizeof(b), "%.6g", v);
  return b;
}

std::string CsvText(const std::vector<LogRow>& rows) {
  std::string s = "step,seconds,lr,train_loss,train_rec,train_kl,val_loss,val_rec,val_kl,val_prior_occluded_rec\n";
  for (const LogRow& r : rows)
    s += std::to_string(r.step) + "," + Num(r.seconds) + "," + Num(r.lr) + "," + Num(r.train_loss) + "," +
         Num(r.train_rec) + "," + Num(r.train_kl) + "," + Num(r.val_loss) + "," + Num(r.val_rec) + "," +
         Num(r.val_kl) + "," + Num(r.val_prior_occluded_rec) + "\n";
  return s;
}

std::vector<LogRow> ParseCsv(const std::string& text, const std::string& where) {
  std::vector<LogRow> rows;
  std::istringstream is(text);
  std::string line;
  std::getline(is, line);  // header
  int lineno = 1;
  while (std::getline(is, line)) {
    ++lineno;
    if (line.empty()) continue;
    std::vector<double> v;
    std::stringstream ss(line);
    std::string tok;
    while (std::getline(ss, tok, ',')) v.push_back(tok.empty() ? NAN : std::strtod(tok.c_str(), nullptr));
    while (v.size() < 10) v.push_back(NAN);
    if (v.size() != 10) throw MakeError(where, ": log line ", lineno, " has ", v.size(), " fields, expected 10");
    LogRow r{static_cast<int>(v[0]), v[1], v[2], v[3], v[4], v[5]};
    r.val_loss = v[6];
    r.val_rec = v[7];
    r.val_kl = v[8];
    r.val_prior_occluded_rec = v[9];
    rows.push_back(r);
  }
  return rows;
}

// Loss curves on a log scale: training loss (blue), validation loss (red), validation
// prior-mean occluded error (green).
void WritePlot(const std::vector<LogRow>& rows, const std::string& path) {
  const int Wpx = 900, Hpx = 520, left = 70, right = 20, top = 40, bottom = 50;
  cv::Mat img(Hpx, Wpx, CV_8UC3, cv::Scalar(255, 255, 255));
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  int max_step = 1;
  auto consider = [&](double v) {
    if (std::isfinite(v) && v > 0) {
      lo = std::min(lo, std::log10(v));
      hi = std::max(hi, std::log10(v));
    }
  };
  for (const LogRow& r : rows) {
    consider(r.train_loss);
    consider(r.val_loss);
    consider(r.val_prior_occluded_rec);
    max_step = std::max(max_step, r.step);
  }
  if (!std::isfinite(lo)) lo = -1, hi = 1;
  if (hi - lo < 0.5) lo -= 0.25, hi += 0.25;
  lo = std::floor(lo * 2) / 2, hi = std::ceil(hi * 2) / 2;
  auto X = [&](double s) { return left + static_cast<int>((Wpx - left - right) * s / max_step); };
  auto Y = [&](double v) { return top + static_cast<int>((Hpx - top - bottom) * (hi - std::log10(v)) / (hi - lo)); };
  cv::rectangle(img, {left, top}, {Wpx - right, Hpx - bottom}, cv::Scalar(0, 0, 0));
  for (double e = lo; e <= hi + 1e-9; e += 0.5) {
    const int y = Y(std::pow(10.0, e));
    cv::line(img, {left, y}, {Wpx - right, y}, cv::Scalar(220, 220, 220));
    char b[32];
    std::snprintf(b, sizeof(b), "%.3g", std::pow(10.0, e));
    cv::putText(img, b, {5, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0));
  }
  char b[64];
  std::snprintf(b, sizeof(b), "step %d", max_step);
  cv::putText(img, b, {Wpx - right - 90, Hpx - 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0));
  cv::putText(img, "0", {left, Hpx - 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0));
  auto series = [&](double LogRow::*field, const cv::Scalar& color) {
    std::vector<cv::Point> pts;
    for (const LogRow& r : rows)
      if (std::isfinite(r.*field) && r.*field > 0) pts.emplace_back(X(r.step), Y(r.*field));
    if (pts.size() >= 2) cv::polylines(img, pts, false, color, 2, cv::LINE_AA);
    for (const cv::Point& p : pts)
      if (pts.size() < 2) cv::circle(img, p, 3, color, -1);
  };
  series(&LogRow::train_loss, cv::Scalar(200, 80, 0));
  series(&LogRow::val_loss, cv::Scalar(0, 0, 220));
  series(&LogRow::val_prior_occluded_rec, cv::Scalar(0, 150, 0));
  cv::putText(img, "infiller: train loss (blue), val loss (red), val prior-mean occluded error (green)", {left, 25},
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0));
  std::vector<uint8_t> png;
  if (!cv::imencode(".png", img, png)) throw MakeError(path, ": PNG encoding failed");
  AtomicWriteFile(path, png.data(), png.size());
}

}  // namespace

double InfillerLearningRate(const InfillerTrainOptions& o, int step) {
  const int warm = std::max(1, o.warmup_steps);
  if (step + 1 < warm) return o.lr * (step + 1.0) / warm;
  if (o.max_steps <= warm) return o.lr;
  const double u = std::min(1.0, static_cast<double>(step + 1 - warm) / (o.max_steps - warm));
  return o.lr_final + 0.5 * (o.lr - o.lr_final) * (1.0 + std::cos(M_PI * u));
}

InfillerTrainReport TrainInfiller(const std::vector<MotionClip>& train, const std::vector<MotionClip>& val,
                                  const InfillerTrainOptions& o, const std::function<void(const std::string&)>& log) {
  CheckInfillerConfig(o.model);
  if (o.select_best_of_prior_samples && o.prior_samples <= 0)
    throw Error("train infiller: selecting by the best of the prior samples needs --prior-samples");
  if (o.out.empty()) throw Error("train infiller: no output path (--out)");
  if (o.batch_size < 1 || o.max_steps < 1 || o.val_every < 1 || o.log_every < 1 || o.val_windows < 1)
    throw Error("train infiller: batch size, steps, val/log intervals and val windows must be positive");
  const int W = o.model.window();
  if (o.min_occlusion < 1 || o.max_occlusion < o.min_occlusion || o.max_occlusion > W)
    throw MakeError("train infiller: occlusion lengths [", o.min_occlusion, ", ", o.max_occlusion,
                    "] must satisfy 1 <= min <= max <= window ", W);
  if (!(o.start_occlusion_prob >= 0 && o.start_occlusion_prob <= 1 && o.extrapolate_prob >= 0 && o.extrapolate_prob <= 1))
    throw MakeError("train infiller: start_occlusion_prob ", o.start_occlusion_prob, " and extrapolate_prob ",
                    o.extrapolate_prob, " must lie in [0, 1]");
  if (o.threads > 0) torch::set_num_threads(o.threads);
  auto say = [&](const std::string& s) {
    if (log) log(s);
  };

  if (!(o.frame_step >= 1.0 && o.frame_step <= 8.0))
    throw MakeError("train infiller: frame_step ", o.frame_step, " must lie in [1, 8]");
  const WindowSource train_src(train, W, o.mirror, o.frame_step);
  if (train_src.num_clips() == 0) throw MakeError("train infiller: no training clip has at least ", train_src.span(), " frames");
  const WindowSource val_src(val.empty() ? train : val, W, false, o.frame_step);
  if (val_src.num_clips() == 0) throw MakeError("train infiller: no validation clip has at least ", val_src.span(), " frames");
  if (val.empty()) say("warning: no validation clips; validating on training windows");
  if (!(o.inference_mask_prob >= 0 && o.inference_mask_prob <= 1 && o.rollout_prob >= 0 && o.rollout_prob <= 1 &&
        o.time_warp_prob >= 0 && o.time_warp_prob <= 1 && o.reverse_prob >= 0 && o.reverse_prob <= 1))
    throw MakeError("train infiller: inference_mask_prob ", o.inference_mask_prob, ", rollout_prob ", o.rollout_prob,
                    ", time_warp_prob ", o.time_warp_prob, " and reverse_prob ", o.reverse_prob, " must lie in [0, 1]");
  if (!(o.free_bits >= 0 && o.free_bits <= 10 && o.prior_samples >= 0 && o.prior_samples <= 64 &&
        o.prior_sample_weight >= 0 && o.kl_weight >= 0 && o.speed_weight >= 0 && o.diversity_weight >= 0 &&
        o.diversity_scale > 0))
    throw MakeError("train infiller: free_bits ", o.free_bits, " must lie in [0, 10], prior_samples ", o.prior_samples,
                    " in [0, 64], prior_sample_weight ", o.prior_sample_weight, ", kl_weight ", o.kl_weight,
                    ", speed_weight ", o.speed_weight, " and diversity_weight ", o.diversity_weight,
                    " must not be negative, diversity_scale ", o.diversity_scale, " must be positive");
  if (o.speed_weight > 0 && o.prior_samples < 1)
    throw MakeError("train infiller: speed_weight ", o.speed_weight, " needs prior_samples >= 1 (the samples it scores)");
  if (o.diversity_weight > 0 && o.prior_samples < 2)
    throw MakeError("train infiller: diversity_weight ", o.diversity_weight, " needs prior_samples >= 2");
  if (!(o.mode_kl_weight >= 0)) throw MakeError("train infiller: mode_kl_weight ", o.mode_kl_weight, " must not be negative");
  if (o.model.prior_modes > 1 && o.prior_samples < o.model.prior_modes)
    throw MakeError("train infiller: prior_modes ", o.model.prior_modes, " needs prior_samples >= ", o.model.prior_modes,
                    " (one sample of each mode), not ", o.prior_samples);
  if (o.train_only_prior && o.init_from.empty())
    throw MakeError("train infiller: train_only_prior needs init_from (the encoder and decoder it keeps)");
  if (!(o.time_warp_max >= 1.0 && o.time_warp_max <= 4.0))
    throw MakeError("train infiller: time_warp_max ", o.time_warp_max, " must lie in [1, 4]");
  std::vector<InferenceWindowPattern> patterns;
  if (o.inference_mask_prob > 0)
    patterns = InferenceWindowPatterns(o.model, o.inference_gap_min, o.inference_gap_max, 4000, Mix(o.seed, 0x50415454ULL));
  std::vector<Batch> val_batches;
  for (int done = 0, k = 0; done < o.val_windows; ++k) {
    const int n = std::min(o.batch_size, o.val_windows - done);
    val_batches.push_back(MakeBatch(val_src, o, n, Mix(o.seed ^ 0x56414cULL, static_cast<uint64_t>(k)), patterns, false));
    done += n;
  }

  const std::string work = o.work_dir.empty() ? o.out + ".train" : o.work_dir;
  std::filesystem::create_directories(work);
  InfillerTrainReport rep;
  rep.checkpoint = work + "/checkpoint.pt";
  rep.log_csv = work + "/log.csv";
  rep.plot_png = work + "/loss.png";
  rep.train_windows_available = static_cast<int>(train_src.num_starts());

  InfillerNet model = NewInfillerNet(o.model, o.seed);
  InfillerNetImpl& net = *model;
  // Training only the prior runs the network without dropout: the frozen decoder then decodes
  // the prior's samples as inference will, and the prior is not fitted to a noisier decoder.
  if (o.train_only_prior) {
    net.eval();
  } else {
    net.train();
  }
  std::vector<torch::Tensor> trained;
  for (const auto& p : net.named_parameters()) {
    const bool prior_part = p.key() == "prior_tokens" || p.key().rfind("prior.", 0) == 0 || p.key().rfind("prior_mu.", 0) == 0 ||
                            p.key().rfind("prior_logvar.", 0) == 0;
    if (!o.train_only_prior || prior_part) {
      trained.push_back(p.value());
    } else {
      p.value().set_requires_grad(false);
    }
  }
  torch::optim::Adam adam(trained, torch::optim::AdamOptions(o.lr));
  int step = 0;
  double elapsed = 0.0, best_val = std::numeric_limits<double>::infinity();
  int best_step = 0;
  std::vector<LogRow> rows;
  std::string kl_csv;  // per-dimension KL at every validation (kl_per_dim.csv)
  const std::string config_json = InfillerConfigToJson(o.model);
  // The occlusion distribution of training and validation; when a resumed run changes it, the
  // validation losses are no longer comparable, so selection of the best weights starts over.
  const nlohmann::json occlusion_key = OcclusionKey(o, o.extrapolate_prob);
  const std::string select_key = o.select_best_of_prior_samples ? "best_of_prior_samples" : "loss";

  if (!o.init_from.empty() && !(o.resume && std::filesystem::exists(rep.checkpoint))) {
    const Infiller src = Infiller::Load(o.init_from);
    InfillerConfig same_modes = src.config();
    same_modes.prior_modes = o.model.prior_modes;
    if (InfillerConfigToJson(same_modes) != config_json || (src.config().prior_modes != 1 && src.config().prior_modes != o.model.prior_modes))
      throw MakeError(o.init_from, ": --init-from model's sizes ", InfillerConfigToJson(src.config()), " differ from this run's ",
                      config_json, " (only a one-mode prior may grow modes)");
    if (src.config().prior_modes == o.model.prior_modes) {
      CopyIntoModule(src.impl().tensors, o.init_from, &net);
      say("weights initialised from " + o.init_from);
    } else {
      // A one-mode prior grows modes: every mode starts as its tokens plus noise (seeded), so
      // that mode 0 starts as the source's prior and the others next to it.
      NamedTensors t = src.impl().tensors;
      const int64_t M = o.model.prior_modes, d = o.model.d_model;
      torch::manual_seed(Mix(o.seed, 0x4D4F4445ULL));
      for (NamedTensor& nt : t) {
        if (nt.name != "prior_tokens") continue;
        const torch::Tensor one = torch::from_blob(nt.data.data(), {2, 1, d}, torch::kFloat32).clone();
        torch::Tensor grown = one.repeat({1, M, 1});
        const torch::Tensor noise = torch::randn({2, M, d}) * o.mode_init_noise * one.abs().mean();
        grown.slice(1, 1) += noise.slice(1, 1);
        grown = grown.contiguous();
        nt.shape = {2, M, d};
        nt.data.assign(grown.data_ptr<float>(), grown.data_ptr<float>() + grown.numel());
      }
      CopyIntoModule(t, o.init_from, &net);
      say("weights initialised from " + o.init_from + ", its prior grown to " + std::to_string(M) + " modes");
    }
  }
  if (o.resume && std::filesystem::exists(rep.checkpoint)) {
    torch::serialize::InputArchive a;
    LoadTrainingCheckpoint(rep.checkpoint, kCheckpointFormat, "an infiller training checkpoint", config_json, &net, &adam, &a);
    const nlohmann::json st = nlohmann::json::parse(ReadArchiveString(a, "state", rep.checkpoint));
    step = st.at("step").get<int>();
    elapsed = st.at("seconds").get<double>();
    best_val = st.at("best_val_loss").get<double>();
    best_step = st.at("best_step").get<int>();
    rows = ParseCsv(ReadArchiveString(a, "log_csv", rep.checkpoint), rep.checkpoint);
    c10::IValue kl_text;  // absent in checkpoints from before the per-dimension log
    if (a.try_read("kl_csv", kl_text) && kl_text.isString()) kl_csv = kl_text.toStringRef();
    say("resumed from " + rep.checkpoint + " at step " + std::to_string(step));
    // Checkpoints from before extrapolate_prob existed were trained without it.
    const nlohmann::json old_key = st.value("occlusion", OcclusionKey(o, 0.0));
    const std::string old_select = st.value("select", "loss");
    if (old_key != occlusion_key || old_select != select_key) {
      say("occlusion settings or selection changed (" + old_key.dump() + " " + old_select + " -> " + occlusion_key.dump() +
          " " + select_key + "): the best-validation selection starts over at step " + std::to_string(step));
      best_val = std::numeric_limits<double>::infinity();
      best_step = step;
    }
  }

  auto metadata = [&](int at_step, double val_loss) {
    nlohmann::json m = {{"trained_steps", at_step},
                        {"train_seconds", elapsed},
                        {"seed", o.seed},
                        {"batch_size", o.batch_size},
                        {"lr", o.lr},
                        {"lr_final", o.lr_final},
                        {"kl_weight", o.kl_weight},
                        {"free_bits", o.free_bits},
                        {"prior_samples", {o.prior_samples, o.prior_sample_weight}},
                        {"speed_weight", o.speed_weight},
                        {"diversity", {o.diversity_weight, o.diversity_scale}},
                        {"grad_clip", o.grad_clip},
                        {"occlusion", {o.min_occlusion, o.max_occlusion}},
                        {"extrapolate_prob", o.extrapolate_prob},
                        {"inference_mask_prob", o.inference_mask_prob},
                        {"inference_gaps", {o.inference_gap_min, o.inference_gap_max}},
                        {"rollout_prob", o.rollout_prob},
                        {"time_warp", {o.time_warp_prob, o.time_warp_max}},
                        {"frame_step", o.frame_step},
                        {"reverse_prob", o.reverse_prob},
                        {"init_from", o.init_from},
                        {"prior_modes", o.model.prior_modes},
                        {"mode_kl_weight", o.mode_kl_weight},
                        {"train_only_prior", o.train_only_prior},
                        {"mirror", o.mirror},
                        {"val_loss", val_loss},
                        {"train_clips", train_src.num_clips()},
                        {"train_window_starts", train_src.num_starts()},
                        {"val_clips", val_src.num_clips()},
                        {"sources", o.sources_note}};
    return m.dump();
  };
  auto save_checkpoint = [&]() {
    const nlohmann::json st = {{"step", step}, {"seconds", elapsed}, {"best_val_loss", best_val}, {"best_step", best_step},
                               {"occlusion", occlusion_key}, {"select", select_key}};
    SaveTrainingCheckpoint(rep.checkpoint, kCheckpointFormat, config_json, net, adam, st.dump(),
                           {{"log_csv", CsvText(rows)}, {"kl_csv", kl_csv}});
    AtomicWriteFile(rep.log_csv, CsvText(rows));
    AtomicWriteFile(work + "/kl_per_dim.csv", kl_csv);
    WritePlot(rows, rep.plot_png);
  };
  auto validate = [&](const LogRow& base) {
    const ValResult v = Validate(net, val_batches, o);
    if (kl_csv.empty()) {
      kl_csv = "step";
      for (size_t k = 0; k < v.kl_dims.size(); ++k) kl_csv += ",kl_" + std::to_string(k);
      kl_csv += "\n";
    }
    kl_csv += std::to_string(step);
    int active = 0;
    double kl_max = 0;
    for (double d : v.kl_dims) {
      kl_csv += "," + Num(d);
      active += d > kActiveDimKl ? 1 : 0;
      kl_max = std::max(kl_max, d);
    }
    kl_csv += "\n";
    LogRow r = base;
    r.val_loss = v.loss;
    r.val_rec = v.rec;
    r.val_kl = v.kl;
    r.val_prior_occluded_rec = v.prior_occluded_rec;
    rows.push_back(r);
    const double criterion = o.select_best_of_prior_samples ? v.prior_best : v.loss;
    if (criterion < best_val) {
      best_val = criterion;
      best_step = step;
      SaveWeightsFile(net, kInfillerFormat, config_json, metadata(step, v.loss), o.out);
    }
    char b[320];
    char best_k[64] = "";
    if (o.prior_samples > 0) std::snprintf(best_k, sizeof(best_k), "  best of %d prior samples %.4f", o.prior_samples, v.prior_best);
    std::snprintf(b, sizeof(b),
                  "step %d  %.0f s  train %.4f  val %.4f (rec %.4f kl %.2f; %d of %zu latent dims above %.2f nats, largest %.2f)  "
                  "prior-mean occluded %.4f%s%s",
                  step, elapsed, base.train_loss, v.loss, v.rec, v.kl, active, v.kl_dims.size(), kActiveDimKl, kl_max,
                  v.prior_occluded_rec, best_k, best_step == step ? "  *best" : "");
    say(b);
    save_checkpoint();
  };

  double acc_loss = 0, acc_rec = 0, acc_kl = 0;
  int acc_n = 0;
  bool validated_last = false;
  while (step < o.max_steps && (o.time_limit_s <= 0 || elapsed < o.time_limit_s)) {
    const auto t0 = std::chrono::steady_clock::now();
    const double lr = InfillerLearningRate(o, step);
    for (auto& g : adam.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
    torch::manual_seed(Mix(o.seed, static_cast<uint64_t>(step) + 1));
    Batch b = MakeBatch(train_src, o, o.batch_size, Mix(o.seed, static_cast<uint64_t>(step)), patterns, true);
    ApplyRollout(net, &b, o.model.infill);
    adam.zero_grad();
    const Losses l = ComputeLosses(net, b, o, /*sample_z=*/true);
    l.total.backward();
    const double grad_norm = torch::nn::utils::clip_grad_norm_(net.parameters(), o.grad_clip);
    const double loss_value = l.total.item<double>();
    // A non-finite loss or gradient (seen with inference patterns and rollout: one batch in
    // the first dozen steps of seed 3 turned every weight into NaN) skips the update instead
    // of poisoning the weights and Adam's moments.
    const bool finite = std::isfinite(loss_value) && std::isfinite(grad_norm);
    if (finite) {
      adam.step();
    } else {
      adam.zero_grad();
      say("step " + std::to_string(step + 1) + ": non-finite loss or gradient, update skipped");
    }
    ++step;
    elapsed += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (finite) {
      acc_loss += loss_value;
      acc_rec += l.rec.item<double>();
      acc_kl += l.kl.item<double>();
      ++acc_n;
      rep.last_train_loss = loss_value;
    }
    validated_last = false;
    if (step % o.log_every == 0 || step % o.val_every == 0) {
      LogRow r{step, elapsed, lr, acc_loss / acc_n, acc_rec / acc_n, acc_kl / acc_n};
      acc_loss = acc_rec = acc_kl = 0;
      acc_n = 0;
      if (step % o.val_every == 0) {
        validate(r);
        validated_last = true;
      } else {
        rows.push_back(r);
      }
    }
  }
  if (!validated_last && step > 0) {
    const double lr = InfillerLearningRate(o, step - 1);
    LogRow r{step, elapsed, lr, acc_n ? acc_loss / acc_n : rep.last_train_loss, acc_n ? acc_rec / acc_n : NAN,
             acc_n ? acc_kl / acc_n : NAN};
    validate(r);
  }
  rep.steps = step;
  rep.train_seconds = elapsed;
  rep.best_val_loss = best_val;
  rep.best_step = best_step;
  return rep;
}

namespace {

// (W, N, 138) 6D -> (W, N, 23, 3, 3) rotations.
torch::Tensor Rotations(const torch::Tensor& y) {
  return SixDToMatrix(y.reshape({y.size(0), y.size(1), kBodyJoints, 6}));
}

// Angle (radians) between rotations of the same shape (..., 3, 3).
torch::Tensor RotationAngle(const torch::Tensor& a, const torch::Tensor& b) {
  const torch::Tensor tr = (a * b).sum({-1, -2});  // trace(a^T b)
  return torch::acos(((tr - 1.0) * 0.5).clamp(-1.0 + 1e-6, 1.0 - 1e-6));
}

}  // namespace

LatentDiagnosis DiagnoseInfillerLatent(const Infiller& model, const std::vector<MotionClip>& clips,
                                       const InfillerTrainOptions& options, int windows, int samples) {
  if (windows < 1 || samples < 2) throw Error("latent diagnosis: needs at least 1 window and 2 samples");
  InfillerTrainOptions o = options;
  o.model = model.config();
  const int W = o.model.window();
  const WindowSource src(clips, W, false);
  if (src.num_clips() == 0) throw MakeError("latent diagnosis: no clip has at least ", W, " frames");
  std::vector<InferenceWindowPattern> patterns;
  if (o.inference_mask_prob > 0)
    patterns = InferenceWindowPatterns(o.model, o.inference_gap_min, o.inference_gap_max, 4000, Mix(o.seed, 0x50415454ULL));
  InfillerNet holder = ToTorchNet(model);
  InfillerNetImpl& net = *holder;
  net.eval();
  torch::NoGradGuard no_grad;
  torch::manual_seed(Mix(o.seed, 0x444941ULL));
  const char* names[] = {"posterior mean", "posterior samples", "prior mean", "prior samples",
                         "posterior mean of another window"};
  constexpr int kRows = 5;
  // Sums over windows: occluded error (6D, angle), best-of-samples error, speed of output and
  // truth inside the gap, pairwise sample angle.
  double rec[kRows] = {}, ang[kRows] = {}, best[kRows] = {}, speed[kRows] = {}, div[kRows] = {};
  double truth_speed = 0, nwin = 0, nocc = 0, npair = 0, ndiv = 0;
  LatentDiagnosis d;
  d.samples = samples;
  std::vector<double> kl_dims;
  double prior_sigma = 0, post_sigma = 0, offset2 = 0, nlat = 0;
  for (int done = 0, k = 0; done < windows; ++k) {
    const int n = std::min(64, windows - done);
    const Batch b = MakeBatch(src, o, n, Mix(o.seed ^ 0x56414cULL, static_cast<uint64_t>(k)), patterns, false);
    done += n;
    auto [memory, mask] = net.EncodeContext(b.pose6d, b.visible);
    const GaussianParams q = net.Posterior(b.pose6d, memory, mask);
    const GaussianParams p = net.Prior(memory, mask);
    {
      const torch::Tensor dm = q.mu - p.mu;
      const torch::Tensor kd = GaussianKlPerDim(q.mu, q.logvar, p.mu, p.logvar).sum(0);
      if (kl_dims.empty()) kl_dims.assign(static_cast<size_t>(kd.numel()), 0.0);
      for (int64_t j = 0; j < kd.numel(); ++j) kl_dims[static_cast<size_t>(j)] += kd[j].item<double>();
      prior_sigma += torch::exp(0.5 * p.logvar).sum().item<double>();
      post_sigma += torch::exp(0.5 * q.logvar).sum().item<double>();
      offset2 += (dm * torch::exp(-0.5 * p.logvar)).pow(2).sum().item<double>();
      nlat += static_cast<double>(dm.numel());
    }
    const torch::Tensor occ = b.visible.logical_not().transpose(0, 1).to(torch::kFloat32);  // (W, n)
    const torch::Tensor pair = occ.narrow(0, 1, W - 1) * occ.narrow(0, 0, W - 1);           // both frames occluded
    const torch::Tensor R_true = Rotations(b.pose6d);
    const torch::Tensor true_step = RotationAngle(R_true.narrow(0, 1, W - 1), R_true.narrow(0, 0, W - 1)).mean(-1);
    truth_speed += (true_step * pair).sum().item<double>();
    npair += pair.sum().item<double>();
    nocc += occ.sum().item<double>();
    nwin += n;
    // Each row: a list of z (n, latent), scored alone and against each other.
    auto score = [&](int row, const std::vector<torch::Tensor>& zs) {
      torch::Tensor best_w;
      std::vector<torch::Tensor> Rs;
      for (const torch::Tensor& z : zs) {
        const torch::Tensor y = net.Decode(z, memory, mask);
        const torch::Tensor err = (y - b.pose6d).pow(2).sum(-1);  // (W, n)
        const torch::Tensor R = Rotations(y);
        const torch::Tensor angle = RotationAngle(R, R_true).mean(-1);  // (W, n)
        const double m = 1.0 / static_cast<double>(zs.size());
        rec[row] += m * (err * occ).sum().item<double>();
        ang[row] += m * (angle * occ).sum().item<double>();
        const torch::Tensor step = RotationAngle(R.narrow(0, 1, W - 1), R.narrow(0, 0, W - 1)).mean(-1);
        speed[row] += m * (step * pair).sum().item<double>();
        const torch::Tensor per_w = OccludedMean(err, occ);
        best_w = best_w.defined() ? torch::minimum(best_w, per_w) : per_w;
        Rs.push_back(R);
      }
      best[row] += (best_w * occ.sum(0)).sum().item<double>();  // weighted by occluded frames, as rec
      for (size_t i = 0; i < Rs.size(); ++i)
        for (size_t j = i + 1; j < Rs.size(); ++j) {
          const double m = 2.0 / static_cast<double>(Rs.size() * (Rs.size() - 1));
          div[row] += m * (RotationAngle(Rs[i], Rs[j]).mean(-1) * occ).sum().item<double>();
        }
    };
    std::vector<torch::Tensor> post, prior;
    for (int i = 0; i < samples; ++i) {
      post.push_back(q.mu + torch::exp(0.5 * q.logvar) * torch::randn_like(q.mu));
      prior.push_back(p.mu + torch::exp(0.5 * p.logvar) * torch::randn_like(p.mu));
    }
    score(0, {q.mu});
    score(1, post);
    score(2, {p.mu});
    score(3, prior);
    score(4, {q.mu.roll(1, 0)});
    ndiv += occ.sum().item<double>();
  }
  d.windows = static_cast<int>(nwin);
  for (double& v : kl_dims) {
    v /= nwin;
    d.kl += v;
    d.active_dims += v > kActiveDimKl ? 1 : 0;
  }
  d.prior_sigma = prior_sigma / nlat;
  d.posterior_sigma = post_sigma / nlat;
  d.posterior_offset = std::sqrt(offset2 / nlat);
  constexpr double kDeg = 180.0 / M_PI;
  for (int r = 0; r < kRows; ++r) {
    LatentDiagnosisRow row;
    row.z = names[r];
    row.occluded_rec = rec[r] / std::max(1.0, nocc);
    row.occluded_angle_deg = kDeg * ang[r] / std::max(1.0, nocc);
    row.best_occluded_rec = best[r] / std::max(1.0, nocc);
    row.speed_ratio = truth_speed > 0 ? speed[r] / truth_speed : NAN;
    row.diversity_deg = kDeg * div[r] / std::max(1.0, ndiv);
    d.rows.push_back(row);
  }
  return d;
}

std::string LatentDiagnosisText(const LatentDiagnosis& d) {
  std::ostringstream os;
  char b[256];
  std::snprintf(b, sizeof(b),
                "%d windows, %d samples; KL(q || p) %.2f nats, %d dims above %.2f; sigma prior %.3f, posterior %.3f; "
                "(mu_q - mu_p) / sigma_p RMS %.3f\n",
                d.windows, d.samples, d.kl, d.active_dims, kActiveDimKl, d.prior_sigma, d.posterior_sigma, d.posterior_offset);
  os << b;
  os << "| z | occluded 6D error | occluded joint angle (deg) | best of samples, 6D | joint speed / truth (in gap) | "
        "sample diversity (deg) |\n|---|---:|---:|---:|---:|---:|\n";
  for (const LatentDiagnosisRow& r : d.rows) {
    std::snprintf(b, sizeof(b), "| %s | %.4f | %.2f | %.4f | %.3f | %.2f |\n", r.z.c_str(), r.occluded_rec,
                  r.occluded_angle_deg, r.best_occluded_rec, r.speed_ratio, r.diversity_deg);
    os << b;
  }
  return os.str();
}

// InfillerBatchSource (infiller_batches.h): the pipeline above, for other networks.
struct InfillerBatchSource::Impl {
  WindowSource source;
  InfillerTrainOptions options;
};
InfillerBatchSource::InfillerBatchSource(const std::vector<MotionClip>& clips, const InfillerTrainOptions& o, bool mirror)
    : impl_(new Impl{WindowSource(clips, o.model.window(), mirror), o}) {}
InfillerBatchSource::~InfillerBatchSource() = default;
size_t InfillerBatchSource::num_clips() const { return impl_->source.num_clips(); }
int64_t InfillerBatchSource::num_starts() const { return impl_->source.num_starts(); }
InfillerTrainBatch InfillerBatchSource::Make(int batch, uint64_t seed) const {
  // The options' occlusions only (no inference patterns, no rollout: those need the infiller).
  const Batch b = MakeBatch(impl_->source, impl_->options, batch, seed, {}, false);
  return {b.pose6d, b.visible};
}

}  // namespace glamr::nn

#include "src/nn/trajpred_train.h"

#include <nlohmann/json.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/rotation.h"
#include "src/motion/ego_trajectory.h"
#include "src/motion/mirror.h"
#include "src/motion/resample.h"
#include "src/nn/nn_common.h"
#include "src/nn/nn_common_torch.h"
#include "src/nn/infiller.h"
#include "src/nn/trajpred_net.h"

namespace glamr::nn {
namespace {

constexpr const char* kCkptFormat = "glamr-trajpred-ckpt-v1";
constexpr const char* kCsvHeader = "iteration,lr,loss,trans,rot,kl,dphi,val_loss,val_trans_m,seconds\n";

struct ClipData {
  std::string name;
  // Network inputs: [0] the clean clip, [1..] infilled variants; T x input_dim each.
  std::vector<Eigen::MatrixXd> inputs;
  Eigen::MatrixXd trans;     // T x 3
  Eigen::MatrixXd quat;      // T x 4
  int rows() const { return static_cast<int>(trans.rows()); }
};

// Inputs of a body motion: features, plus the visibility column when the network takes it.
Eigen::MatrixXd NetInput(const Eigen::MatrixXd& pose_body, const std::vector<bool>* visible, bool with_visibility) {
  const Eigen::MatrixXd f = TrajInputFeatures(pose_body);
  if (!with_visibility) return f;
  Eigen::MatrixXd x(f.rows(), f.cols() + 1);
  x.leftCols(f.cols()) = f;
  for (Eigen::Index t = 0; t < f.rows(); ++t) x(t, f.cols()) = !visible || (*visible)[t] ? 1.0 : 0.0;
  return x;
}

struct InfillSetup {
  const Infiller* infiller = nullptr;
  int variants = 0;
  const TrajTrainOptions* o = nullptr;
};

ClipData PrepareClip(const MotionClip& c, const InfillSetup& inf, uint64_t clip_seed) {
  ClipData d;
  d.name = c.name;
  const bool vis = inf.o->config.visibility_input;
  d.inputs.push_back(NetInput(c.pose_body, nullptr, vis));
  for (int k = 0; k < inf.variants; ++k) {
    const TrajTrainOptions& o = *inf.o;
    const std::vector<bool> mask =
        RandomOcclusionMask(c.num_frames(), o.gap_min, o.gap_max, o.visible_min, o.visible_max, clip_seed * 131 + k);
    InfillOptions io;
    io.prior_mean = !o.infill_sample;
    io.seed = clip_seed * 131 + k;
    const Eigen::MatrixXd pose = Infill(*inf.infiller, c.pose_body, mask, io).samples.at(0);
    d.inputs.push_back(NetInput(pose, &mask, vis));
  }
  d.trans = c.trans;
  d.quat.resize(c.num_frames(), 4);
  for (int t = 0; t < c.num_frames(); ++t) d.quat.row(t) = rot::AxisAngleToQuat<double>(c.root_orient.row(t).transpose()).transpose();
  return d;
}

}  // namespace

MotionClip TimeWarpClip(const MotionClip& clip, double rate) {
  if (!(rate >= 0.25 && rate <= 4)) throw MakeError("TimeWarpClip: rate ", rate, " is not in [0.25, 4]");
  MotionClip played = clip;
  played.fps = clip.fps * rate;  // the same frames shown faster...
  MotionClip out = ResampleClip(played, clip.fps);  // ... and sampled at the clip's rate again
  out.name = clip.name + "@x" + std::to_string(rate).substr(0, 4);
  return out;
}

namespace {

// Clips of at least min_frames (after any time warp); with mirror, each is followed by its
// left-right mirror, and each of those by its time-warped copies.
std::vector<ClipData> PrepareClips(const std::vector<MotionClip>& clips, int min_frames, bool mirror,
                                   const std::vector<double>& time_warps, const InfillSetup& inf, uint64_t seed, const char* what) {
  std::vector<ClipData> out;
  int n = 0;
  for (const MotionClip& c : clips) {
    if (std::abs(c.fps - 30.0) > 1e-6) throw MakeError("train trajpred: clip '", c.name, "' is at ", c.fps, " fps, expected 30");
    if (c.num_frames() < min_frames) continue;
    if (c.pose_body.rows() != c.num_frames() || c.pose_body.cols() != 69 || c.root_orient.rows() != c.num_frames())
      throw MakeError("train trajpred: clip '", c.name, "' has inconsistent trans/root_orient/pose_body sizes");
    std::vector<MotionClip> versions = {c};
    if (mirror) versions.push_back(MirrorClip(c));
    const size_t played = versions.size();
    for (size_t v = 0; v < played; ++v)
      for (double rate : time_warps) versions.push_back(TimeWarpClip(versions[v], rate));
    for (size_t k = 0; k < versions.size(); ++k)  // the clip seed + 2n and its mirror + 1, as without warps
      if (versions[k].num_frames() >= min_frames) out.push_back(PrepareClip(versions[k], inf, seed + 2 * n + (k < 2 ? k : 7919 * k)));
    ++n;
    if (inf.variants > 0 && !inf.o->quiet && n % 100 == 0)
      std::fprintf(stderr, "train trajpred: infilled %d %s clips\n", n, what);
  }
  return out;
}

// A training or validation window: clip, first frame, input variant.
struct Window {
  int clip, start, variant;
};

struct Batch {
  torch::Tensor features;  // (B, L, 69)
  torch::Tensor target;    // (B, L, D) in output units
  torch::Tensor gt_trans;  // (B, L, 3)
  torch::Tensor gt_rot;    // (B, L, 3, 3)
};

// Targets of one window, re-expressed to start at xy = 0 with heading 0.
void WindowTargets(const ClipData& c, int start, int L, bool ego, Eigen::MatrixXd* target, Eigen::MatrixXd* gt_trans,
                   Eigen::MatrixXd* gt_rot9) {
  Eigen::MatrixXd psi = GlobalToEgoQuat(c.trans.middleRows(start, L), c.quat.middleRows(start, L));
  SetEgoStart(&psi, 0, 0, 0);
  Eigen::MatrixXd aa;
  EgoToGlobal(psi, gt_trans, &aa);
  gt_rot9->resize(L, 9);
  Eigen::MatrixXd d6(L, 6);
  for (int t = 0; t < L; ++t) {
    const Mat3 R = rot::AxisAngleToMatrix<double>(aa.row(t).transpose());
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) (*gt_rot9)(t, 3 * r + k) = R(r, k);
    d6.row(t) = rot::MatrixTo6D(R).transpose();
  }
  if (ego) {
    *target = psi;
  } else {
    target->resize(L, 9);
    *target << *gt_trans, d6;
  }
}

Batch MakeBatch(const std::vector<ClipData>& clips, const std::vector<Window>& windows, int L, const TrajPredConfig& config) {
  const bool ego = config.ego;
  const int B = static_cast<int>(windows.size());
  const int D = ego ? 11 : 9, F = config.input_dim();
  Eigen::MatrixXd feat(B * L, F), target(B * L, D), tr(B * L, 3), rot9(B * L, 9);
  for (int b = 0; b < B; ++b) {
    const ClipData& c = clips[windows[b].clip];
    Eigen::MatrixXd tg, gt, r9;
    WindowTargets(c, windows[b].start, L, ego, &tg, &gt, &r9);
    feat.middleRows(b * L, L) = c.inputs.at(windows[b].variant).middleRows(windows[b].start, L);
    target.middleRows(b * L, L) = tg;
    tr.middleRows(b * L, L) = gt;
    rot9.middleRows(b * L, L) = r9;
  }
  Batch batch;
  batch.features = ToTensor(feat).view({B, L, F});
  batch.target = ToTensor(target).view({B, L, D});
  batch.gt_trans = ToTensor(tr).view({B, L, 3});
  batch.gt_rot = ToTensor(rot9).view({B, L, 3, 3});
  return batch;
}

// Random windows, each clip weighted by its number of window starts; deterministic in the seed.
// With infilled variants, a window takes the clean input with probability clean_fraction.
std::vector<Window> SampleWindows(const std::vector<ClipData>& clips, int L, int B, uint64_t seed, double clean_fraction) {
  std::vector<double> cum;
  double total = 0;
  for (const ClipData& c : clips) cum.push_back(total += c.rows() - L + 1);
  NormalStream rng(seed);
  std::vector<Window> w;
  for (int b = 0; b < B; ++b) {
    const double u = rng.Uniform() * total;
    const int ci = static_cast<int>(std::upper_bound(cum.begin(), cum.end(), u) - cum.begin());
    const int c = std::min(ci, static_cast<int>(clips.size()) - 1);
    const int starts = clips[c].rows() - L + 1;
    const int start = rng.UniformInt(0, starts - 1);
    const int nv = static_cast<int>(clips[c].inputs.size()) - 1;
    int variant = 0;
    if (nv > 0 && rng.Uniform() >= clean_fraction) variant = 1 + rng.UniformInt(0, nv - 1);
    w.push_back({c, start, variant});
  }
  return w;
}

struct LossParts {
  torch::Tensor total, trans, rot, kl, dphi;
};

// Frame 0's absolute slots (xy, heading) are set to the window's start (0, 0, heading 0).
torch::Tensor FixEgoStart(const torch::Tensor& out) {
  torch::Tensor mask = torch::ones({1, 1, 11});
  torch::Tensor fill = torch::zeros({1, 1, 11});
  for (int k : {kEgoDxy, kEgoDxy + 1, kEgoDphi, kEgoDphi + 1}) mask[0][0][k] = 0;
  fill[0][0][kEgoDphi] = 1;
  const int64_t T = out.size(1);
  torch::Tensor m = torch::cat({mask, torch::ones({1, T - 1, 11})}, 1);
  torch::Tensor f = torch::cat({fill, torch::zeros({1, T - 1, 11})}, 1);
  return out * m + f;
}

// eps undefined: z = posterior mean. use_prior: z = prior mean (validation of what inference sees).
// The decoder's output for latent z as a global trajectory (frame 0 at the window's start).
// With target_heading (ego only) the heading slots are the target's, so that the steps are
// integrated along the true heading.
void DecodeToGlobal(TrajPredNet& net, const torch::Tensor& z, const torch::Tensor& ctx, const Batch& batch, bool target_heading,
                    torch::Tensor* tr, torch::Tensor* R, torch::Tensor* dphi) {
  const TrajPredConfig& c = net->config();
  torch::Tensor out = net->Decode(z, ctx);
  if (c.ego) out = FixEgoStart(out);
  if (c.ego && target_heading) out = torch::cat({out.narrow(-1, 0, kEgoDphi), batch.target.narrow(-1, kEgoDphi, 2)}, -1);
  OutputToGlobal(c, out, tr, R, dphi);
}

LossParts ComputeLoss(TrajPredNet& net, const Batch& batch, const torch::Tensor& eps, const TrajTrainOptions& o,
                      bool use_prior, torch::Tensor* trans_err_m = nullptr) {
  const TrajPredConfig& c = net->config();
  const torch::Tensor ctx = net->Context(batch.features);
  const TrajGaussian post = net->Posterior(batch.target, ctx);
  const TrajGaussian prior = net->Prior(ctx);
  torch::Tensor z = use_prior ? prior.mu : post.mu;
  if (!use_prior && eps.defined()) z = post.mu + torch::exp(0.5 * post.logvar) * eps;
  torch::Tensor tr, R, dphi;
  DecodeToGlobal(net, z, ctx, batch, false, &tr, &R, &dphi);
  LossParts l;
  const torch::Tensor d = tr - batch.gt_trans;
  l.trans = (d * d).sum(-1).mean();
  l.rot = SquaredGeodesic(R, batch.gt_rot).mean();
  l.kl = GaussianKl(post.mu, post.logvar, prior.mu, prior.logvar).mean();
  l.dphi = c.ego ? (dphi.narrow(1, 1, dphi.size(1) - 1) * dphi.narrow(1, 1, dphi.size(1) - 1)).mean() : torch::zeros({});
  l.total = l.trans + l.rot + o.kl_weight * l.kl + o.dphi_weight * l.dphi;
  if (!use_prior && o.prior_recon_weight > 0) {
    torch::Tensor tr_p, R_p, dphi_p;
    DecodeToGlobal(net, prior.mu, ctx, batch, o.prior_recon_true_heading, &tr_p, &R_p, &dphi_p);
    const torch::Tensor dp = tr_p - batch.gt_trans;
    l.total = l.total + o.prior_recon_weight * ((dp * dp).sum(-1).mean() + SquaredGeodesic(R_p, batch.gt_rot).mean());
  }
  if (trans_err_m) *trans_err_m = d.norm(2, -1).mean();
  return l;
}

double LearningRate(const TrajTrainOptions& o, int it) {
  const double u = o.iterations > 1 ? static_cast<double>(it) / (o.iterations - 1) : 1.0;
  return o.lr_final + 0.5 * (o.lr - o.lr_final) * (1 + std::cos(M_PI * std::min(1.0, u)));
}

std::string RunKey(const TrajTrainOptions& o) {
  nlohmann::json j = {{"config", TrajPredConfigToJson(o.config)}, {"seed", o.seed}, {"batch", o.batch}, {"seq_len", o.seq_len}};
  if (o.mirror) j["mirror"] = true;  // absent when off, so checkpoints from before the option still resume
  if (!o.time_warps.empty()) j["time_warps"] = o.time_warps;  // likewise
  if (o.prior_recon_weight > 0) j["prior_recon_weight"] = o.prior_recon_weight;  // likewise
  if (o.prior_recon_weight > 0 && o.prior_recon_true_heading) j["prior_recon_true_heading"] = true;
  if (!o.infiller.empty())
    j["infilled"] = {{"variants", o.occlusion_variants}, {"clean_fraction", o.clean_fraction}, {"gaps", {o.gap_min, o.gap_max}},
                     {"visible", {o.visible_min, o.visible_max}}};
  return j.dump();
}

// Copies the weights of `src` into `dst` (same sizes; the context MLP's first layer may gain
// the visibility column, which starts at zero).
void InitFrom(const TrajPredictor& src, TrajPredNet& dst, const std::string& path) {
  torch::NoGradGuard ng;
  const TrajPredNet src_net = ToTorchNet(src);
  auto sp = src_net->named_parameters(true);
  auto sb = src_net->named_buffers(true);
  for (auto& kv : dst->named_parameters(true)) {
    const torch::Tensor* s = sp.find(kv.key());
    if (!s) throw MakeError(path, ": --init-from model has no parameter '", kv.key(), "'");
    torch::Tensor d = kv.value();
    if (s->sizes() == d.sizes()) {
      d.copy_(*s);
    } else if (d.dim() == 2 && s->dim() == 2 && d.size(0) == s->size(0) && d.size(1) == s->size(1) + 1) {
      d.zero_();
      d.narrow(1, 0, s->size(1)).copy_(*s);
    } else {
      throw MakeError(path, ": --init-from parameter '", kv.key(), "' has another size than this run's network (",
                      s->sizes(), " vs ", d.sizes(), ")");
    }
  }
  for (auto& kv : dst->named_buffers(true)) {
    const torch::Tensor* s = sb.find(kv.key());
    if (s && s->sizes() == kv.value().sizes()) kv.value().copy_(*s);
  }
}

// Loss curves: log10 of the training loss (blue) and validation loss (red dots) per iteration.
void WritePlot(const std::string& path, const std::string& csv) {
  std::vector<double> it, loss, vit, vloss;
  std::istringstream is(csv);
  std::string line;
  std::getline(is, line);  // header
  while (std::getline(is, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string tok;
    while (std::getline(ss, tok, ',')) f.push_back(tok);
    if (f.size() < 8) continue;
    const double x = std::atof(f[0].c_str());
    if (!f[2].empty()) {
      it.push_back(x);
      loss.push_back(std::log10(std::max(1e-8, std::atof(f[2].c_str()))));
    }
    if (!f[7].empty()) {
      vit.push_back(x);
      vloss.push_back(std::log10(std::max(1e-8, std::atof(f[7].c_str()))));
    }
  }
  if (it.empty()) return;
  const int W = 900, H = 500, L = 70, R = 20, Tm = 30, Bm = 50;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double x1 = it.back(), y0 = 1e9, y1 = -1e9;
  for (double v : loss) y0 = std::min(y0, v), y1 = std::max(y1, v);
  for (double v : vloss) y0 = std::min(y0, v), y1 = std::max(y1, v);
  for (double v : vit) x1 = std::max(x1, v);
  y0 = std::floor(y0 * 2) / 2;
  y1 = std::ceil(y1 * 2) / 2;
  if (y1 <= y0) y1 = y0 + 0.5;
  if (x1 <= 0) x1 = 1;
  auto px = [&](double x, double y) {
    return cv::Point(L + static_cast<int>((W - L - R) * x / x1), H - Bm - static_cast<int>((H - Tm - Bm) * (y - y0) / (y1 - y0)));
  };
  cv::rectangle(img, cv::Point(L, Tm), cv::Point(W - R, H - Bm), cv::Scalar(0, 0, 0), 1);
  for (double y = y0; y <= y1 + 1e-9; y += 0.5) {
    const cv::Point p = px(0, y);
    cv::line(img, p, cv::Point(W - R, p.y), cv::Scalar(220, 220, 220), 1);
    char buf[32];
    std::snprintf(buf, sizeof(buf), "1e%.1f", y);
    cv::putText(img, buf, cv::Point(5, p.y + 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1);
  }
  for (int k = 0; k <= 4; ++k) {
    const double x = x1 * k / 4;
    const cv::Point p = px(x, y0);
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.0f", x);
    cv::putText(img, buf, cv::Point(p.x - 15, H - Bm + 20), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1);
  }
  for (size_t k = 1; k < it.size(); ++k) cv::line(img, px(it[k - 1], loss[k - 1]), px(it[k], loss[k]), cv::Scalar(200, 80, 0), 2);
  for (size_t k = 0; k < vit.size(); ++k) cv::circle(img, px(vit[k], vloss[k]), 4, cv::Scalar(0, 0, 220), -1);
  cv::putText(img, "trajectory predictor: training loss (blue), validation loss (red), log10", cv::Point(L, 20),
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1);
  cv::putText(img, "iteration", cv::Point(W / 2 - 30, H - 10), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1);
  std::vector<uchar> png;
  if (!cv::imencode(".png", img, png)) throw MakeError(path, ": could not encode the training plot as PNG");
  AtomicWriteFile(path, png.data(), png.size());
}

}  // namespace

std::vector<bool> RandomOcclusionMask(int T, int gap_min, int gap_max, int visible_min, int visible_max, uint64_t seed) {
  if (T < 0 || gap_min < 1 || gap_max < gap_min || visible_min < 1 || visible_max < visible_min)
    throw MakeError("RandomOcclusionMask: invalid ranges (T ", T, ", gaps [", gap_min, ", ", gap_max, "], visible [", visible_min,
                    ", ", visible_max, "])");
  std::vector<bool> m(T, true);
  NormalStream rng(seed);
  bool seen = rng.Uniform() >= 0.25;
  for (int t = 0; t < T;) {
    const int len = seen ? rng.UniformInt(visible_min, visible_max) : rng.UniformInt(gap_min, gap_max);
    for (int k = t; k < std::min(T, t + len); ++k) m[k] = seen;
    t += len;
    seen = !seen;
  }
  if (T > 0 && std::none_of(m.begin(), m.end(), [](bool b) { return b; })) m[T - 1] = true;
  return m;
}

TrajTrainResult TrainTrajPredictor(const std::vector<MotionClip>& train_clips, const std::vector<MotionClip>& val_clips,
                                   const TrajTrainOptions& o) {
  if (o.out.empty()) throw Error("train trajpred: no output path (--out)");
  if (o.seq_len < 2) throw MakeError("train trajpred: seq_len ", o.seq_len, " must be at least 2");
  if (o.batch < 1 || o.iterations < 1) throw MakeError("train trajpred: batch and iterations must be at least 1");
  if (!(o.prior_recon_weight >= 0) || !std::isfinite(o.prior_recon_weight))
    throw MakeError("train trajpred: prior_recon_weight ", o.prior_recon_weight, " must be finite and >= 0");
  if (o.prior_recon_true_heading && !(o.prior_recon_weight > 0))
    throw MakeError("train trajpred: prior_recon_true_heading needs prior_recon_weight > 0");
  if (o.prior_recon_true_heading && !o.config.ego)
    throw MakeError("train trajpred: prior_recon_true_heading needs the ego variant (the no-ego output has no steps to integrate)");
  CheckTrajPredConfig(o.config);
  const auto wall0 = std::chrono::steady_clock::now();
  torch::set_num_threads(std::max(1, o.threads));
  const int L = o.seq_len;
  std::unique_ptr<Infiller> infiller;
  InfillSetup inf;
  inf.o = &o;
  if (!o.infiller.empty()) {
    if (!o.config.visibility_input) throw Error("train trajpred: training on infilled input (--infiller) needs the visibility input");
    if (o.occlusion_variants < 1) throw MakeError("train trajpred: occlusion_variants ", o.occlusion_variants, " must be at least 1");
    if (!(o.clean_fraction >= 0 && o.clean_fraction <= 1))
      throw MakeError("train trajpred: clean_fraction ", o.clean_fraction, " must be in [0, 1]");
    if (o.gap_min < 1 || o.gap_max < o.gap_min || o.visible_min < 1 || o.visible_max < o.visible_min)
      throw MakeError("train trajpred: occlusion ranges gaps [", o.gap_min, ", ", o.gap_max, "] visible [", o.visible_min, ", ",
                      o.visible_max, "] are not valid ranges of at least 1 frame");
    infiller = std::make_unique<Infiller>(Infiller::Load(o.infiller));
    inf.infiller = infiller.get();
    inf.variants = o.occlusion_variants;
  }
  const std::vector<ClipData> train = PrepareClips(train_clips, L, o.mirror, o.time_warps, inf, o.seed * 1000 + 17, "training");
  InfillSetup vinf = inf;
  vinf.variants = std::min(1, inf.variants);
  const std::vector<ClipData> val = PrepareClips(val_clips, L, false, {}, vinf, 999331, "validation");
  if (train.empty()) throw MakeError("train trajpred: no training clip has at least ", L, " frames (", train_clips.size(), " clips given)");
  int64_t train_frames = 0;
  for (const ClipData& c : train) train_frames += c.rows();
  if (!o.quiet)
    std::fprintf(stderr, "train trajpred: %zu training clips%s (%.1f min), %zu validation clips, variant %s\n", train.size(),
                 o.mirror ? " with their mirrors" : "",
                 train_frames / 30.0 / 60.0, val.size(), o.config.ego ? "ego" : "no-ego");

  // Fixed validation windows: consecutive windows of every validation clip, at most 128.
  std::vector<Window> val_windows;
  for (size_t c = 0; c < val.size() && val_windows.size() < 128; ++c)
    for (int s = 0; s + L <= val[c].rows() && val_windows.size() < 128; s += L)
      val_windows.push_back({static_cast<int>(c), s, static_cast<int>(val[c].inputs.size()) - 1});

  TrajPredNet net = NewTrajPredNet(o.config, o.seed);
  if (!o.init_from.empty() && !(o.resume && std::filesystem::exists(o.out + ".ckpt"))) {
    const TrajPredictor src = TrajPredictor::Load(o.init_from);
    TrajPredConfig a = src.config(), b = o.config;
    a.visibility_input = b.visibility_input = false;
    if (TrajPredConfigToJson(a) != TrajPredConfigToJson(b))
      throw MakeError(o.init_from, ": --init-from model's sizes ", TrajPredConfigToJson(src.config()), " differ from this run's ",
                      TrajPredConfigToJson(o.config));
    InitFrom(src, net, o.init_from);
    if (!o.quiet) std::fprintf(stderr, "train trajpred: weights initialised from %s\n", o.init_from.c_str());
  }
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(o.lr));
  const std::string ckpt = o.out + ".ckpt", csv_path = o.out + ".csv", png_path = o.out + ".png";
  int start_it = 0;
  double prior_seconds = 0;
  std::string csv = kCsvHeader;
  if (o.resume && std::filesystem::exists(ckpt)) {
    torch::serialize::InputArchive a;
    LoadArchive(ckpt, &a);
    if (ReadArchiveString(a, "format", ckpt) != kCkptFormat) throw MakeError(ckpt, ": field 'format' is not '", kCkptFormat, "'");
    if (ReadArchiveString(a, "run", ckpt) != RunKey(o))
      throw MakeError(ckpt, ": field 'run' (configuration, seed, batch, seq_len) differs from this run's: ",
                      ReadArchiveString(a, "run", ckpt), " vs ", RunKey(o));
    ReadModule(a, "net.", ckpt, net.get());
    torch::serialize::InputArchive oa;
    a.read("optimizer", oa);
    optimizer.load(oa);
    c10::IValue v;
    if (!a.try_read("iteration", v) || !v.isInt()) throw MakeError(ckpt, ": field 'iteration' missing");
    start_it = static_cast<int>(v.toInt());
    if (!a.try_read("seconds", v) || !v.isDouble()) throw MakeError(ckpt, ": field 'seconds' missing");
    prior_seconds = v.toDouble();
    csv = ReadArchiveString(a, "log", ckpt);
    if (!o.quiet) std::fprintf(stderr, "train trajpred: resumed from %s at iteration %d\n", ckpt.c_str(), start_it);
  }

  TrajTrainResult result;
  result.val_loss = std::numeric_limits<double>::quiet_NaN();
  result.val_trans_m = std::numeric_limits<double>::quiet_NaN();
  auto seconds_now = [&] {
    return prior_seconds + std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  };
  auto metadata = [&](int done) {
    nlohmann::json j = {{"variant", o.config.ego ? "ego" : "no-ego"},
                        {"config", nlohmann::json::parse(TrajPredConfigToJson(o.config))},
                        {"iterations_done", done},
                        {"iterations_planned", o.iterations},
                        {"batch", o.batch},
                        {"seq_len", o.seq_len},
                        {"mirror", o.mirror},
                        {"time_warps", o.time_warps},
                        {"lr", o.lr},
                        {"lr_final", o.lr_final},
                        {"kl_weight", o.kl_weight},
                        {"dphi_weight", o.dphi_weight},
                        {"prior_recon_weight", o.prior_recon_weight},
                        {"prior_recon_true_heading", o.prior_recon_true_heading},
                        {"seed", o.seed},
                        {"threads", o.threads},
                        {"train_clips", train.size()},
                        {"train_minutes", train_frames / 30.0 / 60.0},
                        {"val_clips", val.size()},
                        {"train_seconds", seconds_now()},
                        {"train_loss", result.train_loss},
                        {"data", o.data_description}};
    if (!o.infiller.empty())
      j["infilled_input"] = {{"infiller", o.infiller},
                             {"infill_sample", o.infill_sample},
                             {"occlusion_variants", o.occlusion_variants},
                             {"clean_fraction", o.clean_fraction},
                             {"gaps", {o.gap_min, o.gap_max}},
                             {"visible", {o.visible_min, o.visible_max}}};
    if (!o.init_from.empty()) j["init_from"] = o.init_from;
    if (!std::isnan(result.val_loss)) {
      j["val_loss"] = result.val_loss;
      j["val_prior_mean_trans_m"] = result.val_trans_m;
    }
    return j.dump(2);
  };
  auto save_checkpoint = [&](int done) {
    torch::serialize::OutputArchive a;
    a.write("format", c10::IValue(std::string(kCkptFormat)));
    a.write("run", c10::IValue(RunKey(o)));
    a.write("iteration", c10::IValue(static_cast<int64_t>(done)));
    a.write("seconds", c10::IValue(seconds_now()));
    a.write("log", c10::IValue(csv));
    WriteModule(*net, "net.", &a);
    torch::serialize::OutputArchive oa;
    optimizer.save(oa);
    a.write("optimizer", oa);
    SaveArchive(a, ckpt);
    net->eval();
    SaveWeightsFile(*net, kTrajPredFormat, TrajPredConfigToJson(o.config), metadata(done), o.out);
    net->train();
    AtomicWriteFile(csv_path, csv);
    WritePlot(png_path, csv);
  };
  auto validate = [&]() {
    if (val_windows.empty()) return;
    torch::NoGradGuard ng;
    net->eval();
    double loss = 0, terr = 0;
    int n = 0;
    for (size_t b = 0; b < val_windows.size(); b += 32) {
      const std::vector<Window> w(val_windows.begin() + b, val_windows.begin() + std::min(val_windows.size(), b + 32));
      const Batch batch = MakeBatch(val, w, L, o.config);
      const LossParts l = ComputeLoss(net, batch, torch::Tensor(), o, false);
      torch::Tensor te;
      ComputeLoss(net, batch, torch::Tensor(), o, true, &te);
      loss += l.total.item<double>() * w.size();
      terr += te.item<double>() * w.size();
      n += static_cast<int>(w.size());
    }
    result.val_loss = loss / n;
    result.val_trans_m = terr / n;
    net->train();
  };

  net->train();
  double acc[5] = {0, 0, 0, 0, 0};
  int acc_n = 0;
  int it = start_it;
  bool stopped = false;
  for (; it < o.iterations; ++it) {
    const double lr = LearningRate(o, it);
    for (auto& g : optimizer.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
    const uint64_t it_seed = o.seed * 1000003ULL + static_cast<uint64_t>(it);
    const Batch batch = MakeBatch(train, SampleWindows(train, L, o.batch, it_seed, o.clean_fraction), L, o.config);
    NormalStream rng(it_seed ^ 0x5bd1e995ULL);
    std::vector<float> e(static_cast<size_t>(o.batch) * o.config.latent);
    for (float& x : e) x = static_cast<float>(rng.Next());
    const torch::Tensor eps = torch::tensor(e).view({o.batch, o.config.latent});
    optimizer.zero_grad();
    const LossParts l = ComputeLoss(net, batch, eps, o, false);
    l.total.backward();
    torch::nn::utils::clip_grad_norm_(net->parameters(), o.grad_clip);
    optimizer.step();
    acc[0] += l.total.item<double>();
    acc[1] += l.trans.item<double>();
    acc[2] += l.rot.item<double>();
    acc[3] += l.kl.item<double>();
    acc[4] += l.dphi.item<double>();
    ++acc_n;
    const int done = it + 1;
    const bool do_val = done % o.val_every == 0 || done == o.iterations;
    if (do_val) validate();
    if (done % o.log_every == 0 || do_val || done == o.iterations) {
      result.train_loss = acc[0] / acc_n;
      char line[512];
      std::snprintf(line, sizeof(line), "%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,", done, lr, acc[0] / acc_n, acc[1] / acc_n,
                    acc[2] / acc_n, acc[3] / acc_n, acc[4] / acc_n);
      std::string row = line;
      if (do_val && !std::isnan(result.val_loss)) {
        std::snprintf(line, sizeof(line), "%.6g,%.6g,", result.val_loss, result.val_trans_m);
        row += line;
      } else {
        row += ",,";
      }
      std::snprintf(line, sizeof(line), "%.1f\n", seconds_now());
      row += line;
      csv += row;
      if (!o.quiet) std::fprintf(stderr, "  it %d loss %.4f (trans %.4f rot %.4f kl %.2f) val %.4f val_trans %.3f m  %.0f s\n", done,
                                 acc[0] / acc_n, acc[1] / acc_n, acc[2] / acc_n, acc[3] / acc_n, result.val_loss,
                                 result.val_trans_m, seconds_now());
      for (double& a : acc) a = 0;
      acc_n = 0;
    }
    if (done % o.checkpoint_every == 0 || done == o.iterations) save_checkpoint(done);
    if (o.max_minutes > 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count() > 60 * o.max_minutes) {
      if (done % o.checkpoint_every != 0 && done != o.iterations) save_checkpoint(done);
      it = done;
      stopped = done < o.iterations;
      break;
    }
  }
  if (start_it >= o.iterations) {
    // Nothing left to do: still write the model so that --resume of a finished run is idempotent.
    net->eval();
    SaveWeightsFile(*net, kTrajPredFormat, TrajPredConfigToJson(o.config), metadata(start_it), o.out);
  }
  result.iterations_done = std::max(it, start_it);
  result.finished = !stopped;
  result.seconds = seconds_now();
  return result;
}

}  // namespace glamr::nn

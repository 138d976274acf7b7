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
  WindowSource(const std::vector<MotionClip>& clips, int window, bool mirror) : window_(window) {
    for (const MotionClip& clip : clips) {
      if (clip.pose_body.cols() != 3 * kBodyJoints)
        throw MakeError("clip '", clip.name, "': pose_body has ", clip.pose_body.cols(), " columns, expected 69");
      if (clip.num_frames() < window) continue;
      poses_.push_back(ToTensor(AxisAngleRowsTo6D(clip.pose_body)));
      mirrored_.push_back(mirror ? ToTensor(AxisAngleRowsTo6D(MirrorPoseBody(clip.pose_body))) : torch::Tensor());
      total_ += clip.num_frames() - window + 1;
      cumulative_.push_back(total_);
    }
  }
  int64_t num_starts() const { return total_; }
  size_t num_clips() const { return poses_.size(); }

  // Copies a random window into dst (W, 138); mirrored with probability 1/2 when enabled.
  void Sample(NormalStream& rng, float* dst) const {
    const int64_t g = static_cast<int64_t>(rng.Uniform() * static_cast<double>(total_));
    const size_t c = static_cast<size_t>(std::upper_bound(cumulative_.begin(), cumulative_.end(), g) - cumulative_.begin());
    const int64_t start = g - (c == 0 ? 0 : cumulative_[c - 1]);
    const bool mirror = mirrored_[c].defined() && rng.Uniform() < 0.5;
    const torch::Tensor& src = mirror ? mirrored_[c] : poses_[c];
    std::copy_n(src.data_ptr<float>() + start * kPose6D, static_cast<size_t>(window_) * kPose6D, dst);
  }

 private:
  int window_;
  std::vector<torch::Tensor> poses_, mirrored_;
  std::vector<int64_t> cumulative_;
  int64_t total_ = 0;
};

struct Batch {
  torch::Tensor pose6d;   // (W, B, 138)
  torch::Tensor visible;  // (B, W) bool
};

// The occlusion distribution of training and validation, as stored in checkpoints.
nlohmann::json OcclusionKey(const InfillerTrainOptions& o, double extrapolate_prob) {
  return {{"min", o.min_occlusion}, {"max", o.max_occlusion}, {"start_prob", o.start_occlusion_prob},
          {"extrapolate_prob", extrapolate_prob}};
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

namespace {

Batch MakeBatch(const WindowSource& source, const InfillerTrainOptions& o, int batch, uint64_t seed) {
  const int W = o.model.window();
  NormalStream rng(seed);
  std::vector<float> buf(static_cast<size_t>(batch) * W * kPose6D);
  torch::Tensor visible = torch::ones({batch, W}, torch::kBool);
  auto vis = visible.accessor<bool, 2>();
  for (int b = 0; b < batch; ++b) {
    source.Sample(rng, buf.data() + static_cast<size_t>(b) * W * kPose6D);
    const auto [start, len] = SampleOcclusion(o, rng);
    for (int t = start; t < start + len; ++t) vis[b][t] = false;
  }
  // (B, W, 138) -> (W, B, 138)
  torch::Tensor x = torch::from_blob(buf.data(), {batch, W, kPose6D}, torch::kFloat32).transpose(0, 1).contiguous();
  return {x, visible};
}

struct Losses {
  torch::Tensor total, rec, kl, occluded_rec;
};

// rec: squared 6D error summed over the pose, mean over frames and windows; kl summed over
// the latent, mean over windows. occluded_rec: rec restricted to the occluded frames.
Losses ComputeLosses(InfillerNetImpl& net, const Batch& b, double kl_weight, bool sample_z) {
  auto [memory, mask] = net.EncodeContext(b.pose6d, b.visible);
  const GaussianParams q = net.Posterior(b.pose6d, memory, mask);
  const GaussianParams p = net.Prior(memory, mask);
  torch::Tensor z = q.mu;
  if (sample_z) z = q.mu + torch::exp(0.5 * q.logvar) * torch::randn_like(q.mu);
  const torch::Tensor y = net.Decode(z, memory, mask);
  const torch::Tensor err = (y - b.pose6d).pow(2).sum(-1);  // (W, B)
  Losses l;
  l.rec = err.mean();
  l.kl = GaussianKl(q.mu, q.logvar, p.mu, p.logvar).mean();
  l.total = l.rec + kl_weight * l.kl;
  const torch::Tensor occ = b.visible.logical_not().transpose(0, 1).to(torch::kFloat32);
  l.occluded_rec = (err * occ).sum() / occ.sum().clamp_min(1.0);
  return l;
}

struct ValResult {
  double loss = 0, rec = 0, kl = 0, prior_occluded_rec = 0;
};

// Posterior-mean reconstruction + KL (the selection criterion), and the occluded-frame error
// when z is the prior mean (what inference with --prior-mean does).
ValResult Validate(InfillerNetImpl& net, const std::vector<Batch>& batches, double kl_weight) {
  torch::NoGradGuard no_grad;
  net.eval();
  ValResult r;
  double n = 0;
  for (const Batch& b : batches) {
    const Losses l = ComputeLosses(net, b, kl_weight, /*sample_z=*/false);
    auto [memory, mask] = net.EncodeContext(b.pose6d, b.visible);
    const GaussianParams p = net.Prior(memory, mask);
    const torch::Tensor y = net.Decode(p.mu, memory, mask);
    const torch::Tensor err = (y - b.pose6d).pow(2).sum(-1);
    const torch::Tensor occ = b.visible.logical_not().transpose(0, 1).to(torch::kFloat32);
    const double w = static_cast<double>(b.visible.size(0));
    r.loss += w * l.total.item<double>();
    r.rec += w * l.rec.item<double>();
    r.kl += w * l.kl.item<double>();
    r.prior_occluded_rec += w * ((err * occ).sum() / occ.sum().clamp_min(1.0)).item<double>();
    n += w;
  }
  net.train();
  r.loss /= n;
  r.rec /= n;
  r.kl /= n;
  r.prior_occluded_rec /= n;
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

  const WindowSource train_src(train, W, o.mirror);
  if (train_src.num_clips() == 0) throw MakeError("train infiller: no training clip has at least ", W, " frames");
  const WindowSource val_src(val.empty() ? train : val, W, false);
  if (val_src.num_clips() == 0) throw MakeError("train infiller: no validation clip has at least ", W, " frames");
  if (val.empty()) say("warning: no validation clips; validating on training windows");
  std::vector<Batch> val_batches;
  for (int done = 0, k = 0; done < o.val_windows; ++k) {
    const int n = std::min(o.batch_size, o.val_windows - done);
    val_batches.push_back(MakeBatch(val_src, o, n, Mix(o.seed ^ 0x56414cULL, static_cast<uint64_t>(k))));
    done += n;
  }

  const std::string work = o.work_dir.empty() ? o.out + ".train" : o.work_dir;
  std::filesystem::create_directories(work);
  InfillerTrainReport rep;
  rep.checkpoint = work + "/checkpoint.pt";
  rep.log_csv = work + "/log.csv";
  rep.plot_png = work + "/loss.png";
  rep.train_windows_available = static_cast<int>(train_src.num_starts());

  Infiller model(o.model, o.seed);
  InfillerNetImpl& net = *model.impl().net;
  net.train();
  torch::optim::Adam adam(net.parameters(), torch::optim::AdamOptions(o.lr));
  int step = 0;
  double elapsed = 0.0, best_val = std::numeric_limits<double>::infinity();
  int best_step = 0;
  std::vector<LogRow> rows;
  const std::string config_json = InfillerConfigToJson(o.model);
  // The occlusion distribution of training and validation; when a resumed run changes it, the
  // validation losses are no longer comparable, so selection of the best weights starts over.
  const nlohmann::json occlusion_key = OcclusionKey(o, o.extrapolate_prob);

  if (o.resume && std::filesystem::exists(rep.checkpoint)) {
    torch::serialize::InputArchive a;
    LoadArchive(rep.checkpoint, &a);
    if (ReadArchiveString(a, "format", rep.checkpoint) != kCheckpointFormat)
      throw MakeError(rep.checkpoint, ": not an infiller training checkpoint");
    if (ReadArchiveString(a, "config", rep.checkpoint) != config_json)
      throw MakeError(rep.checkpoint, ": checkpoint was trained with another network configuration (",
                      ReadArchiveString(a, "config", rep.checkpoint), "); use another --work-dir or --no-resume");
    ReadModule(a, "net.", rep.checkpoint, &net);
    torch::serialize::InputArchive opt;
    if (!a.try_read("optimizer", opt)) throw MakeError(rep.checkpoint, ": optimizer state missing");
    adam.load(opt);
    const nlohmann::json st = nlohmann::json::parse(ReadArchiveString(a, "state", rep.checkpoint));
    step = st.at("step").get<int>();
    elapsed = st.at("seconds").get<double>();
    best_val = st.at("best_val_loss").get<double>();
    best_step = st.at("best_step").get<int>();
    rows = ParseCsv(ReadArchiveString(a, "log_csv", rep.checkpoint), rep.checkpoint);
    say("resumed from " + rep.checkpoint + " at step " + std::to_string(step));
    // Checkpoints from before extrapolate_prob existed were trained without it.
    const nlohmann::json old_key = st.value("occlusion", OcclusionKey(o, 0.0));
    if (old_key != occlusion_key) {
      say("occlusion settings changed (" + old_key.dump() + " -> " + occlusion_key.dump() +
          "): the best-validation selection starts over at step " + std::to_string(step));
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
                        {"grad_clip", o.grad_clip},
                        {"occlusion", {o.min_occlusion, o.max_occlusion}},
                        {"extrapolate_prob", o.extrapolate_prob},
                        {"mirror", o.mirror},
                        {"val_loss", val_loss},
                        {"train_clips", train_src.num_clips()},
                        {"train_window_starts", train_src.num_starts()},
                        {"val_clips", val_src.num_clips()},
                        {"sources", o.sources_note}};
    return m.dump();
  };
  auto save_checkpoint = [&]() {
    torch::serialize::OutputArchive a;
    a.write("format", c10::IValue(std::string(kCheckpointFormat)));
    a.write("config", c10::IValue(config_json));
    WriteModule(net, "net.", &a);
    torch::serialize::OutputArchive opt;
    adam.save(opt);
    a.write("optimizer", opt);
    nlohmann::json st = {{"step", step}, {"seconds", elapsed}, {"best_val_loss", best_val}, {"best_step", best_step},
                         {"occlusion", occlusion_key}};
    a.write("state", c10::IValue(st.dump()));
    a.write("log_csv", c10::IValue(CsvText(rows)));
    SaveArchive(a, rep.checkpoint);
    AtomicWriteFile(rep.log_csv, CsvText(rows));
    WritePlot(rows, rep.plot_png);
  };
  auto validate = [&](const LogRow& base) {
    const ValResult v = Validate(net, val_batches, o.kl_weight);
    LogRow r = base;
    r.val_loss = v.loss;
    r.val_rec = v.rec;
    r.val_kl = v.kl;
    r.val_prior_occluded_rec = v.prior_occluded_rec;
    rows.push_back(r);
    if (v.loss < best_val) {
      best_val = v.loss;
      best_step = step;
      model.Save(o.out, metadata(step, v.loss));
    }
    char b[256];
    std::snprintf(b, sizeof(b), "step %d  %.0f s  train %.4f  val %.4f (rec %.4f kl %.2f)  prior-mean occluded %.4f%s", step,
                  elapsed, base.train_loss, v.loss, v.rec, v.kl, v.prior_occluded_rec, best_step == step ? "  *best" : "");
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
    const Batch b = MakeBatch(train_src, o, o.batch_size, Mix(o.seed, static_cast<uint64_t>(step)));
    adam.zero_grad();
    const Losses l = ComputeLosses(net, b, o.kl_weight, /*sample_z=*/true);
    l.total.backward();
    torch::nn::utils::clip_grad_norm_(net.parameters(), o.grad_clip);
    adam.step();
    ++step;
    elapsed += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    acc_loss += l.total.item<double>();
    acc_rec += l.rec.item<double>();
    acc_kl += l.kl.item<double>();
    ++acc_n;
    rep.last_train_loss = l.total.item<double>();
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
  const Batch b = MakeBatch(impl_->source, impl_->options, batch, seed);
  return {b.pose6d, b.visible};
}

}  // namespace glamr::nn

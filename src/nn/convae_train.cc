#include "src/nn/convae_train.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>

#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/nn/convae_net.h"
#include "src/nn/infiller_batches.h"
#include "src/nn/nn_common_torch.h"

namespace glamr::nn {
namespace {

constexpr const char* kCheckpointFormat = "glamr-convae-train-v1";

uint64_t SplitMix(uint64_t a, uint64_t b) {
  uint64_t z = a * 0xD1B54A32D192ED03ULL + b + 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

struct Losses {
  torch::Tensor all, occluded;
};

// Squared 6D error summed over the pose: mean over all frames, and over the occluded ones.
Losses ComputeLosses(ConvAeNetImpl& net, const InfillerTrainBatch& b) {
  const torch::Tensor err = (net.Forward(b.pose6d, b.visible) - b.pose6d).pow(2).sum(-1);  // (W, B)
  const torch::Tensor occ = b.visible.logical_not().transpose(0, 1).to(torch::kFloat32);
  return {err.mean(), (err * occ).sum() / occ.sum().clamp_min(1.0)};
}

}  // namespace

ConvAeTrainReport TrainConvAe(const std::vector<MotionClip>& train, const std::vector<MotionClip>& val,
                              const ConvAeTrainOptions& o, const std::function<void(const std::string&)>& log) {
  CheckConvAeConfig(o.model);
  if (o.out.empty()) throw Error("train convae: no output path (--out)");
  if (o.batch_size < 1 || o.max_steps < 1 || o.val_every < 1 || o.log_every < 1 || o.val_windows < 1)
    throw Error("train convae: batch size, steps, val/log intervals and val windows must be positive");
  InfillerTrainOptions data = o.data;
  data.model.context = o.model.context;
  data.model.infill = o.model.infill;
  data.model.lookahead = o.model.lookahead;
  const int W = o.model.window();
  if (data.min_occlusion < 1 || data.max_occlusion < data.min_occlusion || data.max_occlusion > W)
    throw MakeError("train convae: occlusion lengths [", data.min_occlusion, ", ", data.max_occlusion,
                    "] must satisfy 1 <= min <= max <= window ", W);
  // The learning-rate schedule is the infiller's (InfillerLearningRate).
  InfillerTrainOptions schedule;
  schedule.lr = o.lr;
  schedule.lr_final = o.lr_final;
  schedule.warmup_steps = o.warmup_steps;
  schedule.max_steps = o.max_steps;
  if (o.threads > 0) torch::set_num_threads(o.threads);
  auto say = [&](const std::string& s) {
    if (log) log(s);
  };

  const InfillerBatchSource train_src(train, data, data.mirror);
  if (train_src.num_clips() == 0) throw MakeError("train convae: no training clip has at least ", W, " frames");
  const InfillerBatchSource val_src(val.empty() ? train : val, data, false);
  if (val_src.num_clips() == 0) throw MakeError("train convae: no validation clip has at least ", W, " frames");
  if (val.empty()) say("warning: no validation clips; validating on training windows");
  std::vector<InfillerTrainBatch> val_batches;
  for (int done = 0, k = 0; done < o.val_windows; ++k) {
    const int n = std::min(o.batch_size, o.val_windows - done);
    val_batches.push_back(val_src.Make(n, SplitMix(o.seed ^ 0x56414cULL, static_cast<uint64_t>(k))));
    done += n;
  }

  const std::string work = o.work_dir.empty() ? o.out + ".train" : o.work_dir;
  std::filesystem::create_directories(work);
  ConvAeTrainReport rep;
  rep.checkpoint = work + "/checkpoint.pt";
  rep.log_csv = work + "/log.csv";

  ConvAe model(o.model, o.seed);
  ConvAeNetImpl& net = *model.impl().net;
  net.train();
  torch::optim::Adam adam(net.parameters(), torch::optim::AdamOptions(o.lr));
  int step = 0;
  double elapsed = 0.0, best_val = std::numeric_limits<double>::infinity(), best_occ = 0.0;
  int best_step = 0;
  std::string csv = "step,seconds,lr,train_loss,train_occluded,val_loss,val_occluded\n";
  const std::string config_json = ConvAeConfigToJson(o.model);
  const nlohmann::json data_key = {{"min", data.min_occlusion}, {"max", data.max_occlusion},
                                   {"start_prob", data.start_occlusion_prob}, {"extrapolate_prob", data.extrapolate_prob},
                                   {"mirror", data.mirror}};

  if (o.resume && std::filesystem::exists(rep.checkpoint)) {
    torch::serialize::InputArchive a;
    LoadTrainingCheckpoint(rep.checkpoint, kCheckpointFormat, "a ConvAE training checkpoint", config_json, &net, &adam, &a);
    const nlohmann::json st = nlohmann::json::parse(ReadArchiveString(a, "state", rep.checkpoint));
    step = st.at("step").get<int>();
    elapsed = st.at("seconds").get<double>();
    best_val = st.at("best_val_loss").get<double>();
    best_occ = st.at("best_val_occluded").get<double>();
    best_step = st.at("best_step").get<int>();
    csv = ReadArchiveString(a, "log_csv", rep.checkpoint);
    say("resumed from " + rep.checkpoint + " at step " + std::to_string(step));
    if (st.value("data", nlohmann::json()) != data_key) {
      say("occlusion settings changed: the best-validation selection starts over at step " + std::to_string(step));
      best_val = std::numeric_limits<double>::infinity();
      best_step = step;
    }
  }

  auto metadata = [&](double val_loss, double val_occ) {
    return nlohmann::json{{"trained_steps", step},       {"train_seconds", elapsed},
                          {"seed", o.seed},              {"batch_size", o.batch_size},
                          {"lr", o.lr},                  {"lr_final", o.lr_final},
                          {"occlusion", data_key},       {"val_loss", val_loss},
                          {"val_occluded", val_occ},     {"train_clips", train_src.num_clips()},
                          {"train_window_starts", train_src.num_starts()}, {"val_clips", val_src.num_clips()},
                          {"sources", o.sources_note}}
        .dump();
  };
  auto save_checkpoint = [&]() {
    const nlohmann::json st = {{"step", step},         {"seconds", elapsed},           {"best_val_loss", best_val},
                               {"best_step", best_step}, {"best_val_occluded", best_occ}, {"data", data_key}};
    SaveTrainingCheckpoint(rep.checkpoint, kCheckpointFormat, config_json, net, adam, st.dump(), {{"log_csv", csv}});
    AtomicWriteFile(rep.log_csv, csv);
  };
  auto validate = [&](double lr, double train_loss, double train_occ) {
    double v = 0, vo = 0, n = 0;
    {
      torch::NoGradGuard no_grad;
      net.eval();
      for (const InfillerTrainBatch& b : val_batches) {
        const Losses l = ComputeLosses(net, b);
        const double w = static_cast<double>(b.visible.size(0));
        v += w * l.all.item<double>();
        vo += w * l.occluded.item<double>();
        n += w;
      }
      net.train();
    }
    v /= n;
    vo /= n;
    char row[256];
    std::snprintf(row, sizeof(row), "%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n", step, elapsed, lr, train_loss, train_occ, v, vo);
    csv += row;
    if (v < best_val) {
      best_val = v;
      best_occ = vo;
      best_step = step;
      model.Save(o.out, metadata(v, vo));
    }
    char b[256];
    std::snprintf(b, sizeof(b), "step %d  %.0f s  train %.4f  val %.4f  val occluded %.4f%s", step, elapsed, train_loss, v, vo,
                  best_step == step ? "  *best" : "");
    say(b);
    save_checkpoint();
  };

  double acc = 0, acc_occ = 0;
  int acc_n = 0;
  bool validated_last = false;
  while (step < o.max_steps && (o.time_limit_s <= 0 || elapsed < o.time_limit_s)) {
    const auto t0 = std::chrono::steady_clock::now();
    const double lr = InfillerLearningRate(schedule, step);
    for (auto& g : adam.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
    const InfillerTrainBatch b = train_src.Make(o.batch_size, SplitMix(o.seed, static_cast<uint64_t>(step)));
    adam.zero_grad();
    const Losses l = ComputeLosses(net, b);
    l.all.backward();
    torch::nn::utils::clip_grad_norm_(net.parameters(), o.grad_clip);
    adam.step();
    ++step;
    elapsed += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rep.last_train_loss = l.all.item<double>();
    acc += rep.last_train_loss;
    acc_occ += l.occluded.item<double>();
    ++acc_n;
    validated_last = false;
    if (step % o.val_every == 0) {
      validate(lr, acc / acc_n, acc_occ / acc_n);
      acc = acc_occ = 0;
      acc_n = 0;
      validated_last = true;
    } else if (step % o.log_every == 0) {
      char row[160];
      std::snprintf(row, sizeof(row), "%d,%.6g,%.6g,%.6g,%.6g,,\n", step, elapsed, lr, acc / acc_n, acc_occ / acc_n);
      csv += row;
      acc = acc_occ = 0;
      acc_n = 0;
    }
  }
  if (!validated_last && step > 0)
    validate(InfillerLearningRate(schedule, step - 1), acc_n ? acc / acc_n : rep.last_train_loss, acc_n ? acc_occ / acc_n : NAN);
  rep.steps = step;
  rep.train_seconds = elapsed;
  rep.best_val_loss = best_val;
  rep.best_val_occluded = best_occ;
  rep.best_step = best_step;
  return rep;
}

}  // namespace glamr::nn

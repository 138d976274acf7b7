// Seconds to infill a 300-frame, one-person body-pose sequence with 5 samples (target < 0.5 s
// on 2 cores), for a single long occlusion and for the worst case where every window runs,
// plus the time of one training step at the default batch. With a coarse infiller (trained with
// --frame-step), also the 200-frame occlusion with its keyframes (InfillOptions::coarse). With a
// motion library, the time to build its motion-matching database (train split) and both cases
// with 5 matched samples (InfillOptions::match; "-" for no coarse infiller).
//   build/bench/infiller_bench [models/infiller.pt] [threads] [coarse.pt|-] [MOTION_LIBRARY]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "src/motion/library.h"
#include "src/motion/motion_match.h"
#include "src/nn/infiller.h"
#include "src/nn/infiller_train.h"
#include "src/nn/nn_common.h"

using glamr::nn::Infiller;

namespace {

double Seconds(const std::chrono::steady_clock::time_point& t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Eigen::MatrixXd Motion(int frames) {
  Eigen::MatrixXd p(frames, 69);
  for (int t = 0; t < frames; ++t)
    for (int k = 0; k < 69; ++k) p(t, k) = 0.3 * std::sin(0.1 * t + 0.37 * k);
  return p;
}

double TimeInfill(const Infiller& inf, const Eigen::MatrixXd& pose, const std::vector<bool>& vis, int* windows,
                  const Infiller* coarse = nullptr, const glamr::MotionMatchDatabase* match = nullptr) {
  glamr::nn::InfillOptions o;
  o.num_samples = 5;
  o.seed = 1;
  o.coarse = coarse;  // at the step its training recorded
  o.match = match;
  o.match_samples = match ? 5 : 0;
  glamr::nn::Infill(inf, pose, vis, o);  // warm-up
  double best = 1e9;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    *windows = glamr::nn::Infill(inf, pose, vis, o).windows_run;
    best = std::min(best, Seconds(t0));
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string model = argc > 1 ? argv[1] : "models/infiller.pt";
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  glamr::nn::SetNumThreads(threads);
  const bool trained = std::filesystem::exists(model);
  const Infiller inf = trained ? Infiller::Load(model) : Infiller(glamr::nn::InfillerConfig{}, 0);
  std::printf("infiller %s: %lld parameters, %d threads\n", trained ? model.c_str() : "(default config, untrained)",
              static_cast<long long>(inf.num_parameters()), threads);
  const int T = 300;
  const Eigen::MatrixXd pose = Motion(T);
  std::vector<bool> gap(T, true);
  for (int t = 50; t < 250; ++t) gap[t] = false;
  std::vector<bool> every(T, true);
  for (int t = 0; t < T; ++t) every[t] = (t % 30) >= 20;  // an occluded stretch in every window
  int w1 = 0, w2 = 0;
  const double s1 = TimeInfill(inf, pose, gap, &w1);
  const double s2 = TimeInfill(inf, pose, every, &w2);
  std::printf("300 frames, 5 samples, one 200-frame occlusion: %.3f s (%d windows)\n", s1, w1);
  std::printf("300 frames, 5 samples, every window occluded:   %.3f s (%d windows)\n", s2, w2);
  if (argc > 3 && std::string(argv[3]) != "-") {
    const Infiller coarse = Infiller::Load(argv[3]);
    int w3 = 0;
    const double s3 = TimeInfill(inf, pose, gap, &w3, &coarse);
    std::printf("300 frames, 5 samples, one 200-frame occlusion, coarse keyframes (%s, frame step %g): %.3f s (%d windows)\n",
                argv[3], glamr::nn::TrainedFrameStep(coarse), s3, w3);
  }
  if (argc > 4) {
    const auto t0 = std::chrono::steady_clock::now();
    const glamr::MotionMatchDatabase db = glamr::MotionMatchDatabase::Build(glamr::LoadLibrarySplit(argv[4], "train"));
    std::printf("motion matching: database of %d frames (train split of %s, with mirrors) built in %.2f s\n", db.num_frames(), argv[4],
                Seconds(t0));
    int w = 0;
    const double m1 = TimeInfill(inf, pose, gap, &w, nullptr, &db);
    const double m2 = TimeInfill(inf, pose, every, &w, nullptr, &db);
    std::printf("300 frames, 5 matched samples, one 200-frame occlusion: %.3f s\n", m1);
    std::printf("300 frames, 5 matched samples, every window occluded (10 gaps): %.3f s\n", m2);
  }

  // Training-step time at the default batch on synthetic clips (no checkpoint kept).
  std::vector<glamr::MotionClip> clips(4);
  for (int i = 0; i < 4; ++i) {
    clips[i].pose_body = Motion(200 + 10 * i);
    clips[i].trans = Eigen::MatrixXd::Zero(clips[i].pose_body.rows(), 3);
    clips[i].root_orient = clips[i].trans;
  }
  glamr::nn::InfillerTrainOptions o;
  o.model = inf.config();
  o.prior_samples = o.model.prior_modes > 1 ? o.model.prior_modes : 0;  // a multi-mode prior trains on one sample of each mode
  o.max_steps = 10;
  o.val_every = 10;
  o.val_windows = 8;
  o.threads = threads;
  o.resume = false;
  const std::string dir = std::filesystem::temp_directory_path() / "glamr_infiller_bench";
  o.out = dir + "/bench.pt";
  const auto t0 = std::chrono::steady_clock::now();
  const glamr::nn::InfillerTrainReport r = glamr::nn::TrainInfiller(clips, clips, o);
  std::printf("training: %.3f s per step at batch %d (%d steps incl. one validation, %.1f s)\n", r.train_seconds / r.steps,
              o.batch_size, r.steps, Seconds(t0));
  std::filesystem::remove_all(dir);
  return 0;
}

// Seconds to predict a 300-frame global trajectory with 5 samples (target: under 0.2 s on 2
// cores). Usage: trajpred_bench [MODEL.pt] [THREADS] [REPEATS]; without a model the default
// configuration with random weights is timed (same cost).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "src/motion/procedural.h"
#include "src/nn/trajpred.h"

int main(int argc, char** argv) {
  using Clock = std::chrono::steady_clock;
  const std::string model = argc > 1 ? argv[1] : "";
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  const int repeats = argc > 3 ? std::atoi(argv[3]) : 10;
  glamr::nn::SetTrajPredThreads(threads);
  const glamr::nn::TrajPredictor p = model.empty() ? glamr::nn::TrajPredictor() : glamr::nn::TrajPredictor::Load(model);
  glamr::ProceduralMotionOptions po;
  po.duration_s = 10;
  po.gait = "mixed";
  const glamr::MotionClip clip = glamr::ProceduralMotion(po);
  glamr::nn::TrajPredictOptions o;
  o.num_samples = 5;
  glamr::nn::PredictTrajectory(p, clip.pose_body, o);  // warm-up (also builds the default body)
  std::vector<double> s;
  for (int r = 0; r < repeats; ++r) {
    o.seed = static_cast<uint64_t>(r);
    const auto t0 = Clock::now();
    const auto samples = glamr::nn::PredictTrajectory(p, clip.pose_body, o);
    s.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    if (samples.size() != 5) return 1;
  }
  std::sort(s.begin(), s.end());
  std::printf("trajpred_bench: %s model (%s, %lld parameters), %d frames, 5 samples, %d threads: median %.4f s, min %.4f s, max %.4f s "
              "(%d runs; target < 0.2 s)\n",
              model.empty() ? "default-size" : model.c_str(), p.config().ego ? "ego" : "no-ego",
              static_cast<long long>(p.num_parameters()), clip.num_frames(), threads, s[s.size() / 2], s.front(), s.back(), repeats);
  return 0;
}

// Benchmark of `glamr synth`: frames per second of a 1000 x 1000 sequence with the 300 x 600
// oscillating crop (rendering, ray casting, JPEG frames and the MP4 included), and peak memory
// for sequences of different lengths (it must not grow with the number of frames).
//   build/bench/synth_bench [frames...]      default: 100 300
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "synth/spec.h"
#include "synth/synth.h"

namespace {
long PeakRssKb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<int> lengths;
  for (int i = 1; i < argc; ++i) lengths.push_back(std::atoi(argv[i]));
  if (lengths.empty()) lengths = {100, 300};
  const std::string yaml = R"(seed: 1
people:
  - motion: procedural
    area_radius_m: 1.5
    heading_deg: 90
camera: {type: static, width: 1000, height: 1000, focal_px: 1150, position: [5.5, 0, 1.6], look_at: [0, 0, 0.9]}
crop: {width: 300, height: 600, magnitude_px: 200, period_frames: 120}
)";
  const std::string out = (std::filesystem::temp_directory_path() / "glamr-synth-bench").string();
  std::printf("%8s %10s %8s %14s\n", "frames", "seconds", "fps", "peak_rss_MiB");
  for (int frames : lengths) {
    std::filesystem::remove_all(out);
    glamr::synth::SynthSpec spec = glamr::synth::ParseSynthSpec("frames: " + std::to_string(frames) + "\n" + yaml, "bench.yaml", ".");
    glamr::synth::SynthOptions o;
    o.out_dir = out;
    o.quiet = true;
    const auto t0 = std::chrono::steady_clock::now();
    glamr::synth::RunSynth(spec, o);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%8d %10.2f %8.1f %14.1f\n", frames, s, frames / s, PeakRssKb() / 1024.0);
  }
  std::filesystem::remove_all(out);
  return 0;
}

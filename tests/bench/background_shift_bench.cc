// The camera's image motion from the background (src/video/background_shift.h) on glamr synth
// sequences: per sequence whether the track held, the seconds it took, its lowest inlier fraction and texture, and, where the sequence's
// gt.npz has the crop window (`crop_box`), the error of the tracked shift against the window's
// true motion (the content moves opposite to the window), mean and largest over the frames.
//   build/bench/background_shift_bench SEQ_DIR...
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "src/core/ndarray.h"
#include "src/core/npy.h"
#include "src/video/background_shift.h"

int main(int argc, char** argv) {
  using namespace glamr;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s SEQ_DIR...\n", argv[0]);
    return 2;
  }
  double sum_err = 0, sum_s = 0;
  int n_err = 0, n_ok = 0;
  for (int a = 1; a < argc; ++a) {
    const std::string dir = argv[a];
    const NpzReader obs((std::filesystem::path(dir) / "obs.npz").string());
    const int T = static_cast<int>(obs.Get("visible").shape.at(1));
    const BackgroundShift r = TrackSequenceBackground(dir, T, BackgroundShiftOptions{});
    sum_s += r.seconds;
    double min_rho = 1, min_tex = 1e30;
    for (double c : r.inlier_fraction) min_rho = std::min(min_rho, c);
    for (double c : r.texture) min_tex = std::min(min_tex, c);
    double max_rms = 0;
    for (double c : r.residual_grey) max_rms = std::max(max_rms, c);
    std::vector<double> f = r.key_inlier_fraction;
    std::sort(f.begin(), f.end());
    const double p10 = f.empty() ? 0 : f[f.size() / 10];
    std::printf("%s: %s, %.3f s, lowest inlier fraction %.3f (against the key: 10th percentile %.3f), highest residual %.2f grey, lowest texture %.1f, %d key hand-overs",
                dir.c_str(), r.ok ? "ok" : r.reason.c_str(), r.seconds, min_rho, p10, max_rms, min_tex, r.handovers);
    const std::string gt_path = (std::filesystem::path(dir) / "gt.npz").string();
    if (r.ok && std::filesystem::exists(gt_path)) {
      const NpzReader gt(gt_path);
      if (gt.Has("crop_box")) {
        const Eigen::MatrixXd box = gt.Get("crop_box").ToMatrixXd();
        double e_sum = 0, e_max = 0;
        for (int t = 0; t < T; ++t) {
          const double ex = r.shift_px(t, 0) + (box(t, 0) - box(0, 0)), ey = r.shift_px(t, 1) + (box(t, 1) - box(0, 1));
          const double e = std::hypot(ex, ey);
          e_sum += e, e_max = std::max(e_max, e);
        }
        std::printf(", shift error %.2f px mean, %.2f max", e_sum / T, e_max);
        sum_err += e_sum / T, ++n_err;
      }
    }
    n_ok += r.ok;
    std::printf("\n");
  }
  std::printf("overall: %d of %d tracked, %.3f s a sequence", n_ok, argc - 1, sum_s / (argc - 1));
  if (n_err > 0) std::printf(", shift error %.2f px mean", sum_err / n_err);
  std::printf("\n");
  return 0;
}

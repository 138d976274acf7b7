// Motion matching as a trajectory predictor (src/motion/motion_match.h, MotionMatchTrajectory)
// on true body motion: for every person of the given glamr synth gt.npz files, the mean root
// speed of the truth against that of the matched steps from the true body pose, and the time
// the matching took.
//   build/bench/traj_match_bench LIBRARY SPLIT WINDOW MATCHES GT.npz...
// "step error": the mean length of the matched step minus the true step (a vector), per second.
// With GLAMR_TRAJ_MATCH_DUMP=DIR it also writes DIR/K_P.npy (input K, person P): T x 6, the
// true steps (dx, dy, dphi) and the matched ones, to look at where they part.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "src/core/ndarray.h"
#include "src/core/npy.h"
#include "src/motion/ego_trajectory.h"
#include "src/motion/library.h"
#include "src/motion/motion_match.h"

int main(int argc, char** argv) {
  using namespace glamr;
  if (argc < 6) {
    std::fprintf(stderr, "usage: %s LIBRARY SPLIT WINDOW MATCHES GT.npz...\n", argv[0]);
    return 2;
  }
  auto t0 = std::chrono::steady_clock::now();
  const std::vector<MotionClip> clips = LoadLibrarySplit(argv[1], argv[2]);
  const double t_load = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const MotionMatchDatabase db = MotionMatchDatabase::Build(clips);
  std::printf("database: %zu clips read in %.1f s, %d frames built in %.1f s\n", clips.size(), t_load, db.num_frames(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() - t_load);
  MotionMatchTrajectoryOptions o;
  o.window = std::atoi(argv[3]);
  o.match.num_samples = std::atoi(argv[4]);
  const int first = 5;
  double sum_true = 0, sum_match = 0, sum_err = 0, sum_s = 0;
  int people = 0;
  std::printf("| sequence | person | true speed (m/s) | matched (m/s) | ratio | matched forward (m/s) | step error (m/s) | seconds |\n|---|---:|---:|---:|---:|---:|---:|---:|\n");
  for (int k = first; k < argc; ++k) {
    const NpzMap gt = ReadNpz(argv[k]);
    const std::vector<Eigen::MatrixXd> pose = gt.at("pose_body").ToMatricesXd(), trans = gt.at("trans").ToMatricesXd(),
                                       orient = gt.at("root_orient").ToMatricesXd();
    for (size_t i = 0; i < pose.size(); ++i) {
      const Eigen::MatrixXd ego = GlobalToEgo(trans[i], orient[i]);
      const int T = static_cast<int>(ego.rows());
      double v_true = 0;
      for (int t = 1; t < T; ++t) v_true += ego.block<1, 2>(t, kEgoDxy).norm();
      t0 = std::chrono::steady_clock::now();
      const Eigen::MatrixXd s = MotionMatchTrajectory(db, pose[i], o);
      const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (const char* dir = std::getenv("GLAMR_TRAJ_MATCH_DUMP")) {
        Eigen::MatrixXd both(T, 6);
        both << ego.leftCols(2), ego.col(kEgoDphi + 1).binaryExpr(ego.col(kEgoDphi), [](double a, double b) { return std::atan2(a, b); }), s.leftCols(3);
        WriteNpy(std::string(dir) + "/" + std::to_string(k - first) + "_" + std::to_string(i) + ".npy", NdArray::FromMatrix(both));
      }
      double v_match = 0, v_fwd = 0, err = 0;
      for (int t = 1; t < T; ++t)
        v_match += s.block<1, 2>(t, 0).norm(), v_fwd += s(t, 0), err += (s.block<1, 2>(t, 0) - ego.block<1, 2>(t, kEgoDxy)).norm();
      const double f = 30.0 / (T - 1);
      std::printf("| %s | %zu | %.2f | %.2f | %.2f | %.2f | %.3f | %.3f |\n", argv[k], i, v_true * f, v_match * f, v_match / v_true, v_fwd * f,
                  err * f, sec);
      sum_true += v_true * f, sum_match += v_match * f, sum_err += err * f, sum_s += sec;
      ++people;
    }
  }
  std::printf("overall: true %.3f m/s, matched %.3f m/s, ratio %.2f, step error %.3f m/s, %.3f s a person\n", sum_true / std::max(1, people),
              sum_match / std::max(1, people), sum_match / sum_true, sum_err / std::max(1, people), sum_s / std::max(1, people));
  return 0;
}

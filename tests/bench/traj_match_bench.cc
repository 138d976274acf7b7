// Motion matching as a trajectory predictor (src/motion/motion_match.h, MotionMatchTrajectory)
// on true body motion: for every person of the given glamr synth gt.npz files, the mean root
// speed of the truth against that of the matched steps from the true body pose, and the time
// the matching took.
//   build/bench/traj_match_bench LIBRARY SPLIT WINDOW MATCHES GT.npz...
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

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
  const MotionMatchDatabase db = MotionMatchDatabase::Build(LoadLibrarySplit(argv[1], argv[2]));
  std::printf("database: %d frames, %.1f s\n", db.num_frames(), std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  MotionMatchTrajectoryOptions o;
  o.window = std::atoi(argv[3]);
  o.match.num_samples = std::atoi(argv[4]);
  double sum_true = 0, sum_match = 0, sum_s = 0;
  std::printf("| sequence | person | true speed (m/s) | matched (m/s) | ratio | matched forward (m/s) | seconds |\n|---|---:|---:|---:|---:|---:|---:|\n");
  for (int k = 5; k < argc; ++k) {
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
      double v_match = 0, v_fwd = 0;
      for (int t = 1; t < T; ++t) v_match += s.block<1, 2>(t, 0).norm(), v_fwd += s(t, 0);
      const double f = 30.0 / (T - 1);
      std::printf("| %s | %zu | %.2f | %.2f | %.2f | %.2f | %.3f |\n", argv[k], i, v_true * f, v_match * f, v_match / v_true, v_fwd * f, sec);
      sum_true += v_true * f, sum_match += v_match * f, sum_s += sec;
    }
  }
  std::printf("overall: true %.3f m/s, matched %.3f m/s, ratio %.2f, %.3f s a person\n", sum_true, sum_match, sum_match / sum_true,
              sum_s / std::max(1, argc - 5));
  return 0;
}

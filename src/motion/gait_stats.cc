#include "src/motion/gait_stats.h"

#include <algorithm>
#include <cmath>

#include "src/core/rotation.h"

namespace glamr {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
constexpr int kLAnkle = 7, kRAnkle = 8;

// The q-quantile (0..1) by linear interpolation between order statistics; 0 when empty.
double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(pos));
  const size_t k = std::min(i + 1, v.size() - 1);
  return v[i] + (pos - static_cast<double>(i)) * (v[k] - v[i]);
}

double HorizontalDistance(const JointMat& a, const JointMat& b, int j) {
  return std::hypot(a(j, 0) - b(j, 0), a(j, 1) - b(j, 1));
}

struct Footprint {
  int side, first;
  Eigen::Vector2d xy;
};

}  // namespace

GaitStats MeasureGait(const std::vector<JointMat>& J, double fps) {
  GaitStats s;
  const int T = static_cast<int>(J.size());
  s.frames = T;
  s.duration_s = fps > 0 ? T / fps : 0;
  if (T < 2 || !(fps > 0)) return s;

  std::vector<double> ankle_speed, root_speed;
  for (int t = 0; t + 1 < T; ++t) {
    const int low = J[t](kLAnkle, 2) <= J[t](kRAnkle, 2) ? kLAnkle : kRAnkle;
    ankle_speed.push_back(HorizontalDistance(J[t + 1], J[t], low) * fps);
    root_speed.push_back(HorizontalDistance(J[t + 1], J[t], 0) * fps);
  }
  s.lower_ankle_speed_median_mps = Quantile(ankle_speed, 0.5);
  double sum = 0;
  for (double v : root_speed) sum += v;
  s.root_speed_mean_mps = sum / static_cast<double>(root_speed.size());

  // Facing direction: the body's left (hips plus shoulders) turned by -90 degrees about z.
  std::vector<double> heading(T);
  for (int t = 0; t < T; ++t) {
    const Eigen::Vector3d left = (J[t].row(1) - J[t].row(2) + J[t].row(16) - J[t].row(17)).transpose();
    heading[t] = std::atan2(-left.x(), left.y());
    if (t > 0) heading[t] = heading[t - 1] + rot::WrapAngle(heading[t] - heading[t - 1]);
  }
  const int half = std::max(1, static_cast<int>(std::lround(fps))) / 2;
  std::vector<double> smooth(T);
  for (int t = 0; t < T; ++t) {
    const int w = std::min({half, t, T - 1 - t});  // symmetric, shrinking at the ends
    double sum = 0;
    for (int k = t - w; k <= t + w; ++k) sum += heading[k];
    smooth[t] = sum / (2 * w + 1);
  }
  std::vector<double> rate;
  for (int t = 0; t + 1 < T; ++t) {
    const double r = std::abs(smooth[t + 1] - smooth[t]) * fps * kRadToDeg;
    rate.push_back(r);
    s.heading_change_deg += r / fps;
  }
  double rsum = 0;
  for (double r : rate) rsum += r;
  s.turn_rate_mean_deg_s = rsum / static_cast<double>(rate.size());
  s.turn_rate_p99_deg_s = Quantile(rate, 0.99);

  // Footfalls of each ankle relative to its own ground height (5th percentile of its z).
  std::vector<Footprint> prints;
  const int min_run = std::max(2, static_cast<int>(std::lround(0.1 * fps)));
  for (int side = 0; side < 2; ++side) {
    const int j = side == 0 ? kLAnkle : kRAnkle;
    std::vector<double> z(T);
    for (int t = 0; t < T; ++t) z[t] = J[t](j, 2);
    const double ground = Quantile(z, 0.05);
    int run_start = -1;
    Eigen::Vector2d acc = Eigen::Vector2d::Zero();
    for (int t = 0; t <= T; ++t) {
      bool contact = false;
      if (t < T) {
        const int a = std::max(0, t - 1), b = std::min(T - 1, t + 1);
        const double v = HorizontalDistance(J[b], J[a], j) * fps / (b - a);
        contact = z[t] < ground + 0.04 && v < 0.3;
      }
      if (contact) {
        if (run_start < 0) run_start = t, acc.setZero();
        acc += Eigen::Vector2d(J[t](j, 0), J[t](j, 1));
      } else if (run_start >= 0) {
        if (t - run_start >= min_run) prints.push_back({side, run_start, acc / (t - run_start)});
        run_start = -1;
      }
    }
  }
  std::sort(prints.begin(), prints.end(), [](const Footprint& a, const Footprint& b) { return a.first < b.first; });
  std::vector<double> lengths;
  for (size_t i = 1; i < prints.size(); ++i)
    if (prints[i].side != prints[i - 1].side) lengths.push_back((prints[i].xy - prints[i - 1].xy).norm());
  s.steps = static_cast<int>(lengths.size());
  s.step_length_median_m = Quantile(lengths, 0.5);
  return s;
}

std::vector<JointMat> ClipJointsWorld(const MotionClip& clip, const BodyModel& body) {
  const Eigen::Index nb = std::min<Eigen::Index>(clip.betas.size(), body.num_betas());
  const JointMat rest = RestJoints(body, nb > 0 ? Eigen::VectorXd(clip.betas.head(nb)) : Eigen::VectorXd());
  std::vector<JointMat> out(clip.num_frames());
  JointMat pose;
  for (int t = 0; t < clip.num_frames(); ++t) {
    pose.row(0) = clip.root_orient.row(t);
    for (int j = 1; j < kNumJoints; ++j) pose.row(j) = clip.pose_body.block<1, 3>(t, 3 * (j - 1));
    out[t] = ForwardKinematics(rest, body.parents, pose, clip.trans.row(t).transpose());
  }
  return out;
}

GaitStats MeasureGait(const MotionClip& clip, const BodyModel& body) { return MeasureGait(ClipJointsWorld(clip, body), clip.fps); }

}  // namespace glamr

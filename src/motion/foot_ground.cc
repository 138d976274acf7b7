#include "src/motion/foot_ground.h"

#include <algorithm>
#include <cmath>
#include <Eigen/Dense>

#include "src/core/error.h"
#include "src/core/rotation.h"

namespace glamr {

FootGround::FootGround(const BodyModel& model, const Eigen::VectorXd& betas) : model_(model) {
  const RowMatX3d shaped = ShapedVertices(model, betas);
  rest_joints_ = model.j_regressor * shaped;
  static constexpr int kFeet[] = {7, 8, 10, 11};
  for (int i = 0; i < model.num_vertices(); ++i) {
    double w_feet = 0;
    for (int j : kFeet) w_feet += model.weights(i, j);
    if (w_feet < 0.5) continue;
    // Keep the four largest influences, renormalised.
    std::array<int, 4> js{0, 0, 0, 0};
    std::array<double, 4> ws{0, 0, 0, 0};
    for (int j = 0; j < kNumJoints; ++j) {
      const double w = model.weights(i, j);
      int k = 3;
      if (w <= ws[k]) continue;
      while (k > 0 && ws[k - 1] < w) {
        ws[k] = ws[k - 1];
        js[k] = js[k - 1];
        --k;
      }
      ws[k] = w;
      js[k] = j;
    }
    const double s = ws[0] + ws[1] + ws[2] + ws[3];
    for (double& w : ws) w /= s;
    verts_.push_back(shaped.row(i).transpose());
    joint_.push_back(js);
    weight_.push_back(ws);
  }
  if (verts_.empty()) throw MakeError("body model ", model.name, ": no vertices are skinned to the ankles or feet");
}

double FootGround::LowestZ(const JointMat& pose_aa, const Eigen::Vector3d& trans) const {
  JointTransforms T;
  ForwardKinematics(rest_joints_, model_.parents, pose_aa, trans, &T);
  double lowest = 1e300;
  for (size_t v = 0; v < verts_.size(); ++v) {
    double z = 0;
    for (int k = 0; k < 4; ++k) {
      const int j = joint_[v][k];
      z += weight_[v][k] * (T.R[j].row(2).dot(verts_[v]) + T.t[j].z());
    }
    lowest = std::min(lowest, z);
  }
  return lowest;
}

Eigen::VectorXd FootGround::LowestZ(const MotionClip& clip) const {
  const int T = clip.num_frames();
  Eigen::VectorXd out(T);
  JointMat pose;
  for (int t = 0; t < T; ++t) {
    pose.row(0) = clip.root_orient.row(t);
    for (int j = 1; j < kNumJoints; ++j) pose.row(j) = clip.pose_body.block<1, 3>(t, 3 * (j - 1));
    out[t] = LowestZ(pose, clip.trans.row(t).transpose());
  }
  return out;
}

double RobustGroundLevel(const Eigen::VectorXd& lowest_z) {
  const int n = static_cast<int>(lowest_z.size());
  if (n == 0) return 0;
  std::vector<double> z(lowest_z.data(), lowest_z.data() + n);
  std::sort(z.begin(), z.end());
  const int h = std::max(1, (n + 1) / 2);
  int best = 0;
  for (int i = 0; i + h - 1 < n; ++i)
    if (z[i + h - 1] - z[i] < z[best + h - 1] - z[best]) best = i;
  const double shorth = 0.5 * (z[best] + z[best + h - 1]);
  const double p10 = z[static_cast<size_t>(std::floor(0.1 * (n - 1)))];
  return shorth - p10 > 0.05 ? p10 : shorth;
}

GroundPlane FitGroundPlane(const Eigen::VectorXd& low, const Eigen::MatrixXd& xy, double max_slope) {
  GroundPlane g;
  g.z0 = RobustGroundLevel(low);
  const int n = static_cast<int>(low.size());
  if (n < 10) return g;
  const double span = (xy.colwise().maxCoeff() - xy.colwise().minCoeff()).norm();
  if (span < 1.0) return g;  // too little travel to see a tilt
  const Eigen::Vector2d mean_xy = xy.colwise().mean().transpose();
  for (int it = 0; it < 4; ++it) {
    std::vector<double> res(n);
    for (int t = 0; t < n; ++t) res[t] = low[t] - g.At(xy(t, 0), xy(t, 1));
    std::vector<double> sorted = res;
    std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
    const double med = sorted[n / 2];
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (int t = 0; t < n; ++t) {
      if (res[t] > med) continue;
      const Eigen::Vector3d a(1, xy(t, 0) - mean_xy.x(), xy(t, 1) - mean_xy.y());
      A += a * a.transpose();
      b += a * low[t];
    }
    A.diagonal().array() += 1e-9;
    const Eigen::Vector3d p = A.ldlt().solve(b);
    Eigen::Vector2d slope(p[1], p[2]);
    if (slope.norm() > max_slope) slope *= max_slope / slope.norm();
    g.slope_x = slope.x();
    g.slope_y = slope.y();
    g.z0 = 0;
    // Re-level with the capped slope: the robust level of the de-tilted heights.
    Eigen::VectorXd detilted(n);
    for (int t = 0; t < n; ++t) detilted[t] = low[t] - g.At(xy(t, 0), xy(t, 1));
    g.z0 = RobustGroundLevel(detilted);
  }
  return g;
}

double MedianAbs(const Eigen::VectorXd& z) {
  if (z.size() == 0) return 0;
  std::vector<double> a(z.size());
  for (Eigen::Index i = 0; i < z.size(); ++i) a[i] = std::abs(z[i]);
  const size_t m = a.size() / 2;
  std::nth_element(a.begin(), a.begin() + m, a.end());
  double med = a[m];
  if (a.size() % 2 == 0) med = 0.5 * (med + *std::max_element(a.begin(), a.begin() + m));
  return med;
}

}  // namespace glamr

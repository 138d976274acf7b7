#include "src/motion/source_motion.h"

#include <cmath>

#include "src/core/error.h"
#include "src/core/rotation.h"
#include "src/motion/resample.h"

namespace glamr {

int SourceMotion::JointIndex(const std::string& name) const {
  for (size_t j = 0; j < joints.size(); ++j)
    if (joints[j].name == name) return static_cast<int>(j);
  return -1;
}

std::vector<std::string> SourceMotion::JointNames() const {
  std::vector<std::string> n;
  for (const SourceJoint& j : joints) n.push_back(j.name);
  return n;
}

Eigen::MatrixXd SourceWorldPositions(const SourceMotion& m, Eigen::MatrixXd* world_quat) {
  const int T = m.num_frames(), J = m.num_joints();
  Eigen::MatrixXd pos(T, 3 * J);
  if (world_quat) world_quat->resize(T, 4 * J);
  std::vector<Mat3> R(J);
  for (int t = 0; t < T; ++t) {
    for (int j = 0; j < J; ++j) {
      const Mat3 Rl = rot::QuatToMatrix<double>(m.local_quat.block<1, 4>(t, 4 * j).transpose());
      const Vec3 tl = m.local_trans.block<1, 3>(t, 3 * j).transpose();
      const int p = m.joints[j].parent;
      if (p < 0) {
        R[j] = Rl;
        pos.block<1, 3>(t, 3 * j) = tl.transpose();
      } else {
        R[j] = R[p] * Rl;
        pos.block<1, 3>(t, 3 * j) = pos.block<1, 3>(t, 3 * p) + (R[p] * tl).transpose();
      }
      if (world_quat) world_quat->block<1, 4>(t, 4 * j) = rot::MatrixToQuat<double>(R[j]).transpose();
    }
  }
  return pos;
}

void DropFirstFrames(SourceMotion* m, int n) {
  if (n <= 0) return;
  if (n >= m->num_frames())
    throw MakeError(m->file, ": has ", m->num_frames(), " frames, nothing is left after dropping the first ", n);
  const int T = m->num_frames() - n;
  m->local_quat = m->local_quat.bottomRows(T).eval();
  m->local_trans = m->local_trans.bottomRows(T).eval();
}

int TrimBlankFrames(SourceMotion* m) {
  const int T = m->num_frames(), J = m->num_joints();
  auto blank = [&](int t) {
    for (int j = 0; j < J; ++j) {
      const auto q = m->local_quat.block<1, 4>(t, 4 * j);
      if (q(0) != 1 || q(1) != 0 || q(2) != 0 || q(3) != 0) return false;
    }
    return J > 0 && m->local_trans.block<1, 3>(t, 0).isZero(0);
  };
  int first = 0, last = T - 1;
  while (first < T && blank(first)) ++first;
  if (first == T) throw MakeError(m->file, ": every frame is blank (all channels zero)");
  while (last > first && blank(last)) --last;
  const int n = last - first + 1;
  if (n == T) return 0;
  m->local_quat = m->local_quat.middleRows(first, n).eval();
  m->local_trans = m->local_trans.middleRows(first, n).eval();
  return T - n;
}

SourceMotion ResampleSource(const SourceMotion& m, double fps_out) {
  if (std::abs(m.fps - fps_out) < 1e-9) return m;
  SourceMotion out = m;
  out.fps = fps_out;
  out.local_quat = ResampleQuaternions(m.local_quat, m.fps, fps_out);
  out.local_trans = ResampleLinear(m.local_trans, m.fps, fps_out);
  return out;
}

}  // namespace glamr

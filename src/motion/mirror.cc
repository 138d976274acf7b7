#include "src/motion/mirror.h"

#include "src/core/error.h"
#include "src/core/rotation.h"

namespace glamr {

int MirrorJoint(int joint) {
  static const int kMirror[24] = {0, 2, 1, 3, 5, 4, 6, 8, 7, 9, 11, 10, 12, 14, 13, 15, 17, 16, 19, 18, 21, 20, 23, 22};
  if (joint < 0 || joint >= 24) throw MakeError("MirrorJoint: joint ", joint, " is outside 0..23");
  return kMirror[joint];
}

Eigen::MatrixXd MirrorPoseBody(const Eigen::MatrixXd& pose_body) {
  if (pose_body.cols() != 69) throw MakeError("MirrorPoseBody: ", pose_body.cols(), " columns, expected 69");
  Eigen::MatrixXd out(pose_body.rows(), pose_body.cols());
  for (int j = 1; j <= 23; ++j) {
    const int src = MirrorJoint(j) - 1, dst = j - 1;
    out.col(3 * dst) = pose_body.col(3 * src);
    out.col(3 * dst + 1) = -pose_body.col(3 * src + 1);
    out.col(3 * dst + 2) = -pose_body.col(3 * src + 2);
  }
  return out;
}

MotionClip MirrorClip(const MotionClip& clip) {
  const int T = clip.num_frames();
  if (clip.root_orient.rows() != T || clip.root_orient.cols() != 3 || clip.trans.cols() != 3)
    throw MakeError("MirrorClip: clip '", clip.name, "' has inconsistent trans/root_orient sizes");
  MotionClip m = clip;
  m.name = clip.name + "#mirror";
  m.trans.col(1) = -clip.trans.col(1);
  const Eigen::Vector3d world(1, -1, 1), body(-1, 1, 1);
  for (int t = 0; t < T; ++t) {
    const Eigen::Matrix3d R = rot::AxisAngleToMatrix<double>(clip.root_orient.row(t).transpose());
    const Eigen::Matrix3d Rm = world.asDiagonal() * R * body.asDiagonal();
    m.root_orient.row(t) = rot::MatrixToAxisAngle<double>(Rm).transpose();
  }
  m.pose_body = MirrorPoseBody(clip.pose_body);
  return m;
}

}  // namespace glamr

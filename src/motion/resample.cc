#include "src/motion/resample.h"

#include <cmath>
#include <vector>

#include "src/core/error.h"
#include "src/core/mask.h"
#include "src/core/rotation.h"
#include "src/core/validate.h"

namespace glamr {
namespace {

void CheckRates(double fps_in, double fps_out) {
  if (!(fps_in > 0) || !(fps_out > 0) || !std::isfinite(fps_in) || !std::isfinite(fps_out))
    throw MakeError("resample: frame rates must be positive (got ", ShortNumber(fps_in), " -> ", ShortNumber(fps_out), ")");
}

// Input position of output frame k: index i and fraction u in [0, 1).
void Locate(int k, int frames_in, double fps_in, double fps_out, int* i, double* u) {
  const double x = k * fps_in / fps_out;
  int i0 = static_cast<int>(std::floor(x + 1e-9));
  if (i0 >= frames_in - 1) {
    *i = frames_in - 1;
    *u = 0;
    return;
  }
  *i = i0;
  *u = std::max(0.0, x - i0);
}

}  // namespace

int ResampledFrameCount(int frames_in, double fps_in, double fps_out) {
  CheckRates(fps_in, fps_out);
  if (frames_in <= 0) return 0;
  const double span = (frames_in - 1) / fps_in;
  const double n = std::floor(span * fps_out + 1e-9) + 1;
  // A million frames at 30 fps is over nine hours: more is a wrong frame rate, not a recording.
  if (n > 1e7)
    throw MakeError("resample: ", frames_in, " frames at ", ShortNumber(fps_in), " fps would become ", ShortNumber(n), " frames at ",
                    ShortNumber(fps_out), " fps (over the limit of 1e+07)");
  return static_cast<int>(n);
}

Eigen::MatrixXd ResampleLinear(const Eigen::MatrixXd& rows, double fps_in, double fps_out) {
  const int T_in = static_cast<int>(rows.rows());
  const int T = ResampledFrameCount(T_in, fps_in, fps_out);
  Eigen::MatrixXd out(T, rows.cols());
  for (int k = 0; k < T; ++k) {
    int i;
    double u;
    Locate(k, T_in, fps_in, fps_out, &i, &u);
    out.row(k) = u == 0 ? rows.row(i) : ((1 - u) * rows.row(i) + u * rows.row(i + 1)).eval();
  }
  return out;
}

Eigen::MatrixXd ResampleQuaternions(const Eigen::MatrixXd& q, double fps_in, double fps_out) {
  if (q.cols() % 4 != 0) throw MakeError("resample: quaternion rows need a multiple of 4 columns, got ", q.cols());
  const int T_in = static_cast<int>(q.rows());
  const int T = ResampledFrameCount(T_in, fps_in, fps_out);
  Eigen::MatrixXd out(T, q.cols());
  for (int k = 0; k < T; ++k) {
    int i;
    double u;
    Locate(k, T_in, fps_in, fps_out, &i, &u);
    for (Eigen::Index c = 0; c < q.cols(); c += 4) {
      const Quat a = q.block<1, 4>(i, c).transpose();
      const Quat r = u == 0 ? rot::QuatNormalize(a) : rot::Slerp<double>(a, q.block<1, 4>(i + 1, c).transpose(), u);
      out.block<1, 4>(k, c) = r.transpose();
    }
  }
  return out;
}

Eigen::MatrixXd ResampleAxisAngle(const Eigen::MatrixXd& aa, double fps_in, double fps_out) {
  if (aa.cols() % 3 != 0) throw MakeError("resample: axis-angle rows need a multiple of 3 columns, got ", aa.cols());
  const Eigen::Index n = aa.cols() / 3;
  Eigen::MatrixXd q(aa.rows(), 4 * n);
  for (Eigen::Index t = 0; t < aa.rows(); ++t)
    for (Eigen::Index j = 0; j < n; ++j) q.block<1, 4>(t, 4 * j) = rot::AxisAngleToQuat<double>(aa.block<1, 3>(t, 3 * j).transpose()).transpose();
  const Eigen::MatrixXd qr = ResampleQuaternions(q, fps_in, fps_out);
  Eigen::MatrixXd out(qr.rows(), aa.cols());
  for (Eigen::Index t = 0; t < qr.rows(); ++t)
    for (Eigen::Index j = 0; j < n; ++j) out.block<1, 3>(t, 3 * j) = rot::QuatToAxisAngle<double>(qr.block<1, 4>(t, 4 * j).transpose()).transpose();
  return out;
}

MotionClip ResampleClip(const MotionClip& clip, double fps_out) {
  CheckRates(clip.fps, fps_out);
  if (std::abs(clip.fps - fps_out) < 1e-9) return clip;
  MotionClip out = clip;
  out.fps = fps_out;
  out.trans = ResampleLinear(clip.trans, clip.fps, fps_out);
  out.root_orient = ResampleAxisAngle(clip.root_orient, clip.fps, fps_out);
  out.pose_body = ResampleAxisAngle(clip.pose_body, clip.fps, fps_out);
  return out;
}

Eigen::MatrixXd SlerpInfill(const Eigen::MatrixXd& pose_body, const std::vector<bool>& visible) {
  const int T = static_cast<int>(pose_body.rows());
  if (static_cast<int>(visible.size()) != T) throw MakeError("SlerpInfill: visible has ", visible.size(), " entries for ", T, " frames");
  Eigen::MatrixXd out = pose_body;
  const int joints = static_cast<int>(pose_body.cols() / 3);
  for (const auto& [t, next] : FalseRuns(visible)) {
    const int prev = t - 1;
    for (int u = t; u < next; ++u) {
      if (prev < 0 && next >= T) {
        out.row(u).setZero();
      } else if (prev < 0 || next >= T) {
        out.row(u) = pose_body.row(prev < 0 ? next : prev);
      } else {
        const double a = static_cast<double>(u - prev) / (next - prev);
        for (int j = 0; j < joints; ++j) {
          const Quat qa = rot::AxisAngleToQuat<double>(pose_body.block<1, 3>(prev, 3 * j).transpose());
          const Quat qb = rot::AxisAngleToQuat<double>(pose_body.block<1, 3>(next, 3 * j).transpose());
          out.block<1, 3>(u, 3 * j) = rot::QuatToAxisAngle<double>(rot::Slerp<double>(qa, qb, a)).transpose();
        }
      }
    }
  }
  return out;
}

Eigen::MatrixXd LastPoseInfill(const Eigen::MatrixXd& pose_body, const std::vector<bool>& visible) {
  const int T = static_cast<int>(pose_body.rows());
  if (static_cast<int>(visible.size()) != T) throw MakeError("LastPoseInfill: visible has ", visible.size(), " entries for ", T, " frames");
  Eigen::MatrixXd out = pose_body;
  int first = 0;
  while (first < T && !visible[first]) ++first;
  int last = first < T ? first : -1;
  for (int t = 0; t < T; ++t) {
    if (visible[t]) last = t;
    if (!visible[t]) {
      if (last < 0) out.row(t).setZero();
      else out.row(t) = pose_body.row(last);
    }
  }
  return out;
}

Eigen::MatrixXd CorrectGapBoundaries(const Eigen::MatrixXd& net, const Eigen::MatrixXd& kept, const std::vector<bool>& visible) {
  const int T = static_cast<int>(visible.size());
  if (net.rows() != T || kept.rows() != T || net.cols() != kept.cols() || net.cols() % 3 != 0)
    throw MakeError("CorrectGapBoundaries: net ", net.rows(), " x ", net.cols(), ", kept ", kept.rows(), " x ", kept.cols(), ", ", T,
                    " visibility flags");
  const int J = static_cast<int>(net.cols() / 3);
  Eigen::MatrixXd out = net;
  auto delta = [&](int t, int j) {
    const Eigen::Matrix3d Rk = rot::AxisAngleToMatrix<double>(kept.block<1, 3>(t, 3 * j).transpose());
    const Eigen::Matrix3d Rn = rot::AxisAngleToMatrix<double>(net.block<1, 3>(t, 3 * j).transpose());
    return rot::MatrixToQuat<double>(Eigen::Matrix3d(Rk * Rn.transpose()));
  };
  for (const auto& [a, b] : FalseRuns(visible)) {
    const int L = a - 1, R = b < T ? b : -1;
    if (L < 0 && R < 0) continue;
    for (int j = 0; j < J; ++j) {
      const Quat qL = L >= 0 ? delta(L, j) : delta(R, j);
      const Quat qR = R >= 0 ? delta(R, j) : qL;
      for (int t = a; t < b; ++t) {
        const double u = L >= 0 && R >= 0 ? static_cast<double>(t - L) / (R - L) : 0.0;
        const Eigen::Matrix3d D = rot::QuatToMatrix<double>(rot::Slerp<double>(qL, qR, u));
        const Eigen::Matrix3d Rn = rot::AxisAngleToMatrix<double>(net.block<1, 3>(t, 3 * j).transpose());
        out.block<1, 3>(t, 3 * j) = rot::MatrixToAxisAngle<double>(Eigen::Matrix3d(D * Rn)).transpose();
      }
    }
  }
  return out;
}

}  // namespace glamr

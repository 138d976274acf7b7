#include "src/motion/stitch.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "src/core/error.h"
#include "src/core/rotation.h"
#include "src/motion/ego_trajectory.h"

namespace glamr {
namespace {

constexpr double kPi = 3.14159265358979323846;

Quat JointQuat(const MotionClip& c, int t, int j) {
  const Vec3 aa = j == 0 ? Vec3(c.root_orient.row(t).transpose()) : Vec3(c.pose_body.block<1, 3>(t, 3 * (j - 1)).transpose());
  return rot::AxisAngleToQuat<double>(aa);
}

// Sum of squared differences of hip and knee rotations over a window: where two clips are
// in the same phase of the gait.
double LegDistance(const MotionClip& a, int ta, const MotionClip& b, int tb, int frames) {
  double d = 0;
  for (int i = 0; i < frames; ++i)
    for (int j : {1, 2, 4, 5}) d += (a.pose_body.block<1, 3>(ta + i, 3 * (j - 1)) - b.pose_body.block<1, 3>(tb + i, 3 * (j - 1))).squaredNorm();
  return d;
}

// Rotates a clip about world z by dphi around the pelvis at frame `pivot`, then moves that
// pelvis to `to_xy`.
void Place(MotionClip* c, int pivot, double dphi, const Eigen::Vector2d& to_xy) {
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(dphi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector2d p0 = c->trans.row(pivot).head<2>().transpose();
  for (int t = 0; t < c->num_frames(); ++t) {
    const Eigen::Matrix3d R = rot::AxisAngleToMatrix<double>(c->root_orient.row(t).transpose());
    c->root_orient.row(t) = rot::MatrixToAxisAngle<double>(Rz * R).transpose();
    const Eigen::Vector2d d = c->trans.row(t).head<2>().transpose() - p0;
    const Eigen::Vector2d r = Rz.topLeftCorner<2, 2>() * d + to_xy;
    c->trans(t, 0) = r.x();
    c->trans(t, 1) = r.y();
  }
}

}  // namespace

MotionClip StitchClips(const std::vector<MotionClip>& parts, const StitchOptions& o) {
  if (parts.empty()) throw MakeError("stitch: no clips given");
  if (!o.turns_deg.empty() && o.turns_deg.size() + 1 != parts.size())
    throw MakeError("stitch: ", o.turns_deg.size(), " turns for ", parts.size(), " clips (give one fewer turn than clips)");
  const double fps = parts[0].fps;
  const int B = std::max(2, static_cast<int>(std::lround(o.blend_s * fps)));
  const int S = std::max(0, static_cast<int>(std::lround(o.search_s * fps)));
  for (size_t k = 0; k < parts.size(); ++k) {
    if (std::abs(parts[k].fps - fps) > 1e-9) throw MakeError("stitch: clip ", k, " (", parts[k].name, ") is at ", parts[k].fps, " fps, clip 0 at ", fps);
    if (parts[k].num_frames() <= B + 1)
      throw MakeError("stitch: clip ", k, " (", parts[k].name, ") has ", parts[k].num_frames(), " frames, the cross-fade needs more than ", B + 1);
  }
  MotionClip out = parts[0];
  for (size_t k = 1; k < parts.size(); ++k) {
    MotionClip next = parts[k];
    const int a = out.num_frames() - B;
    int best = 0;
    double best_d = 1e300;
    for (int s = 0; s <= std::min(S, next.num_frames() - B - 1); ++s) {
      const double d = LegDistance(out, a, next, s, B);
      if (d < best_d) best_d = d, best = s;
    }
    const double turn = o.turns_deg.empty() ? 0.0 : o.turns_deg[k - 1] * kPi / 180.0;
    const double h_out = RootHeading(JointQuat(out, a, 0)), h_next = RootHeading(JointQuat(next, best, 0));
    Place(&next, best, h_out + turn - h_next, out.trans.row(a).head<2>().transpose());
    // Cross-fade the overlap, then append the rest of the next part.
    const int tail = next.num_frames() - best - B;
    const int T = out.num_frames() + tail;
    out.trans.conservativeResize(T, 3);
    out.root_orient.conservativeResize(T, 3);
    out.pose_body.conservativeResize(T, 69);
    for (int i = 0; i < B; ++i) {
      const double x = (i + 0.5) / B, w = x * x * (3 - 2 * x);
      const int ta = a + i, tb = best + i;
      out.trans.row(ta) = (1 - w) * out.trans.row(ta) + w * next.trans.row(tb);
      for (int j = 0; j < 24; ++j) {
        const Vec3 aa = rot::QuatToAxisAngle<double>(rot::Slerp<double>(JointQuat(out, ta, j), JointQuat(next, tb, j), w));
        if (j == 0) out.root_orient.row(ta) = aa.transpose();
        else out.pose_body.block<1, 3>(ta, 3 * (j - 1)) = aa.transpose();
      }
    }
    for (int i = 0; i < tail; ++i) {
      out.trans.row(a + B + i) = next.trans.row(best + B + i);
      out.root_orient.row(a + B + i) = next.root_orient.row(best + B + i);
      out.pose_body.row(a + B + i) = next.pose_body.row(best + B + i);
    }
  }
  if (!o.name.empty()) out.name = o.name;
  if (!o.source.empty()) out.source = o.source;
  if (!o.licence.empty()) out.licence = o.licence;
  if (!o.skeleton.empty()) out.skeleton = o.skeleton;
  return out;
}

}  // namespace glamr

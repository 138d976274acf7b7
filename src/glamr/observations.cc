#include "src/glamr/observations.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "src/core/error.h"
#include "src/core/npy.h"
#include "src/core/validate.h"
#include "src/core/rotation.h"

namespace glamr {
namespace {

std::string ShapeOf(const std::vector<int64_t>& s) {
  std::string out = "(";
  for (size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
  return out + (s.size() == 1 ? ",)" : ")");
}

NdArray Require(const NpzReader& r, const std::string& name, const std::vector<int64_t>& shape) {
  if (!r.Has(name)) throw MakeError(r.path(), ": field '", name, "' is missing (see docs/estimates-format.md)");
  NdArray a = r.Get(name);
  if (a.dtype == DType::kUnicode) throw MakeError(r.path(), ": field '", name, "' holds strings, expected numbers");
  if (a.shape != shape)
    throw MakeError(r.path(), ": field '", name, "' has shape ", ShapeOf(a.shape), ", expected ", ShapeOf(shape));
  return a;
}

// Visible frames must hold finite values of a plausible magnitude (`max_abs`: metres, pixels or
// radians); hidden frames may hold anything (they are not read).
void CheckFinite(const std::string& path, const std::string& field, const std::vector<Eigen::MatrixXd>& m,
                 const std::vector<std::vector<bool>>& visible, double max_abs) {
  for (size_t i = 0; i < m.size(); ++i)
    for (int t = 0; t < m[i].rows(); ++t) {
      if (!visible[i][t]) continue;
      if (!m[i].row(t).allFinite())
        throw MakeError(path, ": field '", field, "' has a non-finite value at person ", i, ", frame ", t,
                        " (a visible frame)");
      const double worst = m[i].row(t).cwiseAbs().maxCoeff();
      if (worst > max_abs)
        throw MakeError(path, ": field '", field, "' person ", i, ", frame ", t, " holds ", ShortNumber(worst),
                        ", beyond the plausible magnitude ", ShortNumber(max_abs));
    }
}

}  // namespace

void CheckObservations(const Observations& o) {
  const std::string& path = o.path;
  const int P = o.num_people, T = o.num_frames;
  RequireInRange(o.fps, 1e-3, 1e5, path + ": field 'fps'");
  auto sized = [&](const char* field, const std::vector<Eigen::MatrixXd>& m, int cols) {
    bool ok = static_cast<int>(m.size()) == P;
    for (size_t i = 0; ok && i < m.size(); ++i) ok = m[i].rows() == T && (cols < 0 || m[i].cols() == cols);
    if (!ok) throw MakeError(path, ": field '", field, "' does not hold ", P, " people x ", T, " frames");
  };
  if (P < 1 || T < 1 || static_cast<int>(o.visible.size()) != P || static_cast<int>(o.K.size()) != T)
    throw MakeError(path, ": observations of ", P, " people and ", T, " frames with ", o.visible.size(), " visibility rows and ",
                    o.K.size(), " intrinsics");
  for (const auto& v : o.visible)
    if (static_cast<int>(v.size()) != T) throw MakeError(path, ": field 'visible' rows must hold ", T, " frames");
  sized("keypoints_2d", o.keypoints_px, 72);
  sized("est_root_cam", o.est_root_cam, 3);
  sized("est_root_orient_cam", o.est_orient_cam, 3);
  sized("est_pose_body", o.est_pose_body, 69);
  sized("est_betas", o.est_betas, -1);
  if (o.background_shift_px.size() > 0 &&
      (o.background_shift_px.rows() != T || o.background_shift_px.cols() != 2 || !o.background_shift_px.allFinite() ||
       o.background_shift_px.cwiseAbs().maxCoeff() > 1e6))
    throw MakeError(path, ": the background shift is ", o.background_shift_px.rows(), " x ", o.background_shift_px.cols(),
                    ", expected ", T, " x 2 finite values within 1e6 px");
  for (int t = 0; t < T; ++t) {
    if (!o.K[t].allFinite() || !(o.K[t](0, 0) > 0) || !(o.K[t](1, 1) > 0) || o.K[t](2, 2) != 1.0 ||
        o.K[t].cwiseAbs().maxCoeff() > 1e7)
      throw MakeError(path, ": field 'K' frame ", t, " is not an intrinsic matrix (fx, fy > 0, K[2][2] = 1, finite, |values| <= 1e7)");
    // [[fx, s, cx], [0, fy, cy], [0, 0, 1]]: the stages read fx, fy, s, cx and cy only, so a
    // transposed K (cx, cy in the bottom row) would run with the principal point at 0.
    for (const auto& [r, c] : {std::pair{1, 0}, std::pair{2, 0}, std::pair{2, 1}})
      if (std::abs(o.K[t](r, c)) > 1e-9 * std::max(1.0, o.K[t](0, 0)))
        throw MakeError(path, ": field 'K' frame ", t, ": K[", r, "][", c, "] = ", ShortNumber(o.K[t](r, c)),
                        ", expected 0 (an intrinsic matrix is [[fx, s, cx], [0, fy, cy], [0, 0, 1]]; is it transposed?)");
  }
  CheckFinite(path, "keypoints_2d", o.keypoints_px, o.visible, 1e6);      // pixels
  // Confidences are in [0, 1] (kp2d_min_conf is compared with them): a detector's percentages
  // (0-100) would keep every occluded keypoint, negative ones would drop every keypoint.
  for (int i = 0; i < P; ++i)
    for (int t = 0; t < T; ++t) {
      if (!o.visible[i][t]) continue;
      for (int j = 0; j < 24; ++j) {
        const double c = o.keypoints_px[i](t, 3 * j + 2);
        if (!(c >= 0 && c <= 1))
          throw MakeError(path, ": field 'keypoints_2d' person ", i, ", frame ", t, ", joint ", j, ": confidence ", ShortNumber(c),
                          " is outside [0, 1]", c > 1 && c <= 100 ? " (percentages? divide by 100)" : "");
      }
    }
  CheckFinite(path, "est_root_cam", o.est_root_cam, o.visible, 1e4);       // metres from the camera
  CheckFinite(path, "est_root_orient_cam", o.est_orient_cam, o.visible, 1e3);  // radians
  CheckFinite(path, "est_pose_body", o.est_pose_body, o.visible, 1e3);
  CheckFinite(path, "est_betas", o.est_betas, o.visible, 1e3);
  for (int i = 0; i < P; ++i)
    for (int t = 0; t < T; ++t)
      if (o.visible[i][t] && !(o.est_root_cam[i](t, 2) > 0))
        throw MakeError(path, ": field 'est_root_cam' person ", i, ", frame ", t, ": depth ", ShortNumber(o.est_root_cam[i](t, 2)),
                        " is not in front of the camera");
}

Observations LoadObservations(const std::string& path) {
  NpzReader r(path);
  Observations o;
  o.path = path;
  if (!r.Has("visible")) throw MakeError(path, ": field 'visible' is missing (see docs/estimates-format.md)");
  const NdArray vis = r.Get("visible");
  if (vis.dtype == DType::kUnicode) throw MakeError(path, ": field 'visible' holds strings, expected bools (or 0/1)");
  if (vis.ndim() != 2) throw MakeError(path, ": field 'visible' has shape ", ShapeOf(vis.shape), ", expected (P, T)");
  if (vis.shape[0] > 10000 || vis.shape[1] > 10000000)
    throw MakeError(path, ": field 'visible' has shape ", ShapeOf(vis.shape), ": more than 10000 people or 1e7 frames");
  const int P = static_cast<int>(vis.shape[0]), T = static_cast<int>(vis.shape[1]);
  if (P < 1 || T < 1) throw MakeError(path, ": field 'visible' has shape ", ShapeOf(vis.shape), ": no people or no frames");
  o.num_people = P;
  o.num_frames = T;
  const std::vector<double> vv = vis.As<double>();
  o.visible.assign(P, std::vector<bool>(T));
  for (int i = 0; i < P; ++i)
    for (int t = 0; t < T; ++t) {
      const double v = vv[static_cast<size_t>(i) * T + t];
      if (v != 0 && v != 1)
        throw MakeError(path, ": field 'visible' person ", i, ", frame ", t, " holds ", ShortNumber(v), ", expected 0 or 1 (a bool)");
      o.visible[i][t] = v != 0;
    }

  const NdArray fps = Require(r, "fps", {});
  o.fps = fps.As<double>().at(0);
  RequireInRange(o.fps, 1e-3, 1e5, path + ": field 'fps'");

  if (!r.Has("K")) throw MakeError(path, ": field 'K' is missing (see docs/estimates-format.md)");
  const NdArray K = r.Get("K");
  if (K.dtype == DType::kUnicode) throw MakeError(path, ": field 'K' holds strings, expected numbers");
  const std::vector<double> kv = K.As<double>();
  if (K.shape == std::vector<int64_t>{3, 3}) {
    Eigen::Matrix3d k;
    for (int a = 0; a < 9; ++a) k(a / 3, a % 3) = kv[a];
    o.K.assign(T, k);
  } else if (K.shape == std::vector<int64_t>{T, 3, 3}) {
    o.K.resize(T);
    for (int t = 0; t < T; ++t)
      for (int a = 0; a < 9; ++a) o.K[t](a / 3, a % 3) = kv[9 * t + a];
  } else {
    throw MakeError(path, ": field 'K' has shape ", ShapeOf(K.shape), ", expected (", T, ", 3, 3) or (3, 3)");
  }

  o.keypoints_px = Require(r, "keypoints_2d", {P, T, 24, 3}).ToMatricesXd();
  o.est_root_cam = Require(r, "est_root_cam", {P, T, 3}).ToMatricesXd();
  o.est_orient_cam = Require(r, "est_root_orient_cam", {P, T, 3}).ToMatricesXd();
  o.est_pose_body = Require(r, "est_pose_body", {P, T, 69}).ToMatricesXd();
  if (!r.Has("est_betas")) throw MakeError(path, ": field 'est_betas' is missing (see docs/estimates-format.md)");
  const NdArray betas = r.Get("est_betas");
  if (betas.dtype == DType::kUnicode) throw MakeError(path, ": field 'est_betas' holds strings, expected numbers");
  if (betas.ndim() != 3 || betas.shape[0] != P || betas.shape[1] != T || betas.shape[2] < 1)
    throw MakeError(path, ": field 'est_betas' has shape ", ShapeOf(betas.shape), ", expected (", P, ", ", T, ", B)");
  o.est_betas = betas.ToMatricesXd();

  CheckObservations(o);
  return o;
}

std::vector<bool> DropOrientationFlips(const Eigen::MatrixXd& orient_cam_aa, const std::vector<bool>& visible,
                                       double max_jump_rad, std::vector<bool>* dropped, int reanchor_after,
                                       int max_hidden_frames) {
  const int T = static_cast<int>(visible.size());
  if (orient_cam_aa.rows() != T || orient_cam_aa.cols() != 3)
    throw MakeError("DropOrientationFlips: orientations are ", orient_cam_aa.rows(), " x ", orient_cam_aa.cols(),
                    ", expected ", T, " x 3");
  std::vector<bool> kept = visible, drop(T, false);
  int last = -1, run = 0, hidden = 0;
  for (int t = 0; t < T; ++t) {
    if (!visible[t]) {
      ++hidden;
      continue;
    }
    if (last >= 0 && run < reanchor_after && hidden <= max_hidden_frames) {
      const double a = rot::GeodesicAngle<double>(rot::AxisAngleToMatrix<double>(orient_cam_aa.row(last).transpose()),
                                                  rot::AxisAngleToMatrix<double>(orient_cam_aa.row(t).transpose()));
      if (a > max_jump_rad) {
        kept[t] = false;
        drop[t] = true;
        ++run;
        continue;
      }
    }
    last = t;
    run = 0;
    hidden = 0;
  }
  if (dropped) *dropped = drop;
  return kept;
}

Eigen::MatrixXd InterpolateRows(const Eigen::MatrixXd& rows, const std::vector<bool>& valid) {
  const int T = static_cast<int>(valid.size());
  if (rows.rows() != T) throw MakeError("InterpolateRows: ", rows.rows(), " rows but ", T, " validity flags");
  std::vector<int> idx;
  for (int t = 0; t < T; ++t)
    if (valid[t]) idx.push_back(t);
  if (idx.empty()) throw Error("InterpolateRows: no valid row to interpolate from");
  Eigen::MatrixXd out = rows;
  size_t k = 0;
  for (int t = 0; t < T; ++t) {
    if (valid[t]) continue;
    while (k < idx.size() && idx[k] < t) ++k;
    if (k == 0) {
      out.row(t) = rows.row(idx.front());
    } else if (k == idx.size()) {
      out.row(t) = rows.row(idx.back());
    } else {
      const int a = idx[k - 1], b = idx[k];
      const double u = double(t - a) / (b - a);
      out.row(t) = (1 - u) * rows.row(a) + u * rows.row(b);
    }
  }
  return out;
}

}  // namespace glamr

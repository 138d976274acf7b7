#include "eval/trajpred_eval.h"

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "eval/metrics.h"
#include "src/body/body_model.h"
#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/rotation.h"

namespace glamr::eval {
namespace {

MotionClip Slice(const MotionClip& c, int start, int len) {
  MotionClip w = c;
  w.name = c.name + "@" + std::to_string(start);
  w.trans = c.trans.middleRows(start, len);
  w.root_orient = c.root_orient.middleRows(start, len);
  w.pose_body = c.pose_body.middleRows(start, len);
  return w;
}

// Joints and vertices of a window posed with zero root rotation and zero translation; a root
// (R, tau) then gives world points R (x - J0) + J0 + tau (SMPL's convention, clip.h).
struct LocalBody {
  std::vector<Eigen::MatrixX3d> joints, verts;
  Eigen::RowVector3d j0;
};

LocalBody PoseLocal(const MotionClip& w, bool vertices) {
  const BodyModel& model = DefaultBodyModel();
  BodyPoser poser(model, w.betas);
  LocalBody b;
  b.j0 = poser.rest_joints().row(0);
  JointMat pose = JointMat::Zero();
  RowMatX3d v;
  for (int t = 0; t < w.num_frames(); ++t) {
    for (int j = 1; j < kNumJoints; ++j) pose.row(j) = w.pose_body.block<1, 3>(t, 3 * (j - 1));
    if (vertices) {
      JointMat J;
      poser.Pose(pose, Eigen::Vector3d::Zero(), &v, &J);
      b.joints.emplace_back(J);
      b.verts.emplace_back(v);
    } else {
      b.joints.emplace_back(poser.Joints(pose, Eigen::Vector3d::Zero()));
    }
  }
  return b;
}

PointSeq Place(const std::vector<Eigen::MatrixX3d>& local, const Eigen::RowVector3d& j0, const Eigen::MatrixXd& trans,
               const Eigen::MatrixXd& root_orient) {
  PointSeq out(local.size());
  for (size_t t = 0; t < local.size(); ++t) {
    const Mat3 R = rot::AxisAngleToMatrix<double>(root_orient.row(static_cast<Eigen::Index>(t)).transpose());
    const Eigen::RowVector3d shift = j0 + trans.row(static_cast<Eigen::Index>(t));
    out[t] = ((local[t].rowwise() - j0) * R.transpose()).rowwise() + shift;
  }
  return out;
}

struct Scores {
  double gmpjpe = 0, gpve = 0, accel = 0;
  int accel_frames = 0;
};

Scores Score(const LocalBody& body, const PointSeq& gt_j, const PointSeq& gt_v, const RootTrack& gt_root,
             const RootPrediction& p, const GlobalErrorOptions& go, bool vertices) {
  const RootTrack pr = RootTrackFromAxisAngle(p.trans, p.root_orient);
  const PointSeq pj = Place(body.joints, body.j0, p.trans, p.root_orient);
  Scores s;
  s.gmpjpe = GMpjpe(pj, gt_j, pr, gt_root, go).mean;
  s.gpve = vertices ? GPve(Place(body.verts, body.j0, p.trans, p.root_orient), gt_v, pr, gt_root, go).mean
                    : std::numeric_limits<double>::quiet_NaN();
  const FrameErrors a = AccelError(pj, gt_j, 0);
  s.accel = a.per_frame.empty() ? 0 : a.mean;
  s.accel_frames = static_cast<int>(a.per_frame.size());
  return s;
}

}  // namespace

std::vector<MotionClip> CutTrajEvalWindows(const std::vector<MotionClip>& clips, const TrajEvalOptions& o) {
  std::vector<MotionClip> out;
  const int len = std::max(1, static_cast<int>(std::lround(o.window_s * 30.0)));
  const int min_len = std::max(3, static_cast<int>(std::lround(o.min_window_s * 30.0)));
  for (const MotionClip& c : clips) {
    if (std::abs(c.fps - 30.0) > 1e-6) throw MakeError("eval trajpred: clip '", c.name, "' is at ", c.fps, " fps, expected 30");
    for (int s = 0; s < c.num_frames(); s += len) {
      const int n = std::min(len, c.num_frames() - s);
      if (n >= min_len) out.push_back(Slice(c, s, n));
    }
  }
  return out;
}

TrajEvalReport EvaluateTrajectoryMethods(const std::vector<MotionClip>& windows, const std::vector<TrajEvalMethod>& methods,
                                         const TrajEvalOptions& o) {
  TrajEvalReport rep;
  rep.windows = static_cast<int>(windows.size());
  struct Acc {
    double gb = 0, gm = 0, vb = 0, vm = 0, ab = 0, am = 0;
    int64_t n = 0, na = 0;
  };
  std::vector<Acc> acc(methods.size());
  std::vector<double> secs(methods.size(), 0.0);
  GlobalErrorOptions go;
  go.window_s = o.window_s;
  for (size_t k = 0; k < windows.size(); ++k) {
    const MotionClip& w = windows[k];
    const int T = w.num_frames();
    const LocalBody body = PoseLocal(w, o.vertices);
    const RootTrack gt_root = RootTrackFromClip(w);
    const PointSeq gt_j = Place(body.joints, body.j0, w.trans, w.root_orient);
    const PointSeq gt_v = o.vertices ? Place(body.verts, body.j0, w.trans, w.root_orient) : PointSeq();
    rep.frames += T;
    for (size_t m = 0; m < methods.size(); ++m) {
      const TrajEvalMethod& method = methods[m];
      auto check = [&](const std::vector<RootPrediction>& ps, size_t expect) {
        if (ps.size() != expect)
          throw MakeError("eval trajpred: method '", method.name, "' returned ", ps.size(), " predictions, expected ", expect);
        for (const RootPrediction& p : ps)
          if (p.trans.rows() != T || p.root_orient.rows() != T || p.trans.cols() != 3 || p.root_orient.cols() != 3)
            throw MakeError("eval trajpred: method '", method.name, "' returned a trajectory of ", p.trans.rows(),
                            " frames for window '", w.name, "' of ", T);
      };
      const auto t0 = std::chrono::steady_clock::now();
      const uint64_t seed = o.seed + k;
      std::vector<RootPrediction> mean = method.predict(w, 1, true, seed);
      check(mean, 1);
      std::vector<RootPrediction> samples;
      if (method.stochastic) {
        samples = method.predict(w, o.num_samples, false, seed);
        check(samples, static_cast<size_t>(o.num_samples));
      }
      secs[m] += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const Scores sm = Score(body, gt_j, gt_v, gt_root, mean[0], go, o.vertices);
      Scores best = sm;
      if (method.stochastic) {
        best.gmpjpe = best.gpve = std::numeric_limits<double>::infinity();
        for (const RootPrediction& p : samples) {
          const Scores s = Score(body, gt_j, gt_v, gt_root, p, go, o.vertices);
          if (s.gmpjpe < best.gmpjpe) {
            best.gmpjpe = s.gmpjpe;
            best.accel = s.accel;
          }
          best.gpve = o.vertices ? std::min(best.gpve, s.gpve) : s.gpve;
        }
      }
      Acc& a = acc[m];
      a.gb += best.gmpjpe * T;
      a.gm += sm.gmpjpe * T;
      a.vb += best.gpve * T;
      a.vm += sm.gpve * T;
      a.ab += best.accel * sm.accel_frames;
      a.am += sm.accel * sm.accel_frames;
      a.n += T;
      a.na += sm.accel_frames;
    }
    if (!o.quiet && ((k + 1) % 10 == 0 || k + 1 == windows.size()))
      std::fprintf(stderr, "eval trajpred: %zu / %zu windows\n", k + 1, windows.size());
  }
  for (size_t m = 0; m < methods.size(); ++m) {
    const Acc& a = acc[m];
    const double nan = std::numeric_limits<double>::quiet_NaN();
    TrajEvalRow r;
    r.method = methods[m].name;
    r.gmpjpe_best = a.n ? a.gb / a.n : nan;
    r.gmpjpe_mean = a.n ? a.gm / a.n : nan;
    r.gpve_best = a.n && o.vertices ? a.vb / a.n : nan;
    r.gpve_mean = a.n && o.vertices ? a.vm / a.n : nan;
    r.accel_best = a.na ? a.ab / a.na : nan;
    r.accel_mean = a.na ? a.am / a.na : nan;
    r.seconds = secs[m];
    rep.rows.push_back(r);
  }
  return rep;
}

TrajectoryPredictFn ConstantVelocityBaseline(int observed_frames) {
  return [observed_frames](const MotionClip& w, int num_samples, bool prior_mean, uint64_t) {
    const int T = w.num_frames();
    const int k = std::max(1, std::min(observed_frames, T - 1));
    Eigen::Vector2d v = Eigen::Vector2d::Zero();
    if (T > 1) v = (w.trans.block<1, 2>(k, 0) - w.trans.block<1, 2>(0, 0)).transpose() / k;
    RootPrediction p;
    p.trans.resize(T, 3);
    p.root_orient.resize(T, 3);
    for (int t = 0; t < T; ++t) {
      p.trans.row(t) << w.trans(0, 0) + v.x() * t, w.trans(0, 1) + v.y() * t, w.trans(0, 2);
      p.root_orient.row(t) = w.root_orient.row(0);
    }
    return std::vector<RootPrediction>(prior_mean ? 1 : num_samples, p);
  };
}

MetricTable TrajEvalTable(const TrajEvalReport& rep, const std::string& title) {
  MetricTable t;
  t.title = title;
  t.columns = {{"g_mpjpe_best", "G-MPJPE best-of-N", "mm", 1, true}, {"g_mpjpe_mean", "G-MPJPE prior mean", "mm", 1, true},
               {"g_pve_best", "G-PVE best-of-N", "mm", 1, true},     {"g_pve_mean", "G-PVE prior mean", "mm", 1, true},
               {"accel_best", "Accel best", "mm/frame^2", 2, true},  {"accel_mean", "Accel prior mean", "mm/frame^2", 2, true},
               {"seconds", "prediction time", "s", 2, true}};
  for (const TrajEvalRow& r : rep.rows)
    t.rows.push_back({"overall", r.method, {r.gmpjpe_best, r.gmpjpe_mean, r.gpve_best, r.gpve_mean, r.accel_best, r.accel_mean, r.seconds}});
  return t;
}

}  // namespace glamr::eval

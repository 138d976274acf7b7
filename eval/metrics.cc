#include "eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "src/core/error.h"

namespace glamr::eval {
namespace {

constexpr double kMm = 1000.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double MeanOf(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double sum = 0.0;
  for (double x : v) sum += x;
  return sum / static_cast<double>(v.size());
}

// Checks that two sequences have equal frame and point counts (and at least one frame).
void CheckPair(const char* metric, const PointSeq& pred, const PointSeq& gt) {
  if (pred.size() != gt.size()) {
    throw MakeError(metric, ": field pred has ", pred.size(), " frames but field gt has ", gt.size());
  }
  if (gt.empty()) throw MakeError(metric, ": field gt has no frames");
  const Eigen::Index points = gt[0].rows();
  for (size_t t = 0; t < gt.size(); ++t) {
    if (gt[t].rows() != points || pred[t].rows() != points) {
      throw MakeError(metric, ": frame ", t, " has ", pred[t].rows(), " points in field pred and ", gt[t].rows(),
                      " in field gt (frame 0 of gt has ", points, ")");
    }
    if (points == 0) throw MakeError(metric, ": frame ", t, " has no points");
  }
}

void CheckRootJoint(const char* metric, const PointSeq& seq, int root_joint) {
  if (root_joint >= 0 && !seq.empty() && root_joint >= seq[0].rows()) {
    throw MakeError(metric, ": root_joint ", root_joint, " is outside frames of ", seq[0].rows(), " points");
  }
}

Eigen::MatrixX3d Centred(const Eigen::MatrixX3d& points, int root_joint) {
  if (root_joint < 0) return points;
  Eigen::MatrixX3d out = points;
  out.rowwise() -= points.row(root_joint);
  return out;
}

// Mean row distance of two (P x 3) matrices, in metres.
double MeanDistance(const Eigen::MatrixX3d& a, const Eigen::MatrixX3d& b) {
  return (a - b).rowwise().norm().mean();
}

FrameErrors FinishAllFrames(std::vector<double> per_frame, int first_frame) {
  FrameErrors out;
  out.per_frame = std::move(per_frame);
  out.frames.resize(out.per_frame.size());
  for (size_t k = 0; k < out.frames.size(); ++k) out.frames[k] = first_frame + static_cast<int>(k);
  out.mean = MeanOf(out.per_frame);
  return out;
}

void CheckRootTrack(const char* metric, const char* field, const RootTrack& root, size_t frames) {
  if (static_cast<size_t>(root.trans.rows()) != frames || root.trans.cols() != 3) {
    throw MakeError(metric, ": field ", field, ".trans is ", root.trans.rows(), " x ", root.trans.cols(),
                    ", expected ", frames, " x 3");
  }
  if (static_cast<size_t>(root.quat.rows()) != frames || root.quat.cols() != 4) {
    throw MakeError(metric, ": field ", field, ".quat is ", root.quat.rows(), " x ", root.quat.cols(),
                    ", expected ", frames, " x 4 (w, x, y, z)");
  }
}

// Similarity-aligned error of segment [begin, end), the fit on frames [fit_begin, fit_end).
void AlignedSegmentErrors(const PointSeq& pred, const PointSeq& gt, int begin, int end, int fit_begin, int fit_end,
                          std::vector<double>* per_frame) {
  const Similarity gt_from_pred =
      FitSimilarity(StackFrames(pred, fit_begin, fit_end), StackFrames(gt, fit_begin, fit_end), /*with_scale=*/true);
  for (int t = begin; t < end; ++t) per_frame->push_back(kMm * MeanDistance(gt_from_pred.Apply(pred[t]), gt[t]));
}

}  // namespace

PointSeq PointSeqFromStacked(const Eigen::MatrixXd& stacked, int points_per_frame) {
  if (points_per_frame <= 0) throw MakeError("PointSeqFromStacked: points_per_frame must be positive, got ", points_per_frame);
  if (stacked.cols() != 3) throw MakeError("PointSeqFromStacked: field stacked has ", stacked.cols(), " columns, expected 3");
  if (stacked.rows() % points_per_frame != 0) {
    throw MakeError("PointSeqFromStacked: field stacked has ", stacked.rows(), " rows, not a multiple of ",
                    points_per_frame, " points per frame");
  }
  const Eigen::Index frames = stacked.rows() / points_per_frame;
  PointSeq out(frames);
  for (Eigen::Index t = 0; t < frames; ++t) out[t] = stacked.middleRows(t * points_per_frame, points_per_frame);
  return out;
}

RootTrack RootTrackFromAxisAngle(const Eigen::MatrixXd& trans, const Eigen::MatrixXd& root_orient_aa) {
  if (trans.cols() != 3 || root_orient_aa.cols() != 3 || trans.rows() != root_orient_aa.rows()) {
    throw MakeError("RootTrackFromAxisAngle: field trans is ", trans.rows(), " x ", trans.cols(),
                    " and field root_orient is ", root_orient_aa.rows(), " x ", root_orient_aa.cols(),
                    "; both must be T x 3");
  }
  RootTrack out;
  out.trans = trans;
  out.quat.resize(trans.rows(), 4);
  for (Eigen::Index t = 0; t < trans.rows(); ++t) {
    out.quat.row(t) = rot::AxisAngleToQuat<double>(root_orient_aa.row(t).transpose()).transpose();
  }
  return out;
}

RootTrack RootTrackFromClip(const MotionClip& clip) {
  return RootTrackFromAxisAngle(clip.trans, clip.root_orient);
}

Quat BaseOrientation() { return Quat(0.5, 0.5, 0.5, 0.5); }

double RootHeading(const Quat& root_orient_world) {
  return rot::HeadingAngle<double>(rot::QuatMul<double>(root_orient_world, rot::QuatConj<double>(BaseOrientation())));
}

std::vector<int> WindowStarts(int num_frames, const GlobalErrorOptions& options) {
  if (!(options.fps > 0.0) || !(options.window_s > 0.0)) {
    throw MakeError("G-MPJPE: options fps (", options.fps, ") and window_s (", options.window_s, ") must be positive");
  }
  const int window = std::max(1, static_cast<int>(std::lround(options.window_s * options.fps)));
  std::vector<int> starts;
  for (int s = 0; s < num_frames; s += window) starts.push_back(s);
  return starts;
}

Eigen::MatrixX3d ToHeadingFrame(const Eigen::MatrixX3d& points, const Vec3& root_pos, const Quat& root_orient_world) {
  const double phi = RootHeading(root_orient_world);
  const double c = std::cos(phi), s = std::sin(phi);
  Mat3 heading_from_world;  // Rz(-phi)
  heading_from_world << c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0;
  Eigen::MatrixX3d shifted = points;
  shifted.col(0).array() -= root_pos.x();
  shifted.col(1).array() -= root_pos.y();
  return shifted * heading_from_world.transpose();
}

FrameErrors GlobalPointError(const PointSeq& pred, const PointSeq& gt, const RootTrack& pred_root,
                             const RootTrack& gt_root, const GlobalErrorOptions& options) {
  CheckPair("G-MPJPE", pred, gt);
  CheckRootTrack("G-MPJPE", "pred_root", pred_root, pred.size());
  CheckRootTrack("G-MPJPE", "gt_root", gt_root, gt.size());
  const int frames = static_cast<int>(gt.size());
  const std::vector<int> starts = WindowStarts(frames, options);
  std::vector<double> per_frame;
  per_frame.reserve(frames);
  for (size_t w = 0; w < starts.size(); ++w) {
    const int s = starts[w];
    const int e = w + 1 < starts.size() ? starts[w + 1] : frames;
    const Vec3 pred_xy = pred_root.trans.row(s).transpose();
    const Vec3 gt_xy = gt_root.trans.row(s).transpose();
    const Quat pred_q = pred_root.quat.row(s).transpose();
    const Quat gt_q = gt_root.quat.row(s).transpose();
    for (int t = s; t < e; ++t) {
      per_frame.push_back(kMm * MeanDistance(ToHeadingFrame(pred[t], pred_xy, pred_q), ToHeadingFrame(gt[t], gt_xy, gt_q)));
    }
  }
  return FinishAllFrames(std::move(per_frame), 0);
}

double PaMpjpeFrame(const Eigen::MatrixX3d& pred, const Eigen::MatrixX3d& gt, int root_joint) {
  if (pred.rows() != gt.rows() || gt.rows() == 0) {
    throw MakeError("PA-MPJPE: field pred has ", pred.rows(), " joints and field gt ", gt.rows());
  }
  if (root_joint >= gt.rows()) throw MakeError("PA-MPJPE: root_joint ", root_joint, " outside ", gt.rows(), " joints");
  const Eigen::MatrixX3d p = Centred(pred, root_joint);
  const Eigen::MatrixX3d g = Centred(gt, root_joint);
  const Similarity gt_from_pred = FitSimilarity(p, g, /*with_scale=*/true);
  return kMm * MeanDistance(gt_from_pred.Apply(p), g);
}

PaMpjpeResult PaMpjpe(const PointSeq& pred, const PointSeq& gt, const std::vector<bool>& visible,
                      const std::vector<PointSeq>& invisible_samples, const PaMpjpeOptions& options) {
  CheckPair("PA-MPJPE", pred, gt);
  CheckRootJoint("PA-MPJPE", gt, options.root_joint);
  const size_t frames = gt.size();
  if (visible.size() != frames) {
    throw MakeError("PA-MPJPE: field visible has ", visible.size(), " entries, expected one per frame (", frames, ")");
  }
  for (size_t n = 0; n < invisible_samples.size(); ++n) {
    if (invisible_samples[n].size() != frames) {
      throw MakeError("PA-MPJPE: field invisible_samples[", n, "] has ", invisible_samples[n].size(),
                      " frames, expected ", frames);
    }
    for (size_t t = 0; t < frames; ++t) {
      if (!visible[t] && invisible_samples[n][t].rows() != gt[t].rows()) {
        throw MakeError("PA-MPJPE: field invisible_samples[", n, "] frame ", t, " has ", invisible_samples[n][t].rows(),
                        " joints, expected ", gt[t].rows());
      }
    }
  }

  PaMpjpeResult out;
  out.per_frame.assign(frames, kNaN);
  std::vector<size_t> hidden;
  for (size_t t = 0; t < frames; ++t) {
    if (visible[t] || invisible_samples.empty()) out.per_frame[t] = PaMpjpeFrame(pred[t], gt[t], options.root_joint);
    if (!visible[t]) hidden.push_back(t);
  }
  if (!invisible_samples.empty() && !hidden.empty()) {
    // errors[n][k]: sample n at hidden frame k.
    std::vector<std::vector<double>> errors(invisible_samples.size(), std::vector<double>(hidden.size()));
    for (size_t n = 0; n < invisible_samples.size(); ++n) {
      for (size_t k = 0; k < hidden.size(); ++k) {
        errors[n][k] = PaMpjpeFrame(invisible_samples[n][hidden[k]], gt[hidden[k]], options.root_joint);
      }
    }
    for (const std::vector<double>& e : errors) out.sample_invisible.push_back(MeanOf(e));
    if (options.best_of == BestOfMode::kPerSequence) {
      size_t best = 0;
      for (size_t n = 1; n < errors.size(); ++n)
        if (out.sample_invisible[n] < out.sample_invisible[best]) best = n;
      out.best_sample = static_cast<int>(best);
      for (size_t k = 0; k < hidden.size(); ++k) out.per_frame[hidden[k]] = errors[best][k];
    } else {
      for (size_t k = 0; k < hidden.size(); ++k) {
        double m = errors[0][k];
        for (size_t n = 1; n < errors.size(); ++n) m = std::min(m, errors[n][k]);
        out.per_frame[hidden[k]] = m;
      }
    }
  }

  std::vector<double> vis, inv;
  for (size_t t = 0; t < frames; ++t) (visible[t] ? vis : inv).push_back(out.per_frame[t]);
  out.visible = MeanOf(vis);
  out.invisible = MeanOf(inv);
  out.all = MeanOf(out.per_frame);
  out.num_visible = static_cast<int>(vis.size());
  out.num_invisible = static_cast<int>(inv.size());
  return out;
}

FrameErrors Mpjpe(const PointSeq& pred, const PointSeq& gt, int root_joint) {
  CheckPair("MPJPE", pred, gt);
  CheckRootJoint("MPJPE", gt, root_joint);
  std::vector<double> per_frame;
  per_frame.reserve(gt.size());
  for (size_t t = 0; t < gt.size(); ++t) {
    per_frame.push_back(kMm * MeanDistance(Centred(pred[t], root_joint), Centred(gt[t], root_joint)));
  }
  return FinishAllFrames(std::move(per_frame), 0);
}

FrameErrors AccelError(const PointSeq& pred, const PointSeq& gt, int root_joint) {
  CheckPair("Accel", pred, gt);
  CheckRootJoint("Accel", gt, root_joint);
  std::vector<double> per_frame;
  for (size_t t = 1; t + 1 < gt.size(); ++t) {
    const Eigen::MatrixX3d acc_pred =
        Centred(pred[t + 1], root_joint) - 2.0 * Centred(pred[t], root_joint) + Centred(pred[t - 1], root_joint);
    const Eigen::MatrixX3d acc_gt =
        Centred(gt[t + 1], root_joint) - 2.0 * Centred(gt[t], root_joint) + Centred(gt[t - 1], root_joint);
    per_frame.push_back(kMm * MeanDistance(acc_pred, acc_gt));
  }
  return FinishAllFrames(std::move(per_frame), 1);
}

std::vector<std::pair<int, int>> WorldSegments(int num_frames, const WorldSegmentOptions& options) {
  if (options.segment_frames < 3) {
    throw MakeError("W-MPJPE: options segment_frames must be at least 3, got ", options.segment_frames);
  }
  std::vector<std::pair<int, int>> segments;
  for (int s = 0; s < num_frames; s += options.segment_frames) {
    segments.emplace_back(s, std::min(num_frames, s + options.segment_frames));
  }
  // A last segment of 1-2 frames cannot carry its own 2-frame fit: merge it.
  if (segments.size() >= 2 && segments.back().second - segments.back().first <= 2) {
    segments[segments.size() - 2].second = segments.back().second;
    segments.pop_back();
  }
  return segments;
}

FrameErrors WMpjpe(const PointSeq& pred, const PointSeq& gt, const WorldSegmentOptions& options) {
  CheckPair("W-MPJPE", pred, gt);
  std::vector<double> per_frame;
  for (const auto& [begin, end] : WorldSegments(static_cast<int>(gt.size()), options)) {
    AlignedSegmentErrors(pred, gt, begin, end, begin, std::min(end, begin + 2), &per_frame);
  }
  return FinishAllFrames(std::move(per_frame), 0);
}

FrameErrors WaMpjpe(const PointSeq& pred, const PointSeq& gt, const WorldSegmentOptions& options) {
  CheckPair("WA-MPJPE", pred, gt);
  std::vector<double> per_frame;
  for (const auto& [begin, end] : WorldSegments(static_cast<int>(gt.size()), options)) {
    AlignedSegmentErrors(pred, gt, begin, end, begin, end, &per_frame);
  }
  return FinishAllFrames(std::move(per_frame), 0);
}

double Rte(const Eigen::MatrixXd& pred_root, const Eigen::MatrixXd& gt_root) {
  if (pred_root.cols() != 3 || gt_root.cols() != 3 || pred_root.rows() != gt_root.rows() || gt_root.rows() == 0) {
    throw MakeError("RTE: field pred_root is ", pred_root.rows(), " x ", pred_root.cols(), " and field gt_root ",
                    gt_root.rows(), " x ", gt_root.cols(), "; both must be the same T x 3 (T >= 1)");
  }
  const Eigen::MatrixX3d pred = pred_root, gt = gt_root;
  const Similarity gt_from_pred = FitSimilarity(pred, gt, /*with_scale=*/false);
  const double mean_err = (gt_from_pred.Apply(pred) - gt).rowwise().norm().mean();
  double length = 0.0;
  for (Eigen::Index t = 1; t < gt.rows(); ++t) length += (gt.row(t) - gt.row(t - 1)).norm();
  if (!(length > 0.0)) return kNaN;
  return 100.0 * mean_err / length;
}

FrameErrors Jitter(const PointSeq& joints, double fps) {
  if (!(fps > 0.0)) throw MakeError("Jitter: fps must be positive, got ", fps);
  if (joints.empty()) throw MakeError("Jitter: field joints has no frames");
  for (size_t t = 0; t < joints.size(); ++t) {
    if (joints[t].rows() != joints[0].rows() || joints[t].rows() == 0) {
      throw MakeError("Jitter: frame ", t, " of field joints has ", joints[t].rows(), " points, frame 0 has ",
                      joints[0].rows());
    }
  }
  const double scale = fps * fps * fps / 10.0;
  std::vector<double> per_frame;
  for (size_t t = 1; t + 2 < joints.size(); ++t) {
    const Eigen::MatrixX3d jerk = joints[t + 2] - 3.0 * joints[t + 1] + 3.0 * joints[t] - joints[t - 1];
    per_frame.push_back(scale * jerk.rowwise().norm().mean());
  }
  return FinishAllFrames(std::move(per_frame), 1);
}

FrameErrors FootSliding(const PointSeq& pred, const PointSeq& gt, const FootSlidingOptions& options) {
  CheckPair("Foot sliding", pred, gt);
  for (int p : options.foot_points) {
    if (p < 0 || p >= gt[0].rows()) {
      throw MakeError("Foot sliding: options foot_points holds ", p, ", outside frames of ", gt[0].rows(), " points");
    }
  }
  FrameErrors out;
  double sum = 0.0;
  int contacts = 0;
  for (size_t t = 0; t + 1 < gt.size(); ++t) {
    double frame_sum = 0.0;
    int frame_contacts = 0;
    for (int p : options.foot_points) {
      if ((gt[t + 1].row(p) - gt[t].row(p)).norm() < options.contact_threshold_m) {
        frame_sum += kMm * (pred[t + 1].row(p) - pred[t].row(p)).norm();
        ++frame_contacts;
      }
    }
    if (frame_contacts > 0) {
      out.per_frame.push_back(frame_sum / frame_contacts);
      out.frames.push_back(static_cast<int>(t));
      sum += frame_sum;
      contacts += frame_contacts;
    }
  }
  out.mean = contacts > 0 ? sum / contacts : kNaN;
  return out;
}

}  // namespace glamr::eval

#include "eval/infiller_eval.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "eval/kinetic.h"
#include "eval/metrics.h"
#include "src/body/body_model.h"
#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/rotation.h"
#include "src/nn/nn_common.h"

namespace glamr::eval {
namespace {

// Pelvis-centred joints of the default body (zero shape, zero root rotation), y-up: with
// KineticOptions up_axis 1 the features are those of FidSpace::kBody (ClipKineticFeatures).
PointSeq BodyJoints(const BodyPoser& poser, const Eigen::MatrixXd& pose_body) {
  PointSeq out;
  out.reserve(static_cast<size_t>(pose_body.rows()));
  for (Eigen::Index t = 0; t < pose_body.rows(); ++t) {
    JointMat pose = JointMat::Zero();
    for (int j = 1; j < kNumJoints; ++j) pose.row(j) = pose_body.block<1, 3>(t, 3 * (j - 1));
    out.push_back(poser.Joints(pose, Eigen::Vector3d::Zero()));
  }
  return out;
}

// World joints of the frames [begin, end): the clip's true root orientation and translation
// with the given body pose (rows of the window starting at clip frame w0).
PointSeq WorldJoints(const BodyPoser& poser, const MotionClip& clip, int w0, const Eigen::MatrixXd& pose_body, int begin,
                     int end) {
  PointSeq out;
  for (int t = begin; t < end; ++t) {
    JointMat pose = JointMat::Zero();
    pose.row(0) = clip.root_orient.row(w0 + t);
    for (int j = 1; j < kNumJoints; ++j) pose.row(j) = pose_body.block<1, 3>(t, 3 * (j - 1));
    out.push_back(poser.Joints(pose, clip.trans.row(w0 + t).transpose()));
  }
  return out;
}

PointSeq Slice(const PointSeq& s, int begin, int end) { return PointSeq(s.begin() + begin, s.begin() + end); }

// Sum over the steps t -> t+1 inside [begin, end) of the mean joint displacement, m.
double JointPathLength(const PointSeq& s, int begin, int end) {
  double sum = 0;
  for (int t = begin; t + 1 < end; ++t) sum += (s[t + 1] - s[t]).rowwise().norm().mean();
  return sum;
}

// Sum over frames [begin, end) of the mean joint distance between a and b, m.
double FrameDistanceSum(const PointSeq& a, const PointSeq& b, int begin, int end) {
  double sum = 0;
  for (int t = begin; t < end; ++t) sum += (a[t] - b[t]).rowwise().norm().mean();
  return sum;
}

struct Accumulator {
  double pa_sum = 0, accel_sum = 0;
  int pa_n = 0, accel_n = 0;
  std::vector<Eigen::VectorXd> features;
  // Joint path lengths of the prediction and the truth (all gaps, long gaps).
  double path = 0, gt_path = 0, path_long = 0, gt_path_long = 0;
  // Pairwise sample distances summed over frames, and the frame-pairs counted.
  double apd = 0, apd_long = 0;
  int64_t apd_n = 0, apd_long_n = 0;
  double slide_sum = 0, slide_n = 0;  // per-frame foot sliding (mm) and frames, sample-weighted
  // PA-MPJPE of every sample (not the best), summed over infilled frames: all gaps, long gaps.
  double each_sum = 0, each_n = 0, each_long_sum = 0, each_long_n = 0;
};

double Ratio(double num, double den) { return den > 0 ? num / den : std::numeric_limits<double>::quiet_NaN(); }

}  // namespace

std::vector<std::string> InfillerEvalMethods(int num_samples) {
  return {"GLAMR infiller (best of " + std::to_string(num_samples) + ")", "GLAMR infiller (prior mean)",
          "linear interpolation (slerp)", "last pose"};
}

InfillerEvalResult EvaluateInfiller(const nn::Infiller& infiller, const std::vector<MotionClip>& clips,
                                    const InfillerEvalOptions& o) {
  if (o.min_gap < 1 || o.max_gap < o.min_gap) throw MakeError("eval infiller: gap lengths [", o.min_gap, ", ", o.max_gap, "] are invalid");
  if (o.num_samples < 1) throw MakeError("eval infiller: num_samples ", o.num_samples, " must be at least 1");
  if (o.margin < 1) throw MakeError("eval infiller: margin ", o.margin, " must be at least 1");
  if (o.occlusions_per_window < 1)
    throw MakeError("eval infiller: occlusions_per_window ", o.occlusions_per_window, " must be at least 1");
  const BodyPoser poser(DefaultBodyModel(), Eigen::VectorXd::Zero(0));
  KineticOptions ko;
  ko.fps = o.fps;
  ko.up_axis = 1;  // joints are in the body's canonical y-up frame
  const int window = std::max(o.window_frames, o.max_gap + 2 * o.margin);
  const int max_gap = std::min(o.max_gap, window - 2 * o.margin);

  InfillerEvalResult res;
  const int M = 4 + static_cast<int>(o.extra_methods.size());
  std::vector<Accumulator> acc(M);
  std::vector<Eigen::VectorXd> gt_features;
  for (size_t c = 0; c < clips.size(); ++c) {
    const MotionClip& clip = clips[c];
    if (clip.pose_body.cols() != 69) throw MakeError("clip '", clip.name, "': pose_body has ", clip.pose_body.cols(), " columns");
    bool used = false;
    for (int w0 = 0; w0 + window <= clip.num_frames(); w0 += window) {
      for (int r = 0; r < o.occlusions_per_window; ++r) {
        if (o.max_windows > 0 && res.windows >= o.max_windows) break;
        nn::NormalStream rng(o.seed * 0x100000001B3ULL + c * 7919 + static_cast<uint64_t>(w0) + static_cast<uint64_t>(r) * 104729);
        const int gap = rng.UniformInt(o.min_gap, max_gap);
        const int start = rng.UniformInt(o.margin, window - o.margin - gap);
        const Eigen::MatrixXd gt_pose = clip.pose_body.middleRows(w0, window);
        std::vector<bool> vis(window, true);
        for (int t = start; t < start + gap; ++t) vis[t] = false;

        const auto t0 = std::chrono::steady_clock::now();
        nn::InfillOptions io;
        io.num_samples = o.num_samples;
        io.temperature = o.temperature;
        io.bidirectional = o.bidirectional;
        io.blend = o.blend;
        io.coarse = o.coarse.get();
        io.coarse_step = o.coarse_step;
        io.coarse_min_gap = o.coarse_min_gap;
        io.match = o.match.get();
        io.match_samples = o.match_samples;
        io.match_options = o.match_options;
        io.seed = o.seed + static_cast<uint64_t>(res.windows) * 1000;
        const nn::InfillResult samples = nn::Infill(infiller, gt_pose, vis, io);
        io.prior_mean = true;
        const nn::InfillResult mean = nn::Infill(infiller, gt_pose, vis, io);
        res.infill_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

        const PointSeq gt = BodyJoints(poser, gt_pose);
        std::vector<PointSeq> sample_joints;
        for (const Eigen::MatrixXd& s : samples.samples) sample_joints.push_back(BodyJoints(poser, s));
        std::vector<PointSeq> preds = {sample_joints[0], BodyJoints(poser, mean.samples[0]),
                                       BodyJoints(poser, SlerpInfill(gt_pose, vis)),
                                       BodyJoints(poser, LastPoseInfill(gt_pose, vis))};
        std::vector<Eigen::MatrixXd> extra_poses;
        if (!o.extra_methods.empty()) {
          Eigen::MatrixXd hidden = gt_pose;  // the extra methods never see the occluded truth
          for (int t = start; t < start + gap; ++t) hidden.row(t).setZero();
          for (const auto& extra : o.extra_methods) {
            extra_poses.push_back(extra.second(hidden, vis));
            preds.push_back(BodyJoints(poser, extra_poses.back()));
          }
        }
        // Accel: frames whose second difference touches the gap (the gap plus one frame each
        // side). FID: the infilled frames only; with the visible frames beside the gap the jump
        // with which a held pose rejoins the truth would count as motion (docs/metrics.md).
        const int f0 = start - 1, f1 = start + gap + 1;
        const bool long_gap = gap >= kLongGap;
        const double gt_path = JointPathLength(gt, start, start + gap);
        // Foot sliding: world joints over the gap plus the visible frame after it.
        const PointSeq gt_world = WorldJoints(poser, clip, w0, gt_pose, start, start + gap + 1);
        auto add_motion = [&](Accumulator& a, const std::vector<const Eigen::MatrixXd*>& poses,
                              const std::vector<const PointSeq*>& joints) {
          for (size_t k = 0; k < joints.size(); ++k) {
            const double w = 1.0 / static_cast<double>(joints.size());
            const double p = w * JointPathLength(*joints[k], start, start + gap);
            a.path += p;
            a.gt_path += w * gt_path;
            if (long_gap) {
              a.path_long += p;
              a.gt_path_long += w * gt_path;
            }
            const FrameErrors fs = FootSliding(WorldJoints(poser, clip, w0, *poses[k], start, start + gap + 1), gt_world);
            // Contacts come from the truth, so every sample has the same frames.
            for (double v : fs.per_frame) a.slide_sum += w * v;
            a.slide_n += w * static_cast<double>(fs.per_frame.size());
          }
          for (size_t i = 0; i < joints.size(); ++i)
            for (size_t j = i + 1; j < joints.size(); ++j) {
              const double d = FrameDistanceSum(*joints[i], *joints[j], start, start + gap);
              a.apd += d;
              a.apd_n += gap;
              if (long_gap) {
                a.apd_long += d;
                a.apd_long_n += gap;
              }
            }
        };
        {
          std::vector<const Eigen::MatrixXd*> sp;
          std::vector<const PointSeq*> sj;
          for (size_t k = 0; k < samples.samples.size(); ++k) {
            sp.push_back(&samples.samples[k]);
            sj.push_back(&sample_joints[k]);
          }
          add_motion(acc[0], sp, sj);
          const Eigen::MatrixXd slerp = SlerpInfill(gt_pose, vis), last = LastPoseInfill(gt_pose, vis);
          add_motion(acc[1], {&mean.samples[0]}, {&preds[1]});
          add_motion(acc[2], {&slerp}, {&preds[2]});
          add_motion(acc[3], {&last}, {&preds[3]});
          for (size_t k = 0; k < extra_poses.size(); ++k) add_motion(acc[4 + k], {&extra_poses[k]}, {&preds[4 + k]});
        }
        for (int m = 0; m < M; ++m) {
          const bool best_of = m == 0;
          const PaMpjpeResult pa = PaMpjpe(preds[m], gt, vis, best_of ? sample_joints : std::vector<PointSeq>{});
          acc[m].pa_sum += pa.invisible * pa.num_invisible;
          acc[m].pa_n += pa.num_invisible;
          // Each sample's error (PaMpjpe scored them all to find the best); the method's own otherwise.
          const std::vector<double> each = best_of ? pa.sample_invisible : std::vector<double>{pa.invisible};
          for (double e : each) {
            const double w = pa.num_invisible / static_cast<double>(each.size());
            acc[m].each_sum += w * e;
            acc[m].each_n += w;
            if (long_gap) acc[m].each_long_sum += w * e, acc[m].each_long_n += w;
          }
          const PointSeq& scored = best_of ? sample_joints[std::max(0, pa.best_sample)] : preds[m];
          const FrameErrors ae = AccelError(scored, gt);
          for (size_t k = 0; k < ae.frames.size(); ++k)
            if (ae.frames[k] >= f0 && ae.frames[k] < f1) {
              acc[m].accel_sum += ae.per_frame[k];
              ++acc[m].accel_n;
            }
          if (best_of) {
            for (const PointSeq& s : sample_joints) acc[m].features.push_back(KineticFeatures(Slice(s, start, start + gap), ko));
          } else {
            acc[m].features.push_back(KineticFeatures(Slice(preds[m], start, start + gap), ko));
          }
        }
        gt_features.push_back(KineticFeatures(Slice(gt, start, start + gap), ko));
        ++res.windows;
        res.infilled_frames += gap;
        used = true;
      }
    }
    res.clips_used += used ? 1 : 0;
  }
  if (res.windows == 0)
    throw MakeError("eval infiller: no clip has ", window, " frames (", clips.size(), " clips given)");
  const Eigen::MatrixXd gtf = StackFeatures(gt_features);
  std::vector<std::string> names = InfillerEvalMethods(o.num_samples);
  if (o.match && o.match_samples > 0)
    names[0] = o.match_samples == o.num_samples ? "motion matching (best of " + std::to_string(o.num_samples) + ")"
                                                : "GLAMR infiller + motion matching (best of " + std::to_string(o.num_samples) + ", " +
                                                      std::to_string(o.match_samples) + " matched)";
  for (const auto& extra : o.extra_methods) names.push_back(extra.first);
  for (int m = 0; m < M; ++m) {
    InfillerMethodScore s;
    s.method = names[m];
    s.pa_mpjpe_mm = acc[m].pa_sum / std::max(1, acc[m].pa_n);
    s.accel_mm = acc[m].accel_n ? acc[m].accel_sum / acc[m].accel_n : std::numeric_limits<double>::quiet_NaN();
    s.fid = s.fid_raw = std::numeric_limits<double>::quiet_NaN();
    s.speed_ratio = Ratio(acc[m].path, acc[m].gt_path);
    s.speed_ratio_long = Ratio(acc[m].path_long, acc[m].gt_path_long);
    s.sample_pa_mm = Ratio(acc[m].each_sum, acc[m].each_n);
    s.sample_pa_long_mm = Ratio(acc[m].each_long_sum, acc[m].each_long_n);
    s.apd_mm = acc[m].apd_n ? 1000.0 * acc[m].apd / static_cast<double>(acc[m].apd_n) : std::numeric_limits<double>::quiet_NaN();
    s.apd_long_mm =
        acc[m].apd_long_n ? 1000.0 * acc[m].apd_long / static_cast<double>(acc[m].apd_long_n) : std::numeric_limits<double>::quiet_NaN();
    s.foot_sliding_mm = acc[m].slide_n > 0 ? acc[m].slide_sum / acc[m].slide_n : std::numeric_limits<double>::quiet_NaN();
    if (o.fid_reference) {
      const FidResult f = ComputeFid(StackFeatures(acc[m].features), gtf, *o.fid_reference, FidSpace::kBody, o.fid);
      s.fid = f.fid;
      s.fid_raw = f.fid_raw;
      s.fid_note = f.note;
    } else {
      s.fid_note = "FID n/a: no FID reference was given";
    }
    res.methods.push_back(s);
  }
  return res;
}

MetricTable InfillerEvalTable(const std::vector<std::pair<std::string, InfillerEvalResult>>& labelled,
                              const std::string& title, const FidReference* reference) {
  MetricTable t;
  t.title = title;
  t.columns = {{"pa_mpjpe", "PA-MPJPE (infilled)", "mm", 1, true},
               {"accel", "Accel (infilled)", "mm/frame^2", 2, true},
               {"fid", "FID (kinetic)", "", 2, true},
               {"fid_raw", "FID raw units", "", 3, true},
               {"speed_ratio", "joint speed / truth", "", 2, false, false},
               {"speed_ratio_long", "joint speed / truth (gaps >= " + std::to_string(kLongGap) + ")", "", 2, false, false},
               {"sample_pa_mpjpe_long", "PA-MPJPE of each sample (gaps >= " + std::to_string(kLongGap) + ")", "mm", 1, true},
               {"apd", "APD of samples", "mm", 1, false},
               {"apd_long", "APD (gaps >= " + std::to_string(kLongGap) + ")", "mm", 1, false},
               {"foot_sliding", "foot sliding (infilled)", "mm/frame", 2, true},
               {"windows", "windows", "", 0, false, false},
               {"frames", "infilled frames", "", 0, false, false}};
  if (reference)
    t.notes.push_back("FID: kinetic features of the body pose (body space; the pelvis and its children, fixed by construction, dropped) of the infilled frames of "
                      "each gap, normalised by the fixed reference " + reference->path + " (" +
                      std::to_string(reference->num_windows) + " windows of " + std::to_string(reference->window) + " frames)");
  for (const auto& [label, r] : labelled)
    for (const InfillerMethodScore& m : r.methods) {
      t.rows.push_back({label, m.method, {m.pa_mpjpe_mm, m.accel_mm, m.fid, m.fid_raw, m.speed_ratio, m.speed_ratio_long, m.sample_pa_long_mm, m.apd_mm,
                                          m.apd_long_mm, m.foot_sliding_mm, static_cast<double>(r.windows),
                                          static_cast<double>(r.infilled_frames)}});
      if (!m.fid_note.empty()) {
        const std::string line = label + ", " + m.method + ": " + m.fid_note;
        if (std::find(t.notes.begin(), t.notes.end(), line) == t.notes.end()) t.notes.push_back(line);
      }
    }
  return t;
}

void WriteGapSweepPlot(const std::vector<std::pair<int, InfillerEvalResult>>& sweep, const std::string& path) {
  WriteGapSweepPlot(sweep, path, [](const InfillerMethodScore& m) { return m.pa_mpjpe_mm; },
                    "PA-MPJPE of infilled frames (mm) vs occlusion length (frames)");
}

void WriteGapSweepPlot(const std::vector<std::pair<int, InfillerEvalResult>>& sweep, const std::string& path,
                       const std::function<double(const InfillerMethodScore&)>& value, const std::string& title) {
  if (sweep.empty()) throw Error("WriteGapSweepPlot: no sweep points");
  const int Wpx = 900, Hpx = 540, left = 70, right = 260, top = 40, bottom = 50;
  cv::Mat img(Hpx, Wpx, CV_8UC3, cv::Scalar(255, 255, 255));
  double ymax = 1.0;
  int gmax = 1;
  for (const auto& [gap, r] : sweep) {
    gmax = std::max(gmax, gap);
    for (const InfillerMethodScore& m : r.methods)
      if (std::isfinite(value(m))) ymax = std::max(ymax, value(m));
  }
  const double step = ymax > 20.0 ? 20.0 : ymax > 2.0 ? 1.0 : 0.25;
  ymax = std::ceil(ymax / step) * step;
  auto X = [&](double g) { return left + static_cast<int>((Wpx - left - right) * g / gmax); };
  auto Y = [&](double v) { return top + static_cast<int>((Hpx - top - bottom) * (1.0 - v / ymax)); };
  cv::rectangle(img, {left, top}, {Wpx - right, Hpx - bottom}, cv::Scalar(0, 0, 0));
  for (int k = 0; k <= 4; ++k) {
    const double v = ymax * k / 4;
    cv::line(img, {left, Y(v)}, {Wpx - right, Y(v)}, cv::Scalar(225, 225, 225));
    char label[32];
    std::snprintf(label, sizeof(label), step >= 1.0 ? "%.0f" : "%.2f", v);
    cv::putText(img, label, {10, Y(v) + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0));
  }
  for (const auto& [gap, r] : sweep) {
    cv::line(img, {X(gap), Hpx - bottom}, {X(gap), Hpx - bottom + 5}, cv::Scalar(0, 0, 0));
    cv::putText(img, std::to_string(gap), {X(gap) - 10, Hpx - bottom + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0));
  }
  const cv::Scalar colors[5] = {cv::Scalar(200, 80, 0), cv::Scalar(230, 170, 60), cv::Scalar(0, 0, 220), cv::Scalar(0, 140, 0),
                                cv::Scalar(160, 0, 160)};
  const size_t nm = sweep.front().second.methods.size();
  for (size_t m = 0; m < nm; ++m) {
    std::vector<cv::Point> pts;
    for (const auto& [gap, r] : sweep)
      if (m < r.methods.size() && std::isfinite(value(r.methods[m]))) pts.emplace_back(X(gap), Y(value(r.methods[m])));
    const cv::Scalar col = colors[m % 5];
    if (pts.size() >= 2) cv::polylines(img, pts, false, col, 2, cv::LINE_AA);
    for (const cv::Point& p : pts) cv::circle(img, p, 4, col, -1, cv::LINE_AA);
    const int ly = top + 20 + 22 * static_cast<int>(m);
    cv::line(img, {Wpx - right + 15, ly - 4}, {Wpx - right + 40, ly - 4}, col, 2);
    cv::putText(img, sweep.front().second.methods[m].method, {Wpx - right + 45, ly}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(0, 0, 0));
  }
  cv::putText(img, title, {left, 25}, cv::FONT_HERSHEY_SIMPLEX,
              0.55, cv::Scalar(0, 0, 0));
  std::vector<uint8_t> png;
  if (!cv::imencode(".png", img, png)) throw MakeError(path, ": PNG encoding failed");
  AtomicWriteFile(path, png.data(), png.size());
}

}  // namespace glamr::eval

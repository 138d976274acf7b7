#include "eval/bench_eval.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <set>

#include "eval/fid.h"
#include "eval/kinetic.h"
#include "eval/metrics.h"
#include "src/core/error.h"
#include "src/core/mask.h"
#include "src/core/npy.h"
#include "src/core/validate.h"
#include "src/core/rotation.h"
#include "src/glamr/pipeline.h"
#include "src/motion/resample.h"

namespace glamr::eval {
namespace fs = std::filesystem;

const char* const kBaselineLinear = "estimates + linear interp. + static camera";
const char* const kBaselineLastPose = "estimates + last pose + static camera";
const char* const kBaselineNoTrajPred = "GLAMR w/o trajectory predictor";
const char* const kBaselineNoEgo = "GLAMR w/o opt. ego trajectory";
const char* const kBaselineConvAe = "estimates + ConvAE + static camera";
const char* const kBaselineLinearSfm = "estimates + linear interp. + SfM cameras";
const char* const kBaselineNoTrajPredSfm = "GLAMR w/o trajectory predictor (SfM cameras)";

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// (P, T, C...) array of `path` as per-person T x C matrices, checking P and T.
std::vector<Eigen::MatrixXd> PerPerson(const NpzReader& r, const std::string& name, int P, int T) {
  if (!r.Has(name)) throw MakeError(r.path(), ": field '", name, "' is missing");
  const NdArray a = r.Get(name);
  if (a.ndim() < 3 || a.shape[0] != P || a.shape[1] != T)
    throw MakeError(r.path(), ": field '", name, "' has shape ", a.ShapeString(), ", expected (", P, ", ", T, ", ...)");
  // Positions in metres, rotations in radians, shape coefficients: NaN or 1e300 would pass
  // into the metrics and show as "-" or as an error that names no file.
  RequireFiniteArray(a, r.path() + ": field '" + name + "'", 1e4);
  return a.ToMatricesXd();
}

PointSeq JointsSeq(const Eigen::MatrixXd& joints72) {
  PointSeq s(joints72.rows());
  for (Eigen::Index t = 0; t < joints72.rows(); ++t) {
    s[t].resize(kNumJoints, 3);
    for (int j = 0; j < kNumJoints; ++j) s[t].row(j) = joints72.row(t).segment<3>(3 * j);
  }
  return s;
}

PointSeq Vertices(const BodyModel& body, const WorldMotion& m) {
  const Eigen::VectorXd betas = m.betas.colwise().mean().transpose();
  BodyPoser poser(body, betas);
  const Eigen::Vector3d rest_pelvis = poser.rest_joints().row(0).transpose();
  PointSeq out(m.root_world.rows());
  RowMatX3d v;
  for (Eigen::Index t = 0; t < m.root_world.rows(); ++t) {
    JointMat pose = JointMat::Zero();
    pose.row(0) = m.root_orient.row(t);
    for (int j = 1; j < kNumJoints; ++j) pose.row(j) = m.pose_body.row(t).segment<3>(3 * (j - 1));
    poser.Pose(pose, m.root_world.row(t).transpose() - rest_pelvis, &v);
    out[t] = v;
  }
  return out;
}

PointSeq Slice(const PointSeq& s, int a, int b) { return PointSeq(s.begin() + a, s.begin() + b); }

}  // namespace

std::vector<std::pair<int, int>> FidSegments(const std::vector<bool>& visible, const BenchEvalOptions& o) {
  std::vector<std::pair<int, int>> out;
  for (const auto& [f0, f1] : FalseRuns(visible, o.min_fid_segment)) {
    if (f1 - f0 <= o.fid_window) {
      out.emplace_back(f0, f1);
      continue;
    }
    int s = f0;
    for (; s + o.fid_window <= f1; s += o.fid_stride) out.emplace_back(s, s + o.fid_window);
    if (out.back().second < f1) out.emplace_back(f1 - o.fid_window, f1);  // the run's end is covered too
  }
  return out;
}

namespace {

struct Acc {
  double sum = 0;
  double count = 0;
  void Add(double mean, double n) {
    if (n > 0 && std::isfinite(mean)) sum += mean * n, count += n;
  }
  double Mean() const { return count > 0 ? sum / count : kNaN; }
};

enum Col { kGMpjpe, kGPve, kFid, kFidRaw, kPaInv, kPaVis, kPaAll, kAccel, kWMpjpe, kWaMpjpe, kRte, kJitter, kFoot, kNumCols };

}  // namespace

struct BenchEvaluator::Impl {
  const BodyModel& body;
  BenchEvalOptions options;
  std::vector<std::string> sequences, methods;
  std::map<std::pair<std::string, std::string>, std::vector<Acc>> per_seq;  // (sequence, method)
  std::map<std::string, std::vector<Acc>> overall;
  std::map<std::string, std::vector<Eigen::VectorXd>> fid_pred;
  std::vector<Eigen::VectorXd> fid_gt;
  std::vector<FrameSeries> series;
  std::vector<std::pair<std::string, std::vector<std::pair<int, int>>>> invisible_ranges;
  Impl(const BodyModel& b, const BenchEvalOptions& o) : body(b), options(o) {}
};

BenchEvaluator::BenchEvaluator(const BodyModel& body, const BenchEvalOptions& options) : impl_(new Impl(body, options)) {}
BenchEvaluator::~BenchEvaluator() { delete impl_; }

void BenchEvaluator::AddSequence(const SequenceTruth& truth,
                                 const std::vector<std::pair<std::string, std::vector<WorldMotion>>>& methods) {
  Impl& I = *impl_;
  const int P = truth.num_people, T = truth.num_frames;
  std::set<std::string> names;
  for (const auto& [name, people] : methods) {
    if (!names.insert(name).second) throw MakeError("eval: method '", name, "' appears twice");
    if (static_cast<int>(people.size()) != P)
      throw MakeError("eval: method '", name, "' has ", people.size(), " people on ", truth.name, ", the benchmark has ", P);
    for (const WorldMotion& m : people)
      if (m.root_world.rows() != T || m.root_orient.rows() != T || m.pose_body.rows() != T || m.betas.rows() != T)
        throw MakeError("eval: method '", name, "' has ", m.root_world.rows(), " frames on ", truth.name, ", the benchmark has ", T);
    if (std::find(I.methods.begin(), I.methods.end(), name) == I.methods.end()) I.methods.push_back(name);
  }
  I.sequences.push_back(truth.name);

  GlobalErrorOptions go;
  go.fps = truth.fps;
  go.window_s = I.options.window_s;
  KineticOptions ko;
  ko.fps = truth.fps;

  // Ground truth once per person.
  std::vector<PointSeq> gt_joints(P), gt_verts(P);
  std::vector<RootTrack> gt_root(P);
  std::vector<std::pair<int, int>> any_invisible;
  std::vector<bool> all_visible(T, true);
  for (int i = 0; i < P; ++i) {
    const WorldMotion& g = truth.people[i];
    gt_joints[i] = JointsSeq(truth.joints_world[i]);
    gt_verts[i] = Vertices(I.body, g);
    gt_root[i] = RootTrackFromAxisAngle(g.root_world, g.root_orient);
    for (int t = 0; t < T; ++t) all_visible[t] = all_visible[t] && truth.visible[i][t];
    for (const auto& [f0, f1] : FidSegments(truth.visible[i], I.options))
      I.fid_gt.push_back(KineticFeatures(Slice(gt_joints[i], f0, f1), ko));
  }
  I.invisible_ranges.emplace_back(truth.name, FalseRuns(all_visible, 1));

  for (const auto& [name, people] : methods) {
    std::vector<Acc>& seq_acc = I.per_seq[{truth.name, name}];
    seq_acc.resize(kNumCols);
    std::vector<Acc>& all_acc = I.overall[name];
    all_acc.resize(kNumCols);
    auto add = [&](int col, double mean, double n) {
      seq_acc[col].Add(mean, n);
      all_acc[col].Add(mean, n);
    };
    FrameSeries fsr;
    fsr.sequence = truth.name;
    fsr.method = name;
    fsr.g_mpjpe_mm.assign(T, 0.0);
    fsr.pa_mpjpe_mm.assign(T, 0.0);
    for (int i = 0; i < P; ++i) {
      const WorldMotion& m = people[i];
      const PointSeq pj = JointsSeq(WorldJoints(I.body, m.root_world, m.root_orient, m.pose_body, m.betas));
      const RootTrack pr = RootTrackFromAxisAngle(m.root_world, m.root_orient);
      const FrameErrors g = GMpjpe(pj, gt_joints[i], pr, gt_root[i], go);
      add(kGMpjpe, g.mean, T);
      add(kGPve, GPve(Vertices(I.body, m), gt_verts[i], pr, gt_root[i], go).mean, T);
      std::vector<PointSeq> samples;
      if (m.pose_body_samples.size() > 1)
        for (const Eigen::MatrixXd& s : m.pose_body_samples)
          samples.push_back(JointsSeq(WorldJoints(I.body, m.root_world, m.root_orient, s, m.betas)));
      const PaMpjpeResult pa = PaMpjpe(pj, gt_joints[i], truth.visible[i], samples);
      add(kPaInv, pa.invisible, pa.num_invisible);
      add(kPaVis, pa.visible, pa.num_visible);
      add(kPaAll, pa.all, T);
      const FrameErrors acc = AccelError(pj, gt_joints[i]);
      add(kAccel, acc.mean, static_cast<double>(acc.per_frame.size()));
      add(kWMpjpe, WMpjpe(pj, gt_joints[i]).mean, T);
      add(kWaMpjpe, WaMpjpe(pj, gt_joints[i]).mean, T);
      Eigen::MatrixXd gt_root_pos(T, 3);
      for (int t = 0; t < T; ++t) gt_root_pos.row(t) = gt_joints[i][t].row(0);
      add(kRte, Rte(m.root_world, gt_root_pos), 1);
      const FrameErrors jit = Jitter(pj, truth.fps);
      add(kJitter, jit.mean, static_cast<double>(jit.per_frame.size()));
      const FrameErrors foot = FootSliding(pj, gt_joints[i]);
      add(kFoot, foot.mean, static_cast<double>(foot.per_frame.size()));
      for (int t = 0; t < T; ++t) {
        fsr.g_mpjpe_mm[t] += g.per_frame[t] / P;
        fsr.pa_mpjpe_mm[t] += pa.per_frame[t] / P;
      }
      for (const auto& [f0, f1] : FidSegments(truth.visible[i], I.options))
        I.fid_pred[name].push_back(KineticFeatures(Slice(pj, f0, f1), ko));
    }
    I.series.push_back(std::move(fsr));
  }
}

BenchEvaluation BenchEvaluator::Finish() const {
  const Impl& I = *impl_;
  BenchEvaluation out;
  out.methods = I.methods;
  out.series = I.series;
  out.invisible_ranges = I.invisible_ranges;
  out.table1.title = "GLAMR protocol (paper Table 1)";
  out.table1.columns = {{"g_mpjpe", "G-MPJPE (all)", "mm", 1, true},
                        {"g_pve", "G-PVE (all)", "mm", 1, true},
                        {"fid", "FID (invisible)", "", 2, true},
                        {"fid_raw", "FID raw units (invisible)", "", 3, true},
                        {"pa_mpjpe_invisible", "PA-MPJPE (invisible)", "mm", 1, true},
                        {"pa_mpjpe_visible", "PA-MPJPE (visible)", "mm", 1, true},
                        {"pa_mpjpe_all", "PA-MPJPE (all)", "mm", 1, true},
                        {"accel", "Accel (all)", "mm/frame^2", 2, true}};
  out.world.title = "World-grounded protocol";
  out.world.columns = {{"w_mpjpe100", "W-MPJPE100", "mm", 1, true},
                       {"wa_mpjpe100", "WA-MPJPE100", "mm", 1, true},
                       {"rte", "RTE", "%", 2, true},
                       {"jitter", "Jitter", "10 m/s^3", 2, true},
                       {"foot_sliding", "Foot sliding", "mm", 2, true}};
  auto rows = [&](const std::string& seq, const std::string& method, const std::vector<Acc>& acc, double fid, double fid_raw) {
    out.table1.rows.push_back({seq, method,
                               {acc[kGMpjpe].Mean(), acc[kGPve].Mean(), fid, fid_raw, acc[kPaInv].Mean(), acc[kPaVis].Mean(),
                                acc[kPaAll].Mean(), acc[kAccel].Mean()}});
    out.world.rows.push_back(
        {seq, method, {acc[kWMpjpe].Mean(), acc[kWaMpjpe].Mean(), acc[kRte].Mean(), acc[kJitter].Mean(), acc[kFoot].Mean()}});
  };
  for (const std::string& seq : I.sequences)
    for (const std::string& method : I.methods) {
      const auto it = I.per_seq.find({seq, method});
      if (it != I.per_seq.end()) rows(seq, method, it->second, kNaN, kNaN);
    }
  const FidReference* ref = I.options.fid_reference.get();
  std::vector<std::string> fid_notes;
  if (!ref) fid_notes.push_back("FID n/a: no FID reference was given (the default is models/fid_reference.npz)");
  else
    fid_notes.push_back("FID: kinetic features (world space, pelvis dropped) of the occluded frames (FidSegments), normalised by the "
                        "fixed reference " + ref->path + " (" + std::to_string(ref->num_windows) + " windows of " +
                        std::to_string(ref->window) + " frames); FID raw units: the same distance unnormalised");
  for (const std::string& method : I.methods) {
    FidResult fid;
    fid.fid = fid.fid_raw = kNaN;
    const auto f = I.fid_pred.find(method);
    if (ref) {
      const Eigen::MatrixXd none(0, 3 * kNumJoints);
      const Eigen::MatrixXd gt = I.fid_gt.empty() ? none : StackFeatures(I.fid_gt);
      const Eigen::MatrixXd pred = f == I.fid_pred.end() || f->second.empty() ? none : StackFeatures(f->second);
      fid = ComputeFid(pred, gt, *ref, FidSpace::kWorld, I.options.fid);
      if (!fid.note.empty() && std::find(fid_notes.begin(), fid_notes.end(), fid.note) == fid_notes.end()) {
        // One note per distinct message; the shrinkage intensities differ per method.
        const std::string line = fid.note.rfind("FID n/a", 0) == 0 ? fid.note : method + ": " + fid.note;
        fid_notes.push_back(line);
      }
    }
    rows("overall", method, I.overall.at(method), fid.fid, fid.fid_raw);
  }
  out.table1.notes = fid_notes;
  ValidateTable(out.table1);
  ValidateTable(out.world);
  return out;
}

// ---------------------------------------------------------------------------------------------

std::vector<std::string> BenchmarkSequences(const std::string& bench_dir) {
  if (!fs::is_directory(bench_dir)) throw MakeError("eval: benchmark folder '", bench_dir, "' does not exist");
  if (fs::exists(fs::path(bench_dir) / "gt.npz")) return {bench_dir};
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(bench_dir))
    if (e.is_directory() && fs::exists(e.path() / "gt.npz")) out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  if (out.empty()) throw MakeError("eval: '", bench_dir, "' holds no sequence (no gt.npz in it or its sub-folders)");
  return out;
}

SequenceTruth LoadSequenceTruth(const std::string& seq_dir) {
  SequenceTruth s;
  s.dir = seq_dir;
  s.name = fs::path(seq_dir).lexically_normal().filename().string();
  if (s.name.empty() || s.name == ".") s.name = fs::path(seq_dir).lexically_normal().parent_path().filename().string();
  const std::string obs_path = (fs::path(seq_dir) / "obs.npz").string(), gt_path = (fs::path(seq_dir) / "gt.npz").string();
  if (!fs::exists(gt_path)) throw MakeError(gt_path, ": does not exist (a benchmark sequence needs gt.npz)");
  if (!fs::exists(obs_path)) throw MakeError(obs_path, ": does not exist (a benchmark sequence needs obs.npz)");
  s.obs = LoadObservations(obs_path);
  s.fps = s.obs.fps;
  s.num_people = s.obs.num_people;
  s.num_frames = s.obs.num_frames;
  s.visible = s.obs.visible;
  const int P = s.num_people, T = s.num_frames;
  NpzReader r(gt_path);
  const auto trans = PerPerson(r, "trans", P, T), orient = PerPerson(r, "root_orient", P, T), pose = PerPerson(r, "pose_body", P, T);
  const auto joints = PerPerson(r, "joints_world", P, T);
  if (!r.Has("betas")) throw MakeError(gt_path, ": field 'betas' is missing");
  const NdArray betas_a = r.Get("betas");
  RequireFiniteArray(betas_a, gt_path + ": field 'betas'", 1e4);
  const Eigen::MatrixXd betas = betas_a.ToMatrixXd();
  if (betas.rows() != P) throw MakeError(gt_path, ": field 'betas' has ", betas.rows(), " rows, expected ", P);
  for (int i = 0; i < P; ++i) {
    if (pose[i].cols() != 69) throw MakeError(gt_path, ": field 'pose_body' must be (P, T, 69)");
    if (joints[i].cols() != 3 * kNumJoints) throw MakeError(gt_path, ": field 'joints_world' must be (P, T, 24, 3)");
    WorldMotion m;
    m.root_world = joints[i].leftCols<3>();
    m.root_orient = orient[i];
    m.pose_body = pose[i];
    m.betas = betas.row(i).replicate(T, 1);
    s.people.push_back(std::move(m));
    s.joints_world.push_back(joints[i]);
  }
  return s;
}

std::vector<WorldMotion> LoadResultMotion(const std::string& path, int P, int T, double fps) {
  if (!fs::exists(path)) throw MakeError(path, ": does not exist (run `glamr run` on the sequence first)");
  NpzReader r(path);
  if (std::isfinite(fps) && r.Has("fps")) {
    const std::vector<double> f = r.Get("fps").As<double>();
    if (f.size() != 1 || !(std::abs(f[0] - fps) <= 1e-6 * fps))
      throw MakeError(path, ": field 'fps' is ", f.empty() ? std::string("empty") : ShortNumber(f[0]), ", the sequence's is ",
                      ShortNumber(fps), " (a result of other input?)");
  }
  const auto root = PerPerson(r, "root_world", P, T), orient = PerPerson(r, "root_orient", P, T), pose = PerPerson(r, "pose_body", P, T);
  const auto betas = PerPerson(r, "betas_per_frame", P, T);
  std::vector<WorldMotion> out(P);
  for (int i = 0; i < P; ++i) {
    out[i].root_world = root[i];
    out[i].root_orient = orient[i];
    out[i].pose_body = pose[i];
    out[i].betas = betas[i];
    if (pose[i].cols() != 69) throw MakeError(path, ": field 'pose_body' must be (P, T, 69)");
  }
  if (r.Has("pose_body_samples")) {
    const NdArray a = r.Get("pose_body_samples");
    RequireFiniteArray(a, path + ": field 'pose_body_samples'", 1e4);
    if (a.ndim() != 4 || a.shape[1] != P || a.shape[2] != T || a.shape[3] != 69)
      throw MakeError(path, ": field 'pose_body_samples' has shape ", a.ShapeString(), ", expected (N, ", P, ", ", T, ", 69)");
    const std::vector<double> v = a.As<double>();
    for (int64_t n = 0; n < a.shape[0]; ++n)
      for (int i = 0; i < P; ++i) {
        Eigen::MatrixXd m(T, 69);
        for (int t = 0; t < T; ++t)
          for (int c = 0; c < 69; ++c) m(t, c) = v[((static_cast<size_t>(n) * P + i) * T + t) * 69 + c];
        out[i].pose_body_samples.push_back(std::move(m));
      }
  }
  return out;
}

std::vector<WorldMotion> StaticCameraBaseline(const BodyModel& body, const Observations& obs, bool last_pose) {
  const int P = obs.num_people;
  int anchor = 0, best = -1;
  for (int i = 0; i < P; ++i) {
    const int n = static_cast<int>(std::count(obs.visible[i].begin(), obs.visible[i].end(), true));
    if (n > best) best = n, anchor = i;
  }
  if (best <= 0) throw MakeError(obs.path, ": no person is visible in any frame");
  std::vector<WorldMotion> out(P);
  for (int i = 0; i < P; ++i) {
    const std::vector<bool>& vis = obs.visible[i];
    if (std::none_of(vis.begin(), vis.end(), [](bool b) { return b; }))
      throw MakeError(obs.path, ": person ", i, " is never visible; the baselines have nothing to start from");
    out[i].pose_body = last_pose ? LastPoseInfill(obs.est_pose_body[i], vis) : SlerpInfill(obs.est_pose_body[i], vis);
    out[i].betas = last_pose ? LastPoseInfill(obs.est_betas[i], vis) : InterpolateRows(obs.est_betas[i], vis);
  }
  const Eigen::Matrix4d C = LevelStaticCamera(body, obs.est_root_cam[anchor], obs.est_orient_cam[anchor], out[anchor].pose_body,
                                              out[anchor].betas, obs.visible[anchor]);
  for (int i = 0; i < P; ++i)
    StaticCameraTrajectory(C, obs.est_root_cam[i], obs.est_orient_cam[i], obs.visible[i], last_pose, &out[i].root_world,
                           &out[i].root_orient);
  return out;
}

std::vector<WorldMotion> EstimatesBaseline(const BodyModel& body, const Observations& obs, const PoseInfillFn& pose_infill,
                                           const std::vector<Eigen::Matrix4d>& cam_from_world) {
  std::vector<WorldMotion> out = StaticCameraBaseline(body, obs, false);
  const int P = obs.num_people, T = obs.num_frames;
  for (int i = 0; i < P && pose_infill; ++i) {
    const Eigen::MatrixXd p = pose_infill(obs.est_pose_body[i], obs.visible[i]);
    if (p.rows() != T || p.cols() != obs.est_pose_body[i].cols())
      throw MakeError("EstimatesBaseline: the pose infiller returned ", p.rows(), " x ", p.cols(), " for ", T, " frames");
    out[i].pose_body = p;
  }
  if (cam_from_world.empty()) return out;
  if (static_cast<int>(cam_from_world.size()) != T)
    throw MakeError("EstimatesBaseline: ", cam_from_world.size(), " cameras for ", T, " frames");
  for (int i = 0; i < P; ++i)
    CameraPathTrajectory(cam_from_world, obs.est_root_cam[i], obs.est_orient_cam[i], obs.visible[i], &out[i].root_world,
                         &out[i].root_orient);
  return out;
}

}  // namespace glamr::eval

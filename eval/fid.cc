#include "eval/fid.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "eval/kinetic.h"
#include "src/core/error.h"
#include "src/core/npy.h"

namespace glamr::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kNumFeatures = 3 * kNumJoints;

struct Gaussian {
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;
  double lambda = 0;
};

// Mean and covariance of the rows of x: the sample covariance, or the shrunk one when there
// are fewer than twice as many rows as columns.
Gaussian Fit(const Eigen::MatrixXd& x) {
  Gaussian g;
  g.mean = x.colwise().mean().transpose();
  if (x.rows() < 2 * x.cols()) {
    g.cov = ShrunkCovariance(x, &g.lambda);
  } else {
    const Eigen::MatrixXd c = x.rowwise() - g.mean.transpose();
    g.cov = c.transpose() * c / static_cast<double>(x.rows() - 1);
  }
  return g;
}

Eigen::MatrixXd KeepColumns(const Eigen::MatrixXd& x, const std::vector<int>& kept) {
  Eigen::MatrixXd out(x.rows(), static_cast<Eigen::Index>(kept.size()));
  for (size_t k = 0; k < kept.size(); ++k) out.col(static_cast<Eigen::Index>(k)) = x.col(kept[k]);
  return out;
}

Eigen::VectorXd KeepEntries(const Eigen::VectorXd& v, const std::vector<int>& kept) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(kept.size()));
  for (size_t k = 0; k < kept.size(); ++k) out[static_cast<Eigen::Index>(k)] = v[kept[k]];
  return out;
}

Eigen::MatrixXd KeepBlock(const Eigen::MatrixXd& m, const std::vector<int>& kept) {
  const Eigen::Index n = static_cast<Eigen::Index>(kept.size());
  Eigen::MatrixXd out(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) out(i, j) = m(kept[i], kept[j]);
  return out;
}

FidReferenceStats StatsOf(const Eigen::MatrixXd& f) {
  FidReferenceStats s;
  s.mean = f.colwise().mean().transpose();
  const Eigen::MatrixXd c = f.rowwise() - s.mean.transpose();
  s.std = (c.colwise().squaredNorm() / static_cast<double>(f.rows())).cwiseSqrt().transpose();
  s.cov = c.transpose() * c / static_cast<double>(std::max<Eigen::Index>(1, f.rows() - 1));
  return s;
}

void CheckKeptVary(const FidReferenceStats& s, const std::string& where, const char* space) {
  for (int f : s.kept)
    if (!(s.std[f] > 0) || !std::isfinite(s.std[f]))
      throw MakeError(where, ": feature ", f, " (joint ", f / 3, ") of the ", space, " space does not vary over the reference (std ",
                      s.std[f], "); a reference must be large and varied");
}

}  // namespace

const char* FidSpaceName(FidSpace space) { return space == FidSpace::kWorld ? "world" : "body"; }

std::vector<int> FidKeptFeatures(FidSpace space) {
  // World: joint 0 (the pelvis) is the root. Body: joints 1-3 hang rigidly off the unrotated
  // pelvis too.
  const int first = space == FidSpace::kWorld ? 1 : 4;
  std::vector<int> kept;
  for (int f = 3 * first; f < kNumFeatures; ++f) kept.push_back(f);
  return kept;
}

Eigen::VectorXd ClipKineticFeatures(const BodyPoser& poser, const MotionClip& clip, int begin, int end, FidSpace space) {
  if (begin < 0 || end > clip.num_frames() || end - begin < 3)
    throw MakeError("clip '", clip.name, "': frames [", begin, ", ", end, ") are not a range of at least 3 of its ",
                    clip.num_frames(), " frames");
  std::vector<Eigen::MatrixX3d> joints;
  joints.reserve(static_cast<size_t>(end - begin));
  for (int t = begin; t < end; ++t) {
    JointMat pose = JointMat::Zero();
    if (space == FidSpace::kWorld) pose.row(0) = clip.root_orient.row(t);
    for (int j = 1; j < kNumJoints; ++j) pose.row(j) = clip.pose_body.block<1, 3>(t, 3 * (j - 1));
    const Eigen::Vector3d trans = space == FidSpace::kWorld ? Eigen::Vector3d(clip.trans.row(t).transpose()) : Eigen::Vector3d::Zero();
    joints.emplace_back(poser.Joints(pose, trans));
  }
  KineticOptions ko;
  ko.fps = clip.fps;
  ko.up_axis = space == FidSpace::kWorld ? 2 : 1;
  return KineticFeatures(joints, ko);
}

Eigen::MatrixXd FidReferenceWindows(const std::vector<MotionClip>& clips, const FidReferenceOptions& o, const BodyModel& body,
                                    FidSpace space) {
  if (o.window < 3) throw MakeError("FID reference: window ", o.window, " must be at least 3 frames");
  if (o.stride < 1) throw MakeError("FID reference: stride ", o.stride, " must be at least 1 frame");
  const BodyPoser poser(body, Eigen::VectorXd::Zero(body.num_betas()));
  std::vector<Eigen::VectorXd> rows;
  for (const MotionClip& c : clips) {
    if (c.pose_body.cols() != 69 || c.root_orient.rows() != c.num_frames() || c.pose_body.rows() != c.num_frames())
      throw MakeError("FID reference: clip '", c.name, "' has inconsistent arrays (trans ", c.trans.rows(), " rows, root_orient ",
                      c.root_orient.rows(), ", pose_body ", c.pose_body.rows(), " x ", c.pose_body.cols(), ")");
    if (c.fps != clips.front().fps)
      throw MakeError("FID reference: clip '", c.name, "' is at ", c.fps, " fps, clip '", clips.front().name, "' at ",
                      clips.front().fps);
    for (int s = 0; s + o.window <= c.num_frames(); s += o.stride) rows.push_back(ClipKineticFeatures(poser, c, s, s + o.window, space));
  }
  if (rows.empty()) throw MakeError("FID reference: none of the ", clips.size(), " clips has ", o.window, " frames");
  return StackFeatures(rows);
}

FidReference ComputeFidReference(const std::vector<MotionClip>& clips, const FidReferenceOptions& o, const BodyModel& body) {
  FidReference r;
  r.window = o.window;
  r.stride = o.stride;
  const Eigen::MatrixXd world = FidReferenceWindows(clips, o, body, FidSpace::kWorld);
  const Eigen::MatrixXd body_f = FidReferenceWindows(clips, o, body, FidSpace::kBody);
  r.fps = clips.front().fps;
  for (const MotionClip& c : clips)
    if (c.num_frames() >= o.window) {
      ++r.num_clips;
      r.num_frames += c.num_frames();
    }
  r.num_windows = static_cast<int>(world.rows());
  r.world = StatsOf(world);
  r.body = StatsOf(body_f);
  r.world.kept = FidKeptFeatures(FidSpace::kWorld);
  r.body.kept = FidKeptFeatures(FidSpace::kBody);
  CheckKeptVary(r.world, "FID reference", "world");
  CheckKeptVary(r.body, "FID reference", "body");
  return r;
}

void WriteFidReference(const FidReference& r, const std::string& path) {
  NpzMap m;
  m["window"] = NdArray::From<int64_t>({}, {r.window});
  m["stride"] = NdArray::From<int64_t>({}, {r.stride});
  m["fps"] = NdArray::From<double>({}, {r.fps});
  m["num_clips"] = NdArray::From<int64_t>({}, {r.num_clips});
  m["num_windows"] = NdArray::From<int64_t>({}, {r.num_windows});
  m["num_frames"] = NdArray::From<int64_t>({}, {r.num_frames});
  for (FidSpace sp : {FidSpace::kWorld, FidSpace::kBody}) {
    const std::string p = FidSpaceName(sp);
    const FidReferenceStats& s = r.Stats(sp);
    m[p + "_mean"] = NdArray::From<double>({kNumFeatures}, std::vector<double>(s.mean.data(), s.mean.data() + s.mean.size()));
    m[p + "_std"] = NdArray::From<double>({kNumFeatures}, std::vector<double>(s.std.data(), s.std.data() + s.std.size()));
    m[p + "_cov"] = NdArray::FromMatrix<double>(s.cov);
    m[p + "_kept"] = NdArray::From<int64_t>({static_cast<int64_t>(s.kept.size())}, std::vector<int64_t>(s.kept.begin(), s.kept.end()));
  }
  m["provenance"] = NdArray::FromString(r.provenance);
  WriteNpz(path, m);
}

FidReference LoadFidReference(const std::string& path) {
  NpzReader z(path);
  auto get = [&](const std::string& name, std::vector<int64_t> shape) {
    if (!z.Has(name)) throw MakeError(path, ": member '", name, "' is missing (not an FID reference? make one with `glamr eval fid-reference`)");
    NdArray a = z.Get(name);
    if (a.shape != shape) {
      std::ostringstream want;
      want << '(';
      for (size_t k = 0; k < shape.size(); ++k) want << (k ? ", " : "") << shape[k];
      want << (shape.size() == 1 ? ",)" : ")");
      throw MakeError(path, ": member '", name, "' has shape ", a.ShapeString(), ", expected ", want.str());
    }
    const std::vector<double> v = a.As<double>();
    for (double x : v)
      if (!std::isfinite(x)) throw MakeError(path, ": member '", name, "' holds a non-finite value");
    return v;
  };
  auto scalar = [&](const std::string& name) { return get(name, {})[0]; };
  FidReference r;
  r.path = path;
  r.window = static_cast<int>(scalar("window"));
  r.stride = static_cast<int>(scalar("stride"));
  r.fps = scalar("fps");
  r.num_clips = static_cast<int>(scalar("num_clips"));
  r.num_windows = static_cast<int>(scalar("num_windows"));
  r.num_frames = static_cast<int64_t>(scalar("num_frames"));
  if (r.num_windows < 2) throw MakeError(path, ": member 'num_windows' is ", r.num_windows, ", a reference needs many windows");
  for (FidSpace sp : {FidSpace::kWorld, FidSpace::kBody}) {
    const std::string p = FidSpaceName(sp);
    FidReferenceStats& s = sp == FidSpace::kWorld ? r.world : r.body;
    const std::vector<double> mean = get(p + "_mean", {kNumFeatures}), sd = get(p + "_std", {kNumFeatures});
    const std::vector<double> cov = get(p + "_cov", {kNumFeatures, kNumFeatures});
    s.mean = Eigen::Map<const Eigen::VectorXd>(mean.data(), kNumFeatures);
    s.std = Eigen::Map<const Eigen::VectorXd>(sd.data(), kNumFeatures);
    s.cov = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(cov.data(), kNumFeatures, kNumFeatures);
    const std::string kname = p + "_kept";
    if (!z.Has(kname)) throw MakeError(path, ": member '", kname, "' is missing");
    const NdArray kept = z.Get(kname);
    if (kept.ndim() != 1 || kept.size() == 0)
      throw MakeError(path, ": member '", kname, "' has shape ", kept.ShapeString(), ", expected (K,)");
    for (int64_t f : kept.As<int64_t>()) {
      if (f < 0 || f >= kNumFeatures) throw MakeError(path, ": member '", kname, "' holds feature ", f, ", outside 0..", kNumFeatures - 1);
      if (!s.kept.empty() && f <= s.kept.back()) throw MakeError(path, ": member '", kname, "' must be strictly increasing");
      s.kept.push_back(static_cast<int>(f));
    }
    CheckKeptVary(s, path, p.c_str());
  }
  if (z.Has("provenance")) r.provenance = z.Get("provenance").AsString();
  return r;
}

Eigen::MatrixXd ShrunkCovariance(const Eigen::MatrixXd& x, double* lambda) {
  const Eigen::Index n = x.rows(), p = x.cols();
  if (n < 2) throw MakeError("ShrunkCovariance: ", n, " rows, at least 2 are needed");
  const Eigen::MatrixXd c = x.rowwise() - x.colwise().mean();
  const double nd = static_cast<double>(n);
  Eigen::MatrixXd s = c.transpose() * c / (nd - 1);
  // w_kij = c_ki c_kj; s_ij = n / (n - 1) mean_k w_kij; Var(s_ij) = n / (n - 1)^3 sum_k (w_kij - mean w_ij)^2.
  const Eigen::MatrixXd c2 = c.array().square().matrix();
  const Eigen::MatrixXd sum_w2 = c2.transpose() * c2;
  double num = 0, den = 0;
  for (Eigen::Index i = 0; i < p; ++i)
    for (Eigen::Index j = 0; j < p; ++j) {
      if (i == j) continue;
      const double wbar = s(i, j) * (nd - 1) / nd;
      num += nd / ((nd - 1) * (nd - 1) * (nd - 1)) * std::max(0.0, sum_w2(i, j) - nd * wbar * wbar);
      den += s(i, j) * s(i, j);
    }
  const double lam = den > 0 ? std::clamp(num / den, 0.0, 1.0) : 1.0;
  for (Eigen::Index i = 0; i < p; ++i)
    for (Eigen::Index j = 0; j < p; ++j)
      if (i != j) s(i, j) *= 1.0 - lam;
  if (lambda) *lambda = lam;
  return s;
}

FidResult ComputeFid(const Eigen::MatrixXd& pred, const Eigen::MatrixXd& gt, const FidReference& ref, FidSpace space,
                     const FidOptions& o) {
  if (pred.cols() != kNumFeatures || gt.cols() != kNumFeatures)
    throw MakeError("FID: the feature sets have ", pred.cols(), " (predicted) and ", gt.cols(), " (true) columns, expected ",
                    kNumFeatures, " kinetic features (3 per SMPL joint)");
  FidResult r;
  r.pred_segments = static_cast<int>(pred.rows());
  r.gt_segments = static_cast<int>(gt.rows());
  const FidReferenceStats& s = ref.Stats(space);
  r.features = static_cast<int>(s.kept.size());
  r.fid = r.fid_raw = kNaN;
  const int fewest = std::min(r.pred_segments, r.gt_segments);
  if (fewest < o.min_segments) {
    std::ostringstream os;
    os << "FID n/a: " << fewest << " segments (predicted " << r.pred_segments << ", true " << r.gt_segments << "), at least "
       << o.min_segments << " are needed";
    r.note = os.str();
    return r;
  }
  if (!pred.allFinite() || !gt.allFinite()) {
    r.note = std::string("FID n/a: a ") + (pred.allFinite() ? "true" : "predicted") + " kinetic feature is not finite";
    return r;
  }
  // Gaussians fitted in reference units (where the shrinkage is estimated), and the same
  // Gaussians mapped back to raw units.
  const Eigen::VectorXd m = KeepEntries(s.mean, s.kept), sd = KeepEntries(s.std, s.kept);
  auto normalise = [&](const Eigen::MatrixXd& x) {
    return Eigen::MatrixXd((KeepColumns(x, s.kept).rowwise() - m.transpose()).array().rowwise() / sd.transpose().array());
  };
  const Gaussian p = Fit(normalise(pred)), g = Fit(normalise(gt));
  r.shrink_pred = p.lambda;
  r.shrink_gt = g.lambda;
  r.fid = FrechetDistance(p.mean, p.cov, g.mean, g.cov);
  const auto d = sd.asDiagonal();
  r.fid_raw = FrechetDistance(d * p.mean + m, d * p.cov * d, d * g.mean + m, d * g.cov * d);
  if (fewest < 2 * r.features) {
    std::ostringstream os;
    os.precision(2);
    os << std::fixed << "FID on " << fewest << " segments for " << r.features << " features (fewer than 2 x " << r.features
       << "): covariances shrunk toward their diagonal (intensity predicted " << r.shrink_pred << ", true " << r.shrink_gt << ")";
    r.note = os.str();
  }
  return r;
}

double FidToReference(const Eigen::MatrixXd& features, const FidReference& ref, FidSpace space, const FidOptions& o) {
  if (features.cols() != kNumFeatures)
    throw MakeError("FID: the feature set has ", features.cols(), " columns, expected ", kNumFeatures);
  if (features.rows() < o.min_segments || !features.allFinite()) return kNaN;
  const FidReferenceStats& s = ref.Stats(space);
  const Eigen::VectorXd m = KeepEntries(s.mean, s.kept), inv = KeepEntries(s.std, s.kept).cwiseInverse();
  const auto d = inv.asDiagonal();
  const Gaussian p = Fit((KeepColumns(features, s.kept).rowwise() - m.transpose()) * d);
  return FrechetDistance(p.mean, p.cov, Eigen::VectorXd::Zero(m.size()), d * KeepBlock(s.cov, s.kept) * d);
}

}  // namespace glamr::eval

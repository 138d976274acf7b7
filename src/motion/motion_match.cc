#include "src/motion/motion_match.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <numeric>
#include <thread>

#include "src/body/body_model.h"
#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/mask.h"
#include "src/core/rotation.h"
#include "src/motion/ego_trajectory.h"
#include "src/motion/mirror.h"
#include "src/motion/resample.h"

namespace glamr {
namespace {

constexpr int kJoints = 23;
using Feature = MotionMatchBuildOptions::Feature;

int RawDims(Feature f) { return f == Feature::kJoints ? 3 * kJoints : 9 * kJoints; }

// One row per frame. kRotations: rotation-matrix entries of every joint (the squared distance
// of two rows is the summed squared Frobenius distance of the joints' rotations); kJoints: the
// default body's joints 1..23 relative to the pelvis.
// `rest`: the default body's rest joints (kJoints).
Eigen::MatrixXf RawFeatures(const Eigen::MatrixXd& pose_body, Feature f, const JointMat& rest) {
  Eigen::MatrixXf x(pose_body.rows(), RawDims(f));
  for (Eigen::Index t = 0; t < pose_body.rows(); ++t) {
    if (f == Feature::kJoints) {
      JointMat pose = JointMat::Zero();
      for (int j = 1; j < kNumJoints; ++j) pose.row(j) = pose_body.block<1, 3>(t, 3 * (j - 1));
      const JointMat J = ForwardKinematics(rest, kSmplParents, pose, Eigen::Vector3d::Zero());
      for (int j = 1; j < kNumJoints; ++j)
        for (int k = 0; k < 3; ++k) x(t, 3 * (j - 1) + k) = static_cast<float>(J(j, k) - J(0, k));
      continue;
    }
    for (int j = 0; j < kJoints; ++j) {
      const Eigen::Matrix3d R = rot::AxisAngleToMatrix<double>(pose_body.block<1, 3>(t, 3 * j).transpose());
      for (int k = 0; k < 9; ++k) x(t, 9 * j + k) = static_cast<float>(R(k / 3, k % 3));
    }
  }
  return x;
}

void CheckMatchOptions(const MotionMatchOptions& o) {
  if (o.warps.empty()) throw Error("motion matching: no speed factor (warps) given");
  for (double w : o.warps)
    if (!(w > 0) || !std::isfinite(w)) throw MakeError("motion matching: speed factor ", w, " must be positive and finite");
  for (int k : o.context_offsets)
    if (k < 0) throw MakeError("motion matching: context offset ", k, " must be at least 0 (frames away from the gap)");
  if (o.min_separation < 1 || o.split_candidates < 1 || o.split_fade < 1 || !(o.split_weight >= 0) || o.pool < 0)
    throw MakeError("motion matching: min_separation ", o.min_separation, ", split_candidates ", o.split_candidates, ", split_fade ",
                    o.split_fade, " must be at least 1, split_weight ", o.split_weight, " and pool ", o.pool, " at least 0");
}

void CheckPose(const Eigen::MatrixXd& pose_body, const char* what) {
  if (pose_body.cols() != 3 * kJoints) throw MakeError(what, ": body pose has ", pose_body.cols(), " columns, not 69");
}

// The context offsets usable for the gap [a, b): those whose frames, and every frame between
// them and the gap, are visible and inside the sequence, before and after it, nearest first
// (offsets sorted and without repeats, so the first is the frame next to the gap when 0 is given).
void ContextOffsets(const std::vector<bool>& visible, int a, int b, const std::vector<int>& offsets, std::vector<int>* before,
                    std::vector<int>* after) {
  const int T = static_cast<int>(visible.size());
  std::vector<int> sorted = offsets;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  before->clear();
  after->clear();
  for (int k : sorted) {
    bool ok = a - 1 - k >= 0;
    for (int t = a - 1; ok && t >= a - 1 - k; --t) ok = visible[static_cast<size_t>(t)];
    if (ok) before->push_back(k);
    ok = b + k < T;
    for (int t = b; ok && t <= b + k; ++t) ok = visible[static_cast<size_t>(t)];
    if (ok) after->push_back(k);
  }
}

// The k medoids of the matches under the mean feature distance of their motion inside the gap
// (every 4th gap frame), by a greedy build and then swaps while the summed distance falls;
// ordered by how many matches each stands for (ties: the better match first). Deterministic.
std::vector<MotionMatch> Medoids(const MotionMatchDatabase& db, const std::vector<MotionMatch>& m, int L, int k, int part) {
  const int M = static_cast<int>(m.size());
  std::vector<int> frames;
  for (int t = 0; t < L; t += 4) frames.push_back(t);
  std::vector<Eigen::MatrixXf> content(static_cast<size_t>(M));
  for (int i = 0; i < M; ++i) {
    Eigen::MatrixXf c(static_cast<Eigen::Index>(frames.size()), db.feature_dims(part));
    for (size_t r = 0; r < frames.size(); ++r) {
      const int f = m[static_cast<size_t>(i)].start + static_cast<int>(std::lround(frames[r] * (m[static_cast<size_t>(i)].length - 1.0) / std::max(1, L - 1)));
      c.row(static_cast<Eigen::Index>(r)) = db.features(part).row(db.SequenceStart(m[static_cast<size_t>(i)].sequence) + f);
    }
    content[static_cast<size_t>(i)] = std::move(c);
  }
  Eigen::MatrixXd d(M, M);
  for (int i = 0; i < M; ++i)
    for (int j = i; j < M; ++j)
      d(i, j) = d(j, i) = i == j ? 0.0 : (content[static_cast<size_t>(i)] - content[static_cast<size_t>(j)]).rowwise().norm().mean();
  auto total = [&](const std::vector<int>& med) {
    double s = 0;
    for (int i = 0; i < M; ++i) {
      double b = std::numeric_limits<double>::infinity();
      for (int c : med) b = std::min(b, d(i, c));
      s += b;
    }
    return s;
  };
  std::vector<int> med;
  for (int n = 0; n < k; ++n) {  // build: add the point that lowers the total most
    int best = -1;
    double best_s = std::numeric_limits<double>::infinity();
    for (int c = 0; c < M; ++c) {
      if (std::find(med.begin(), med.end(), c) != med.end()) continue;
      med.push_back(c);
      const double s = total(med);
      med.pop_back();
      if (s < best_s - 1e-12) best_s = s, best = c;
    }
    med.push_back(best);
  }
  double cur = total(med);
  for (int it = 0; it < 20; ++it) {  // swap
    bool improved = false;
    for (int a = 0; a < k; ++a)
      for (int c = 0; c < M; ++c) {
        if (std::find(med.begin(), med.end(), c) != med.end()) continue;
        const int old = med[static_cast<size_t>(a)];
        med[static_cast<size_t>(a)] = c;
        const double s = total(med);
        if (s < cur - 1e-9) cur = s, improved = true;
        else med[static_cast<size_t>(a)] = old;
      }
    if (!improved) break;
  }
  std::vector<int> size(static_cast<size_t>(k), 0);
  for (int i = 0; i < M; ++i) {
    int b = 0;
    for (int c = 1; c < k; ++c) if (d(i, med[static_cast<size_t>(c)]) < d(i, med[static_cast<size_t>(b)])) b = c;
    ++size[static_cast<size_t>(b)];
  }
  std::vector<int> order(static_cast<size_t>(k));
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int x, int y) {
    return size[static_cast<size_t>(x)] != size[static_cast<size_t>(y)] ? size[static_cast<size_t>(x)] > size[static_cast<size_t>(y)]
                                                                      : med[static_cast<size_t>(x)] < med[static_cast<size_t>(y)];
  });
  std::vector<MotionMatch> out;
  for (int x : order) out.push_back(m[static_cast<size_t>(med[static_cast<size_t>(x)])]);
  return out;
}

// fn(i) for i in [0, n) on `threads` threads (i strided over them); fn must write only its own
// slots, so that the result does not depend on the thread count. An exception of any thread is
// rethrown here (the one of the lowest thread), after all have stopped.
template <class Fn> void ParallelFor(size_t n, int threads, const Fn& fn) {
  const size_t nt = static_cast<size_t>(std::clamp(threads, 1, static_cast<int>(std::max<size_t>(1, std::min<size_t>(n, 64)))));
  std::vector<std::exception_ptr> errors(nt);
  auto run = [&](size_t t) {
    try {
      for (size_t i = t; i < n; i += nt) fn(i);
    } catch (...) {
      errors[t] = std::current_exception();
    }
  };
  std::vector<std::thread> workers;
  for (size_t t = 1; t < nt; ++t) workers.emplace_back(run, t);
  run(0);
  for (std::thread& w : workers) w.join();
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace

MotionMatchDatabase MotionMatchDatabase::Build(const std::vector<MotionClip>& clips, const MotionMatchBuildOptions& options) {
  const int kRaw = RawDims(options.feature);
  if (options.feature_dims < 1 || options.feature_dims > kRaw)
    throw MakeError("motion matching: feature_dims ", options.feature_dims, " must be in [1, ", kRaw, "]");
  MotionMatchDatabase db;
  db.feature_ = options.feature;
  db.rest_ = RestJoints(DefaultBodyModel(), Eigen::VectorXd::Zero(0));
  // Per clip (and its mirror): raw features and steps, computed on `threads` threads into their
  // own slots, then laid out in clip order, so that the database does not depend on the threads.
  struct ClipWork {
    std::vector<Eigen::MatrixXf> raw;
    std::vector<Eigen::Matrix<float, Eigen::Dynamic, 3>> steps;
    bool traj = false;
  };
  for (const MotionClip& clip : clips)
    if (clip.pose_body.rows() > 0 && clip.pose_body.cols() != 3 * kJoints)
      throw MakeError("motion matching: clip ", clip.name, " has a ", clip.pose_body.rows(), " x ", clip.pose_body.cols(),
                      " body pose, not T x 69");
  std::vector<ClipWork> work(clips.size());
  auto do_clip = [&](size_t c) {
    const MotionClip& clip = clips[c];
    const Eigen::MatrixXd& p = clip.pose_body;
    if (p.rows() == 0) return;
    ClipWork& w = work[c];
    w.traj = clip.trans.rows() == p.rows() && clip.root_orient.rows() == p.rows() && clip.trans.cols() == 3 && clip.root_orient.cols() == 3;
    // The mirror: the whole clip when it has a trajectory (its body pose serves the features).
    const MotionClip mirrored = options.mirror && w.traj ? MirrorClip(clip) : MotionClip();
    for (int m = 0; m < (options.mirror ? 2 : 1); ++m) {
      w.raw.push_back(RawFeatures(m == 0 ? p : w.traj ? mirrored.pose_body : MirrorPoseBody(p), options.feature, db.rest_));
      Eigen::Matrix<float, Eigen::Dynamic, 3> st = Eigen::Matrix<float, Eigen::Dynamic, 3>::Zero(p.rows(), 3);
      if (w.traj) {
        const MotionClip& src = m ? mirrored : clip;
        const Eigen::MatrixXd ego = GlobalToEgo(src.trans, src.root_orient);
        for (Eigen::Index t = 1; t < ego.rows(); ++t) {
          st(t, 0) = static_cast<float>(ego(t, kEgoDxy));
          st(t, 1) = static_cast<float>(ego(t, kEgoDxy + 1));
          st(t, 2) = static_cast<float>(std::atan2(ego(t, kEgoDphi + 1), ego(t, kEgoDphi)));
        }
      }
      w.steps.push_back(std::move(st));
    }
  };
  ParallelFor(clips.size(), options.threads, do_clip);
  std::vector<Eigen::MatrixXf> raw;
  std::vector<Eigen::Matrix<float, Eigen::Dynamic, 3>> steps;
  for (size_t c = 0; c < clips.size(); ++c) {
    const Eigen::MatrixXd& p = clips[c].pose_body;
    if (p.rows() == 0) continue;
    db.poses_.push_back(p);
    db.has_trajectory_ = db.has_trajectory_ && work[c].traj;
    for (size_t m = 0; m < work[c].raw.size(); ++m) {
      db.seq_clip_.push_back(static_cast<int>(db.poses_.size()) - 1);
      db.seq_mirror_.push_back(static_cast<char>(m));
      db.seq_frames_.push_back(static_cast<int>(p.rows()));
      raw.push_back(std::move(work[c].raw[m]));
      steps.push_back(std::move(work[c].steps[m]));
    }
  }
  if (raw.empty()) throw Error("motion matching: no clip with frames to match against");
  // Principal components of each part's raw feature columns over every frame.
  std::vector<std::vector<int>> joint_sets = {{}};
  for (int j = 0; j < kJoints; ++j) joint_sets[0].push_back(j);
  if (options.body_parts) {
    // Body-pose joints (SMPL joint - 1) of the legs: hips 1, 2, knees 4, 5, ankles 7, 8, feet 10, 11.
    joint_sets.push_back({0, 1, 3, 4, 6, 7, 9, 10});
    joint_sets.push_back({});
    for (int j = 0; j < kJoints; ++j)
      if (std::find(joint_sets[1].begin(), joint_sets[1].end(), j) == joint_sets[1].end()) joint_sets[2].push_back(j);
  }
  const int per_joint = kRaw / kJoints;
  long n = 0;
  std::vector<long> first_row;  // of each sequence in the concatenated features
  for (const Eigen::MatrixXf& x : raw) first_row.push_back(n), n += x.rows();
  // Sums and covariances over blocks of sequences (each block in sequence order), added in block
  // order: the same numbers on any thread count.
  constexpr size_t kBlock = 32;
  const size_t blocks = (raw.size() + kBlock - 1) / kBlock;
  for (const std::vector<int>& joints : joint_sets) {
    Part part;
    part.joints = joints;
    for (int j : joints)
      for (int k = 0; k < per_joint; ++k) part.cols.push_back(per_joint * j + k);
    const int C = static_cast<int>(part.cols.size());
    std::vector<Eigen::VectorXd> block_sum(blocks, Eigen::VectorXd::Zero(C));
    std::vector<Eigen::MatrixXd> block_cov(blocks, Eigen::MatrixXd::Zero(C, C));
    ParallelFor(blocks, options.threads, [&](size_t k) {
      for (size_t i = k * kBlock; i < std::min(raw.size(), (k + 1) * kBlock); ++i) {
        const Eigen::MatrixXd xd = raw[i](Eigen::all, part.cols).cast<double>();
        block_sum[k] += xd.colwise().sum().transpose();
        block_cov[k].noalias() += xd.transpose() * xd;
      }
    });
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(C);
    Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(C, C);
    for (size_t k = 0; k < blocks; ++k) sum += block_sum[k], cov += block_cov[k];
    const Eigen::VectorXd mean = sum / static_cast<double>(n);
    cov = cov / static_cast<double>(n) - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
    const int D = std::min(options.feature_dims, C);
    part.mean = mean.cast<float>();
    part.basis = eig.eigenvectors().rightCols(D).rowwise().reverse().cast<float>();
    part.features.resize(n, D);
    ParallelFor(raw.size(), options.threads, [&](size_t i) {
      part.features.middleRows(first_row[i], raw[i].rows()) = (raw[i](Eigen::all, part.cols).rowwise() - part.mean.transpose()) * part.basis;
    });
    db.parts_.push_back(std::move(part));
  }
  long row = 0;
  db.steps_.resize(n, 3);
  for (size_t i = 0; i < raw.size(); ++i) {
    db.seq_start_.push_back(static_cast<int>(row));
    db.steps_.middleRows(row, raw[i].rows()) = steps[i];
    row += raw[i].rows();
  }
  return db;
}

Eigen::MatrixXf MotionMatchDatabase::Features(const Eigen::MatrixXd& pose_body, int part) const {
  CheckPose(pose_body, "motion matching");
  const Part& p = parts_.at(static_cast<size_t>(part));
  return (RawFeatures(pose_body, feature_, rest_)(Eigen::all, p.cols).rowwise() - p.mean.transpose()) * p.basis;
}

Eigen::Matrix<double, 1, 69> MotionMatchDatabase::Pose(int s, int f) const {
  const Eigen::MatrixXd& p = poses_[static_cast<size_t>(seq_clip_[static_cast<size_t>(s)])];
  const Eigen::MatrixXd row = p.row(f);
  return seq_mirror_[static_cast<size_t>(s)] ? MirrorPoseBody(row) : row;
}

std::vector<MotionMatch> FindMotionMatches(const MotionMatchDatabase& db, const Eigen::MatrixXd& pose_body,
                                           const std::vector<bool>& visible, int a, int b, const MotionMatchOptions& o) {
  CheckPose(pose_body, "FindMotionMatches");
  const int T = static_cast<int>(pose_body.rows());
  if (static_cast<int>(visible.size()) != T || a < 0 || b > T || a >= b)
    throw MakeError("FindMotionMatches: gap [", a, ", ", b, ") of ", T, " frames with ", visible.size(), " visibility flags");
  CheckMatchOptions(o);
  if (o.num_samples < 1) return {};
  // Context frames: visible ones of the runs next to the gap.
  std::vector<int> before, after;  // offsets used
  ContextOffsets(visible, a, b, o.context_offsets, &before, &after);
  if (before.empty() && after.empty()) return {};
  const int nb = static_cast<int>(before.size()), na = static_cast<int>(after.size());
  Eigen::MatrixXd ctx(nb + na, pose_body.cols());
  for (int i = 0; i < nb; ++i) ctx.row(i) = pose_body.row(a - 1 - before[static_cast<size_t>(i)]);
  for (int i = 0; i < na; ++i) ctx.row(nb + i) = pose_body.row(b + after[static_cast<size_t>(i)]);
  if (o.part < 0 || o.part >= db.num_parts())
    throw MakeError("FindMotionMatches: part ", o.part, " of a database with ", db.num_parts());
  const Eigen::MatrixXf q = db.Features(ctx, o.part);
  const Eigen::MatrixXf& F = db.features(o.part);
  const Eigen::RowVectorXf q_norm = q.rowwise().squaredNorm().transpose();
  const float inv_terms = 1.0f / static_cast<float>(nb + na);
  const int L = b - a;

  auto by_cost = [](const MotionMatch& x, const MotionMatch& y) {
    return x.cost != y.cost ? x.cost < y.cost : x.sequence != y.sequence ? x.sequence < y.sequence : x.start != y.start ? x.start < y.start : x.length < y.length;
  };
  // The `keep` cheapest stretches of sequences [s0, s1) (every one when keep is 0).
  auto scan_range = [&](size_t keep, int s0, int s1) {
    std::vector<MotionMatch> heap;  // a max-heap by cost while bounded
    if (s0 >= s1) return heap;
    // Squared feature distance of the range's library frames to every context frame.
    const int r0 = db.SequenceStart(s0), r1 = db.SequenceStart(s1 - 1) + db.SequenceFrames(s1 - 1);
    const auto Fr = F.middleRows(r0, r1 - r0);
    Eigen::MatrixXf d = (-2.0f * (Fr * q.transpose())).eval();
    d.colwise() += Fr.rowwise().squaredNorm();
    d.rowwise() += q_norm;
    for (double w : o.warps) {
      const int Lw = std::max(1, static_cast<int>(std::lround(L * w)));
      std::vector<int> ob(before.size()), oa(after.size());
      for (size_t i = 0; i < before.size(); ++i) ob[i] = static_cast<int>(std::lround(before[i] * w));
      for (size_t i = 0; i < after.size(); ++i) oa[i] = static_cast<int>(std::lround(after[i] * w));
      const int need_b = nb ? 1 + *std::max_element(ob.begin(), ob.end()) : 0;
      const int need_a = na ? 1 + *std::max_element(oa.begin(), oa.end()) : 0;
      for (int s = s0; s < s1; ++s) {
        const int n = db.SequenceFrames(s), base = db.SequenceStart(s) - r0;
        for (int f = need_b; f + Lw + need_a <= n; ++f) {
          float c = 0;
          for (int i = 0; i < nb; ++i) c += d(base + f - 1 - ob[static_cast<size_t>(i)], i);
          for (int i = 0; i < na; ++i) c += d(base + f + Lw + oa[static_cast<size_t>(i)], nb + i);
          const MotionMatch m{s, f, Lw, static_cast<double>(std::max(0.0f, c * inv_terms))};
          if (keep == 0 || heap.size() < keep) {
            heap.push_back(m);
            if (keep) std::push_heap(heap.begin(), heap.end(), by_cost);
          } else if (by_cost(m, heap.front())) {
            std::pop_heap(heap.begin(), heap.end(), by_cost);
            heap.back() = m;
            std::push_heap(heap.begin(), heap.end(), by_cost);
          }
        }
      }
    }
    return heap;
  };
  // The `keep` cheapest stretches of the library, cheapest first: o.threads threads each scan a
  // share of the sequences; the union of their `keep` cheapest holds the overall `keep` cheapest,
  // so the answer does not depend on the thread count.
  auto scan = [&](size_t keep) {
    const int S = db.num_sequences(), P = std::clamp(o.threads, 1, std::max(1, S));
    std::vector<int> cut = {0};
    for (int t = 1; t < P; ++t) {  // equal shares of frames
      const long target = static_cast<long>(db.num_frames()) * t / P;
      int s = cut.back();
      while (s < S && db.SequenceStart(s) < target) ++s;
      cut.push_back(s);
    }
    cut.push_back(S);
    std::vector<std::vector<MotionMatch>> part(static_cast<size_t>(P));
    std::vector<std::thread> workers;
    for (int t = 1; t < P; ++t)
      workers.emplace_back([&, t] { part[static_cast<size_t>(t)] = scan_range(keep, cut[static_cast<size_t>(t)], cut[static_cast<size_t>(t) + 1]); });
    part[0] = scan_range(keep, cut[0], cut[1]);
    for (std::thread& w : workers) w.join();
    std::vector<MotionMatch> all;
    for (const std::vector<MotionMatch>& h : part) all.insert(all.end(), h.begin(), h.end());
    std::sort(all.begin(), all.end(), by_cost);
    if (keep && all.size() > keep) all.resize(keep);
    return all;
  };
  // Greedy best-first, keeping matches of one sequence min_separation frames apart; when the
  // cheapest candidates are too close together for that, all of them.
  const int want = o.pool > o.num_samples ? o.pool : o.num_samples;
  const size_t bound = static_cast<size_t>(std::max(200, 200 * want));
  std::vector<MotionMatch> out;
  // relative_context: the cheapest stretches re-ranked on the context's motion relative to the
  // frame next to the gap, plus relative_context times the distance at that frame.
  auto rerank = [&](std::vector<MotionMatch>& pool) {
    if (o.relative_context <= 0) return;
    for (MotionMatch& m : pool) {
      const double w = static_cast<double>(m.length) / L;
      const int base = db.SequenceStart(m.sequence);
      double c = 0;
      for (int side = 0; side < 2; ++side) {
        const int n = side == 0 ? nb : na;
        if (n == 0) continue;
        const std::vector<int>& offs = side == 0 ? before : after;
        auto lib_row = [&](int i) {
          const int o_i = static_cast<int>(std::lround(offs[static_cast<size_t>(i)] * w));
          return F.row(base + (side == 0 ? m.start - 1 - o_i : m.start + m.length + o_i));
        };
        const int q0 = side == 0 ? 0 : nb;
        // ContextOffsets puts the nearest offset first: the frame next to the gap when 0.
        const Eigen::RowVectorXf x0 = lib_row(0), y0 = q.row(q0);
        c += o.relative_context * (x0 - y0).squaredNorm();
        for (int i = 1; i < n; ++i) c += ((lib_row(i) - x0) - (q.row(q0 + i) - y0)).squaredNorm();
      }
      m.cost = c * inv_terms;
    }
    std::sort(pool.begin(), pool.end(), by_cost);
  };
  for (size_t keep : {bound, size_t{0}}) {
    std::vector<MotionMatch> pool = scan(keep);
    rerank(pool);
    out.clear();
    for (const MotionMatch& m : pool) {
      bool far = true;
      for (const MotionMatch& k : out) far = far && (k.sequence != m.sequence || std::abs(k.start - m.start) >= o.min_separation);
      if (far) out.push_back(m);
      if (static_cast<int>(out.size()) == want) break;
    }
    if (static_cast<int>(out.size()) == want || pool.size() < bound) break;
  }
  if (static_cast<int>(out.size()) <= o.num_samples) return out;
  return Medoids(db, out, L, o.num_samples, o.part);
}

namespace {

// Library pose of sequence s at fractional frame tau (clamped), per-joint slerp.
Eigen::Matrix<double, 1, 69> PoseAt(const MotionMatchDatabase& db, int s, double tau) {
  const int n = db.SequenceFrames(s);
  tau = std::clamp(tau, 0.0, n - 1.0);
  const int f0 = static_cast<int>(std::floor(tau)), f1 = std::min(n - 1, f0 + 1);
  const double u = tau - f0;
  const Eigen::Matrix<double, 1, 69> p0 = db.Pose(s, f0);
  if (u < 1e-9 || f1 == f0) return p0;
  const Eigen::Matrix<double, 1, 69> p1 = db.Pose(s, f1);
  Eigen::Matrix<double, 1, 69> r;
  for (int j = 0; j < kJoints; ++j)
    r.segment<3>(3 * j) = rot::QuatToAxisAngle<double>(rot::Slerp<double>(rot::AxisAngleToQuat<double>(p0.segment<3>(3 * j).transpose()),
                                                                        rot::AxisAngleToQuat<double>(p1.segment<3>(3 * j).transpose()), u))
                              .transpose();
  return r;
}

// Library time of sequence frame t for a match laid over the gap [a, b): frame a - 1 sits on
// k.start - 1, frame b on k.start + k.length.
double LibraryTime(const MotionMatch& k, int a, int b, int t) {
  return k.start - 1 + (t - (a - 1)) * static_cast<double>(k.length + 1) / (b - a + 1);
}

// A sample's fill of one gap: one match, or (two-part) `first` up to the switch frame and
// `second` after it, cross-faded over `fade` frames centred there.
struct GapFill {
  MotionMatch first, second;
  bool two_part = false;
  int switch_frame = 0;
  double cost = 0;
};

// The num_samples best fills of the gap [a, b): the single matches, and for a gap of at least
// o.split_min_gap frames with visible frames on both sides, pairs of a continuation of the
// frames before it (matched on them alone) and a lead-in to the frames after it, switching in
// the middle half of the gap where the two are closest. A pair costs the context terms of
// both parts and split_weight times the squared feature distance at the switch, over the
// number of terms; a single match its context terms alone, counted the same way.
std::vector<GapFill> GapFills(const MotionMatchDatabase& db, const Eigen::MatrixXd& pose_body, const std::vector<bool>& visible,
                              int a, int b, const MotionMatchOptions& o) {
  const int T = static_cast<int>(pose_body.rows()), L = b - a;
  std::vector<GapFill> fills;
  std::vector<int> before, after;
  ContextOffsets(visible, a, b, o.context_offsets, &before, &after);
  const int terms_b = static_cast<int>(before.size()), terms_a = static_cast<int>(after.size());
  const double w = o.split_weight, denom = terms_b + terms_a + w;
  for (const MotionMatch& m : FindMotionMatches(db, pose_body, visible, a, b, o)) {
    GapFill f;
    f.first = m;
    f.cost = m.cost * (terms_b + terms_a) / denom;
    fills.push_back(f);
  }
  if (o.split_min_gap <= 0 || L < o.split_min_gap || terms_b == 0 || terms_a == 0) return fills;
  MotionMatchOptions side = o;
  side.num_samples = std::max(1, o.split_candidates);
  side.pool = 0;
  std::vector<bool> only_before = visible, only_after = visible;
  for (int t = b; t < T; ++t) only_before[static_cast<size_t>(t)] = false;
  for (int t = 0; t < a; ++t) only_after[static_cast<size_t>(t)] = false;
  const std::vector<MotionMatch> fwd = FindMotionMatches(db, pose_body, only_before, a, b, side);
  const std::vector<MotionMatch> bwd = FindMotionMatches(db, pose_body, only_after, a, b, side);
  const Eigen::MatrixXf& F = db.features(o.part);
  auto feature = [&](const MotionMatch& k, int t) {
    const int f = std::clamp(static_cast<int>(std::lround(LibraryTime(k, a, b, t))), 0, db.SequenceFrames(k.sequence) - 1);
    return F.row(db.SequenceStart(k.sequence) + f);
  };
  for (const MotionMatch& x : fwd)
    for (const MotionMatch& y : bwd) {
      GapFill f;
      f.first = x, f.second = y, f.two_part = true;
      double best = std::numeric_limits<double>::infinity();
      for (int t = a + L / 4; t < b - L / 4; ++t) {
        const double d = (feature(x, t) - feature(y, t)).squaredNorm();
        if (d < best) best = d, f.switch_frame = t;
      }
      f.cost = (x.cost * terms_b + y.cost * terms_a + w * best) / denom;
      fills.push_back(f);
    }
  std::stable_sort(fills.begin(), fills.end(), [](const GapFill& p, const GapFill& q) { return p.cost < q.cost; });
  // Best first, no part used twice (a continuation with five lead-ins would be one motion for
  // half the gap); when that leaves too few, the cheapest of the rest.
  auto same = [](const MotionMatch& x, const MotionMatch& y) { return x.sequence == y.sequence && x.start == y.start && x.length == y.length; };
  std::vector<GapFill> out;
  std::vector<char> taken(fills.size(), 0);
  for (size_t i = 0; i < fills.size() && static_cast<int>(out.size()) < o.num_samples; ++i) {
    bool fresh = true;
    for (const GapFill& g : out)
      fresh = fresh && !same(g.first, fills[i].first) && !(g.two_part && fills[i].two_part && same(g.second, fills[i].second));
    if (fresh) out.push_back(fills[i]), taken[i] = 1;
  }
  for (size_t i = 0; i < fills.size() && static_cast<int>(out.size()) < o.num_samples; ++i)
    if (!taken[i]) out.push_back(fills[i]);
  return out;
}

}  // namespace

std::vector<Eigen::MatrixXd> MotionMatchInfill(const MotionMatchDatabase& db, const Eigen::MatrixXd& pose_body,
                                               const std::vector<bool>& visible, const MotionMatchOptions& o) {
  CheckPose(pose_body, "MotionMatchInfill");
  CheckMatchOptions(o);
  const int T = static_cast<int>(pose_body.rows());
  if (static_cast<int>(visible.size()) != T)
    throw MakeError("MotionMatchInfill: ", visible.size(), " visibility flags for ", T, " frames");
  const int N = std::max(0, o.num_samples);
  std::vector<Eigen::MatrixXd> out(static_cast<size_t>(N), pose_body);
  if (N == 0 || std::none_of(visible.begin(), visible.end(), [](bool v) { return v; })) {
    for (Eigen::MatrixXd& s : out) s = SlerpInfill(pose_body, visible);
    return out;
  }
  if (o.body_parts && db.num_parts() < 3)
    throw Error("MotionMatchInfill: body_parts needs a database built with body_parts");
  const std::vector<int> parts = o.body_parts ? std::vector<int>{1, 2} : std::vector<int>{0};
  const Eigen::MatrixXd slerp = SlerpInfill(pose_body, visible);
  for (const auto& [a, b] : FalseRuns(visible)) {
    std::vector<std::vector<GapFill>> fills;
    for (int part : parts) {
      MotionMatchOptions po = o;
      po.part = part;
      fills.push_back(GapFills(db, pose_body, visible, a, b, po));
    }
    std::vector<bool> one(static_cast<size_t>(T), true);
    for (int t = a; t < b; ++t) one[static_cast<size_t>(t)] = false;
    const int L = b - a;
    const double half = 0.5 * std::max(1, o.split_fade);
    for (int i = 0; i < N; ++i) {
      Eigen::MatrixXd& s = out[static_cast<size_t>(i)];
      Eigen::MatrixXd net = pose_body;
      net.middleRows(a, L) = slerp.middleRows(a, L);
      bool any = false;
      for (size_t pi = 0; pi < parts.size(); ++pi) {
        const std::vector<GapFill>& m = fills[pi];
        if (m.empty()) continue;  // slerp for this part
        any = true;
        const GapFill& k = m[static_cast<size_t>(i) % m.size()];
        const std::vector<int>& joints = db.PartJoints(parts[pi]);
        for (int t = std::max(0, a - 1); t <= std::min(T - 1, b); ++t) {
          const double u = k.two_part ? std::clamp((t - (k.switch_frame - half)) / (2 * half), 0.0, 1.0) : 0.0;
          // The first part's pose up to the switch, the second's after it, both in the fade.
          const Eigen::Matrix<double, 1, 69> p = u < 1.0 ? PoseAt(db, k.first.sequence, LibraryTime(k.first, a, b, t)) : Eigen::Matrix<double, 1, 69>::Zero();
          const Eigen::Matrix<double, 1, 69> q = u > 0.0 ? PoseAt(db, k.second.sequence, LibraryTime(k.second, a, b, t)) : p;
          for (int j : joints) {
            if (u == 0.0 || u == 1.0) {
              net.block<1, 3>(t, 3 * j) = (u == 0.0 ? p : q).segment<3>(3 * j);
              continue;
            }
            net.block<1, 3>(t, 3 * j) = rot::QuatToAxisAngle<double>(rot::Slerp<double>(rot::AxisAngleToQuat<double>(p.segment<3>(3 * j).transpose()),
                                                                                      rot::AxisAngleToQuat<double>(q.segment<3>(3 * j).transpose()), u))
                                           .transpose();
          }
        }
      }
      if (!any) {
        s.middleRows(a, L) = slerp.middleRows(a, L);
        continue;
      }
      // A part left to slerp keeps the kept frames beside the gap, so its correction is zero.
      const Eigen::MatrixXd fixed = CorrectGapBoundaries(net, pose_body, one);
      s.middleRows(a, L) = fixed.middleRows(a, L);
    }
  }
  return out;
}

Eigen::MatrixXd MotionMatchTrajectory(const MotionMatchDatabase& db, const Eigen::MatrixXd& pose_body,
                                      const MotionMatchTrajectoryOptions& o) {
  CheckPose(pose_body, "MotionMatchTrajectory");
  CheckMatchOptions(o.match);
  if (!db.has_trajectory())
    throw Error("MotionMatchTrajectory: the motion-matching database was built from clips without root trajectories");
  if (o.window < 2 || o.match.num_samples < 1)
    throw MakeError("MotionMatchTrajectory: window ", o.window, " must be at least 2 and num_samples ", o.match.num_samples, " at least 1");
  const int T = static_cast<int>(pose_body.rows());
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(T, 3);
  Eigen::VectorXd weight = Eigen::VectorXd::Zero(T);
  if (T < 2) return sum;
  const int W = std::min(o.window, std::max(1, T / 2)), stride = std::max(1, W / 2);  // short sequences: context on a side
  std::vector<int> starts;
  for (int a = 0; a + W < T; a += stride) starts.push_back(a);
  starts.push_back(T - W);
  for (int a : starts) {
    const int b = a + W;
    // The window as a gap: its poses are not read, the frames around it are the context.
    std::vector<bool> visible(static_cast<size_t>(T), true);
    for (int t = a; t < b; ++t) visible[static_cast<size_t>(t)] = false;
    const std::vector<MotionMatch> m = FindMotionMatches(db, pose_body, visible, a, b, o.match);
    if (m.empty()) continue;
    // Steps into frames a..b (b: the first context frame after the window, when inside).
    const int last = std::min(b, T - 1);
    for (int t = std::max(1, a); t <= last; ++t) {
      // Triangular weight over the window and its closing step, never zero.
      const double u = (t - a + 0.5) / (last - a + 1.0);
      const double wt = 1.0 - std::abs(2.0 * u - 1.0) + 1e-3;
      Eigen::Vector3d step = Eigen::Vector3d::Zero();
      double length = 0;  // mean step length of the matches
      for (const MotionMatch& k : m) {
        const int n = db.SequenceFrames(k.sequence);
        const double t0 = std::clamp(LibraryTime(k, a, b, t - 1), 0.0, n - 1.0), t1 = std::clamp(LibraryTime(k, a, b, t), 0.0, n - 1.0);
        // Library steps between times t0 and t1: the step into the frame after the midpoint,
        // scaled by the library time covered.
        const int f = std::clamp(static_cast<int>(std::ceil(0.5 * (t0 + t1))), 1, n - 1);
        const Eigen::Vector3d d = (t1 - t0) * db.Step(k.sequence, f).cast<double>();
        step += d;
        length += d.head<2>().norm();
      }
      step /= static_cast<double>(m.size());
      length /= static_cast<double>(m.size());
      // The mean step's direction at the matches' mean length: matches that step in somewhat
      // different directions would otherwise average to a slower walk than any of them.
      const double n = step.head<2>().norm();
      if (n > 1e-9) step.head<2>() *= length / n;
      sum.row(t) += wt * step.transpose();
      weight(t) += wt;
    }
  }
  for (int t = 1; t < T; ++t)
    if (weight(t) > 0) sum.row(t) /= weight(t);
  return sum;
}

}  // namespace glamr

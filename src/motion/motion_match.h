// Motion matching for occluded stretches: a gap of a body-pose sequence is filled with a stretch
// of real motion from a motion library whose poses just before and just after it match the
// visible frames on each side of the gap (allowing the library motion to run 0.8-1.25 times as
// fast), then rotated per joint so that it meets those frames exactly (CorrectGapBoundaries).
// The N best matches (from different places of the library) give N samples: real motion that
// keeps its pace and whose samples differ, where a network averaging over possible futures
// slows down. Used by Stage II (nn::InfillOptions::match) and `glamr eval infiller`; docs/infiller.md.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "src/body/body_model.h"
#include "src/motion/clip.h"

namespace glamr {

struct MotionMatchBuildOptions {
  bool mirror = true;       // also the left-right mirror of every clip (MirrorPoseBody)
  // The per-frame pose feature: kJoints, the pelvis-centred positions of the default body's
  // other 23 joints (metres, root rotation zero), what PA-MPJPE scores; kRotations, the 23
  // joints' rotation matrices.
  enum class Feature { kJoints, kRotations };
  Feature feature = Feature::kJoints;
  int feature_dims = 32;    // principal components kept of it
  // Also features of the legs (hips, knees, ankles, feet) and of the rest of the body (spine,
  // neck, head, arms) on their own, for MotionMatchOptions::body_parts (three times the
  // feature memory: about 55 MB a feature set for 428,000 frames).
  bool body_parts = false;
  // Threads for the build (per clip: forward kinematics, mirrors, steps; the covariance, summed
  // over fixed blocks of clips; the projection); the database does not depend on it.
  int threads = 2;
};

// The library side: per frame a short feature of the body pose (MotionMatchBuildOptions::Feature,
// projected on its principal components over the library), and the clips' body
// poses to copy stretches from. Immutable once built; shared by threads.
class MotionMatchDatabase {
 public:
  // Throws when no clip has frames or a clip's pose_body is not T x 69.
  static MotionMatchDatabase Build(const std::vector<MotionClip>& clips, const MotionMatchBuildOptions& options = {});

  int num_frames() const { return static_cast<int>(parts_[0].features.rows()); }
  int num_sequences() const { return static_cast<int>(seq_start_.size()); }
  // Part 0 is the whole body; with body_parts, 1 the legs and 2 the rest.
  int num_parts() const { return static_cast<int>(parts_.size()); }
  int feature_dims(int part = 0) const { return static_cast<int>(parts_[static_cast<size_t>(part)].features.cols()); }
  // The body-pose joints (0..22: SMPL joints 1..23) of a part.
  const std::vector<int>& PartJoints(int part) const { return parts_[static_cast<size_t>(part)].joints; }

  // Features of T x 69 body poses (rows), in the database's space of one part.
  Eigen::MatrixXf Features(const Eigen::MatrixXd& pose_body, int part = 0) const;
  // Body pose of sequence s (a clip, or its mirror) at frame f.
  Eigen::Matrix<double, 1, 69> Pose(int s, int f) const;
  int SequenceStart(int s) const { return seq_start_[static_cast<size_t>(s)]; }
  int SequenceFrames(int s) const { return seq_frames_[static_cast<size_t>(s)]; }
  const Eigen::MatrixXf& features(int part = 0) const { return parts_[static_cast<size_t>(part)].features; }
  // Whether every clip came with its root trajectory (trans and root_orient, one row a pose):
  // MotionMatchTrajectory needs it.
  bool has_trajectory() const { return has_trajectory_; }
  // The root's step into frame f of sequence s (f >= 1; frame 0: zero), as GlobalToEgo writes
  // it: (dx, dy) in the heading frame of frame f - 1 (metres) and the heading change dphi
  // (radians). Mirrors step mirrored (MirrorClip).
  Eigen::Vector3f Step(int s, int f) const { return steps_.row(seq_start_[static_cast<size_t>(s)] + f).transpose(); }

 private:
  std::vector<Eigen::MatrixXd> poses_;  // per clip, T x 69 (the mirrors are computed on demand)
  std::vector<int> seq_clip_, seq_start_, seq_frames_;
  std::vector<char> seq_mirror_;
  Eigen::Matrix<float, Eigen::Dynamic, 3> steps_;  // per frame of every sequence: dx, dy, dphi
  bool has_trajectory_ = true;
  MotionMatchBuildOptions::Feature feature_ = MotionMatchBuildOptions::Feature::kJoints;
  JointMat rest_ = JointMat::Zero();  // the default body's rest joints (the kJoints feature)
  struct Part {
    std::vector<int> joints;  // body-pose joints
    std::vector<int> cols;    // their raw feature columns
    Eigen::VectorXf mean;
    Eigen::MatrixXf basis;     // raw columns x D
    Eigen::MatrixXf features;  // frames x D (all sequences, concatenated)
  };
  std::vector<Part> parts_;
};

struct MotionMatchOptions {
  int num_samples = 5;
  // Speed factors of the library motion: a gap of L frames is matched with library stretches of
  // round(L * w) frames, resampled to L.
  std::vector<double> warps = {0.8, 0.9, 1.0, 1.12, 1.25};
  // Context frames matched on each side, as offsets from the frame next to the gap (only those
  // that are visible and inside the sequence are used; order and repeats do not matter).
  std::vector<int> context_offsets = {0, 2, 5, 9};
  // Two matches of the same sequence must start at least this many frames apart.
  int min_separation = 30;
  // 0: the num_samples best matches. More: the num_samples medoids (k-medoids on the motion
  // inside the gap) of the best `pool` matches, so that the samples stand for the different
  // motions that fit the gap rather than the best-fitting one num_samples times.
  int pool = 0;
  // Gaps of at least split_min_gap frames (0: never) with visible frames on both sides may also
  // be filled in two parts: one of the split_candidates best continuations of the frames
  // before the gap (matched on them alone), switching, where the two are closest in the middle
  // half of the gap, to one of the split_candidates best lead-ins to the frames after it, with a
  // cross-fade of split_fade frames; the switch costs split_weight context terms' worth of
  // squared feature distance. Single and two-part fills compete on cost.
  int split_min_gap = 30;
  int split_candidates = 20;
  double split_weight = 2.0;
  int split_fade = 10;
  // MotionMatchInfill: match the legs and the rest of the body each on their own features and
  // fill each from its own matches (a database built with body_parts), so that a walk can
  // carry arms from another clip. FindMotionMatches compares the features of `part`.
  bool body_parts = false;
  int part = 0;
  // Threads scanning the library (the result does not depend on it).
  int threads = 2;
  // More than 0: the 200 x num_samples stretches cheapest by pose are re-ranked on the
  // context's motion relative to the frame next to the gap on each side (the first of
  // context_offsets, which should be 0), plus this weight times the pose distance at that frame:
  // the boundary correction removes a constant offset, so a stretch that moves like the context
  // can serve though it is posed a little differently. 0: the poses alone.
  double relative_context = 1.0;
};

// One match of one gap: library sequence, first library frame of the stretch, its length.
struct MotionMatch {
  int sequence = -1, start = 0, length = 0;
  double cost = 0;
};

// The best `num_samples` matches of the gap [a, b) of pose_body (T x 69) under `visible`, best
// first (with a pool: the medoids, ordered by their cluster's weight); fewer when the library
// holds fewer places (none when no stretch fits, or the gap has no visible context).
std::vector<MotionMatch> FindMotionMatches(const MotionMatchDatabase& db, const Eigen::MatrixXd& pose_body,
                                           const std::vector<bool>& visible, int a, int b, const MotionMatchOptions& options);

// Fills every gap of pose_body (rows where visible is false; their content is not read) with
// its matches, rotated to meet the visible frames (CorrectGapBoundaries): sample i takes each
// gap's i-th match (the best ones again, in turn, when a gap has fewer; slerp where none fits).
// Deterministic. Throws on mismatched sizes.
std::vector<Eigen::MatrixXd> MotionMatchInfill(const MotionMatchDatabase& db, const Eigen::MatrixXd& pose_body,
                                               const std::vector<bool>& visible, const MotionMatchOptions& options);

// Motion matching as a trajectory predictor (Stage III's role, from the body motion alone): the
// pose sequence is cut into windows of `window` frames, half overlapping; each window is
// matched as if it were a gap (FindMotionMatches: the poses around it, the library stretch
// allowed to run at match.warps times its pace), and the root steps of the `match.num_samples`
// best library stretches, resampled to the window, are averaged (their mean direction at their
// mean length, so that stretches stepping in somewhat different directions do not average to a
// slower walk), windows blending with triangular weights; a sequence shorter than two windows
// is matched in windows of half its length, so that every window has context. Real motion
// whose poses evolve as the sequence's did travels as far as the library performer did: a walk
// walks, a turn turns, standing stands.
struct MotionMatchTrajectoryOptions {
  int window = 30;  // frames, at least 2
  MotionMatchOptions match;  // num_samples: stretches averaged per window; two-part fills unused
};

// Per frame of pose_body (T x 69): the root's step (dx, dy, in the heading frame of the frame
// before, metres) and heading change dphi (radians), T x 3 with row 0 zero. Throws when the
// database holds no trajectories, or on a bad size or option.
Eigen::MatrixXd MotionMatchTrajectory(const MotionMatchDatabase& db, const Eigen::MatrixXd& pose_body,
                                      const MotionMatchTrajectoryOptions& options);

}  // namespace glamr

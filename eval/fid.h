// The FID protocol on kinetic features (docs/metrics.md): a fixed real-motion reference that
// normalises the features (its mean and standard deviation per feature, computed once over
// 30-frame windows of a motion library's train split and committed as
// models/fid_reference.npz), the Frechet distance of the predicted against the true feature
// sets in those units and in raw units, features that are zero by construction dropped, and
// the covariance of a small set shrunk toward its diagonal (or no value at all when a set is
// too small to say anything).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "src/body/body_model.h"
#include "src/motion/clip.h"

namespace glamr::eval {

// Where the joints of a motion are taken before the kinetic features.
//  kWorld: the world joints, z-up, root orientation included (`glamr eval`, `glamr bench`).
//  kBody:  the joints of the body pose alone (root orientation zero), in the body's canonical
//          y-up frame (`glamr eval infiller`, which only infills the body pose).
// Both are made root-relative by KineticFeatures.
enum class FidSpace { kWorld, kBody };
const char* FidSpaceName(FidSpace space);  // "world" / "body"

// The kinetic features (3 per SMPL joint, 72) of frames [begin, end) of a clip in a space.
Eigen::VectorXd ClipKineticFeatures(const BodyPoser& poser, const MotionClip& clip, int begin, int end, FidSpace space);

// The features FID uses in a space: all but those zero by construction. World: the pelvis's
// three (root-relative). Body: also those of its children (hips, spine1), whose offsets from
// the pelvis are fixed when the root orientation is zero: 60 of 72.
std::vector<int> FidKeptFeatures(FidSpace space);

// Mean, population standard deviation and sample covariance of the reference's 72 raw
// features in one space, and the features kept (FidKeptFeatures).
struct FidReferenceStats {
  Eigen::VectorXd mean, std;
  Eigen::MatrixXd cov;
  std::vector<int> kept;
};

struct FidReference {
  std::string path;        // the file it was read from ("" when computed in memory)
  int window = 30;         // frames per reference window
  int stride = 30;         // first frames of consecutive windows of a clip
  double fps = 30;
  int num_clips = 0;       // clips with at least one window
  int num_windows = 0;
  int64_t num_frames = 0;  // frames of the clips used
  FidReferenceStats world, body;
  std::string provenance;  // JSON text: source, split, command, counts per licence

  const FidReferenceStats& Stats(FidSpace space) const { return space == FidSpace::kWorld ? world : body; }
};

struct FidReferenceOptions {
  int window = 30, stride = 30;
};

// The reference statistics, in both spaces, of the kinetic features of every window
// [s, s + window), s = 0, stride, ... with s + window <= T, of every clip (all at one frame
// rate). Throws when no clip has a window, the clips' frame rates differ, or a kept feature
// does not vary over the reference.
FidReference ComputeFidReference(const std::vector<MotionClip>& clips, const FidReferenceOptions& options,
                                 const BodyModel& body);
// The per-window features the statistics were computed from (rows = windows), in one space.
Eigen::MatrixXd FidReferenceWindows(const std::vector<MotionClip>& clips, const FidReferenceOptions& options,
                                    const BodyModel& body, FidSpace space);

// npz members: window, stride, fps, num_clips, num_windows, num_frames (scalars),
// {world,body}_{mean,std} (72,), {world,body}_cov (72, 72) float64, {world,body}_kept (K,)
// int64, provenance (0-d unicode, JSON). Written atomically.
void WriteFidReference(const FidReference& reference, const std::string& path);
// Throws glamr::Error naming the file and member on a missing member, a wrong shape, a
// non-finite value, or a kept feature with zero reference spread.
FidReference LoadFidReference(const std::string& path);

struct FidOptions {
  // Fewer segments than this in either set: no value (n/a), with the reason in the note.
  int min_segments = 10;
};

// One FID between a predicted and a true feature set (rows = segments, 72 columns).
struct FidResult {
  double fid = 0;      // reference-normalised units; NaN when n/a
  double fid_raw = 0;  // the same distance on the raw features (m^2/s^2, m/s^2); NaN when n/a
  int pred_segments = 0, gt_segments = 0, features = 0;
  // Shrinkage intensity of each set's covariance (0: the plain sample covariance).
  double shrink_pred = 0, shrink_gt = 0;
  std::string note;  // one line: why the value is n/a, or how small sets were handled; "" otherwise
};

// FID of pred against gt: both restricted to the space's kept features, standardised with the
// reference's mean and std of `space`, a Gaussian fitted to each (mean, covariance: the sample
// covariance with n - 1, or ShrunkCovariance when the set has fewer than twice as many segments
// as features), then FrechetDistance. fid_raw is the distance of the same two Gaussians mapped
// back to raw units. n/a (NaN,
// with the reason in note) when either set has fewer than options.min_segments rows or a value
// is not finite. Throws when a set does not have 72 columns.
FidResult ComputeFid(const Eigen::MatrixXd& pred, const Eigen::MatrixXd& gt, const FidReference& reference, FidSpace space,
                     const FidOptions& options = {});

// The FID of a feature set against the reference's own Gaussian (reference-normalised units),
// for the reference command's self-check. NaN below options.min_segments rows.
double FidToReference(const Eigen::MatrixXd& features, const FidReference& reference, FidSpace space,
                      const FidOptions& options = {});

// Sample covariance (n - 1) of the rows of x with its off-diagonal entries multiplied by
// 1 - lambda: Schafer and Strimmer's (2005) shrinkage toward the diagonal ("target D"), with
// lambda = sum_{i != j} Var(s_ij) / sum_{i != j} s_ij^2 estimated from the data, clipped to
// [0, 1]. The variances (and so the trace) are kept. It depends on the units of the columns:
// ComputeFid calls it on features in reference units, so a column that barely varies adds
// nothing to either sum. Needs at least 2 rows.
Eigen::MatrixXd ShrunkCovariance(const Eigen::MatrixXd& x, double* lambda = nullptr);

}  // namespace glamr::eval

// The benchmark's error metrics: the GLAMR protocol (G-MPJPE / G-PVE in 10 s windows, PA-MPJPE
// visible / invisible / all with best-of-N samples, Accel, MPJPE) and the world-grounded
// protocol of later methods (W-MPJPE100, WA-MPJPE100, RTE, jitter, foot sliding).
//
// Data layout: a PointSeq holds one (P x 3) matrix per frame, rows = joints (SMPL order, root
// = row 0) or mesh vertices, in metres in the z-up world. A (T*P x 3) layout converts with
// PointSeqFromStacked. Every function checks that prediction and ground truth have the same
// number of frames and points and throws glamr::Error naming the metric and the field
// otherwise. Errors come out in millimetres unless the field's unit says otherwise (RTE in %,
// jitter in 10 m/s^3). A mean over an empty set is NaN.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "eval/kinetic.h"
#include "eval/procrustes.h"
#include "src/core/rotation.h"
#include "src/motion/clip.h"

namespace glamr::eval {

using PointSeq = std::vector<Eigen::MatrixX3d>;

// Splits a (T*P x 3) matrix (frame-major: rows t*P .. t*P+P-1 are frame t) into a PointSeq.
PointSeq PointSeqFromStacked(const Eigen::MatrixXd& stacked, int points_per_frame);

// Per-frame errors and their mean. per_frame[k] belongs to frame frames[k] (most metrics give
// every frame; Accel and jitter give the frames where their finite differences are centred).
struct FrameErrors {
  std::vector<double> per_frame;
  std::vector<int> frames;
  double mean = 0.0;  // the metric's value: the mean of per_frame unless the function says otherwise; NaN when empty
};

// ---------------------------------------------------------------------------------------------
// GLAMR protocol

// Root pose per frame, what the heading-frame re-expression of G-MPJPE needs.
struct RootTrack {
  Eigen::MatrixXd trans;  // T x 3, world root (pelvis) position, metres
  Eigen::MatrixXd quat;   // T x 4, world root orientation (w, x, y, z) INCLUDING the base orientation
};
// The root track of a clip (trans and root_orient axis-angle converted to quaternions).
RootTrack RootTrackFromClip(const MotionClip& clip);
// The same from T x 3 axis-angle rows.
RootTrack RootTrackFromAxisAngle(const Eigen::MatrixXd& trans, const Eigen::MatrixXd& root_orient_aa);

// GLAMR's base orientation b = (0.5, 0.5, 0.5, 0.5) mapping the y-up canonical body to z-up.
Quat BaseOrientation();
// Heading (radians, twist about world z) of a world root orientation that includes the base
// orientation: HeadingAngle(q * conj(b)); 0 when the body faces +x.
double RootHeading(const Quat& root_orient_world);

struct GlobalErrorOptions {
  double fps = 30.0;
  double window_s = 10.0;  // window length; frames per window = max(1, round(window_s * fps))
};

// G-MPJPE (joints) or G-PVE (vertices), mm. The sequence is cut into windows; within a window
// starting at frame s, prediction and truth are each re-expressed in their own heading frame
// of frame s: p' = Rz(-phi_s) (p - (x_s, y_s, 0)), with (x_s, y_s) the root xy and phi_s the
// RootHeading at s. Mean point distance, per frame; the mean is over all frames. No
// Procrustes, no scale.
FrameErrors GlobalPointError(const PointSeq& pred, const PointSeq& gt, const RootTrack& pred_root,
                             const RootTrack& gt_root, const GlobalErrorOptions& options = {});
// Aliases naming the field's metrics: joints in, or mesh vertices in.
inline FrameErrors GMpjpe(const PointSeq& pred_joints, const PointSeq& gt_joints, const RootTrack& pred_root,
                          const RootTrack& gt_root, const GlobalErrorOptions& options = {}) {
  return GlobalPointError(pred_joints, gt_joints, pred_root, gt_root, options);
}
inline FrameErrors GPve(const PointSeq& pred_verts, const PointSeq& gt_verts, const RootTrack& pred_root,
                        const RootTrack& gt_root, const GlobalErrorOptions& options = {}) {
  return GlobalPointError(pred_verts, gt_verts, pred_root, gt_root, options);
}
// The window start frames GlobalPointError uses for a sequence of num_frames.
std::vector<int> WindowStarts(int num_frames, const GlobalErrorOptions& options = {});
// Points of one frame re-expressed in the heading frame of (root position, root orientation).
Eigen::MatrixX3d ToHeadingFrame(const Eigen::MatrixX3d& points, const Vec3& root_pos, const Quat& root_orient_world);

// PA-MPJPE of one frame, mm: both sets centred on joint `root_joint`, similarity Procrustes
// (rotation, translation, scale) of prediction onto truth, mean joint distance.
double PaMpjpeFrame(const Eigen::MatrixX3d& pred, const Eigen::MatrixX3d& gt, int root_joint = 0);

enum class BestOfMode {
  kPerSequence,  // the one sample with the lowest mean over the invisible frames (default)
  kPerFrame,     // the lowest sample error at each invisible frame separately
};

struct PaMpjpeOptions {
  int root_joint = 0;
  BestOfMode best_of = BestOfMode::kPerSequence;
};

struct PaMpjpeResult {
  std::vector<double> per_frame;  // mm, every frame (invisible frames: the best sample's error)
  double visible = 0.0;           // mean over visible frames (NaN when none)
  double invisible = 0.0;         // mean over invisible frames (NaN when none)
  double all = 0.0;               // mean over all frames
  int num_visible = 0;
  int num_invisible = 0;
  int best_sample = -1;  // kPerSequence with samples: the chosen sample's index; -1 otherwise
  std::vector<double> sample_invisible;  // with samples: each one's mean over the invisible frames
};

// PA-MPJPE aggregated over visible, invisible and all frames. visible[t] marks frames the
// person was seen in. Visible frames are scored on pred. Invisible frames are scored on pred
// when invisible_samples is empty, else on the best of the N samples (each a PointSeq like
// pred; pred itself does not compete). Throws when visible or a sample has the wrong length.
PaMpjpeResult PaMpjpe(const PointSeq& pred, const PointSeq& gt, const std::vector<bool>& visible,
                      const std::vector<PointSeq>& invisible_samples = {}, const PaMpjpeOptions& options = {});

// MPJPE, mm: mean joint distance per frame after subtracting joint `root_joint` from each set
// (root_joint < 0: no centring, plain world distance).
FrameErrors Mpjpe(const PointSeq& pred, const PointSeq& gt, int root_joint = 0);

// Accel error, mm/frame^2: at frames t = 1..T-2, the mean over joints of
// ||(x[t+1] - 2x[t] + x[t-1])_pred - (same)_gt|| on joints centred on `root_joint`.
// Fewer than 3 frames gives an empty result (mean NaN).
FrameErrors AccelError(const PointSeq& pred, const PointSeq& gt, int root_joint = 0);

// ---------------------------------------------------------------------------------------------
// World-grounded protocol (WHAM / TRAM / GVHMR)

struct WorldSegmentOptions {
  int segment_frames = 100;
};
// Segments [begin, end) of the W/WA-MPJPE protocol: consecutive chunks of segment_frames, a
// last chunk of 1 or 2 frames merged into the previous one.
std::vector<std::pair<int, int>> WorldSegments(int num_frames, const WorldSegmentOptions& options = {});

// W-MPJPE100, mm: per segment, a similarity with scale fitted (Umeyama) on the joints of the
// segment's first two frames (one frame when the sequence has one) maps prediction onto
// truth, applied to the whole segment; mean world joint distance per frame.
FrameErrors WMpjpe(const PointSeq& pred, const PointSeq& gt, const WorldSegmentOptions& options = {});
// WA-MPJPE100, mm: the same with the similarity fitted on all joints of the whole segment.
FrameErrors WaMpjpe(const PointSeq& pred, const PointSeq& gt, const WorldSegmentOptions& options = {});

// RTE, % : rigid Umeyama (no scale) of the whole predicted root trajectory (T x 3) onto the
// true one; mean per-frame root distance divided by the length of the true root path, x 100.
// NaN when the true root does not move.
double Rte(const Eigen::MatrixXd& pred_root, const Eigen::MatrixXd& gt_root);

// Jitter, 10 m/s^3: at frames t = 1..T-3 (the third difference x[t+2]-3x[t+1]+3x[t]-x[t-1]),
// the mean over joints of its norm times fps^3, divided by 10. Computed on one motion (the
// prediction, or the truth for reference). Fewer than 4 frames: empty (mean NaN).
FrameErrors Jitter(const PointSeq& joints, double fps = 30.0);

struct FootSlidingOptions {
  std::vector<int> foot_points = {7, 8, 10, 11};  // SMPL L/R ankle, L/R foot; vertex ids work too
  double contact_threshold_m = 0.01;              // true displacement per frame below this = contact
};
// Foot sliding, mm: for t = 0..T-2 and each foot point whose true displacement
// ||gt[t+1] - gt[t]|| is under the threshold, the predicted displacement ||pred[t+1] - pred[t]||;
// mean over those (point, frame) contacts. per_frame[k] is the mean over frame frames[k]'s
// contacts (frames without contacts are left out). NaN when there are no contacts.
FrameErrors FootSliding(const PointSeq& pred, const PointSeq& gt, const FootSlidingOptions& options = {});

}  // namespace glamr::eval

// Resampling motion to another frame rate (the pipeline runs at 30 fps): slerp for rotations,
// linear interpolation for translations. Output frame k sits at time k / fps_out; frames run
// while that time stays within the input's span ((T - 1) / fps_in), so the last input frame
// is never extrapolated past.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "src/motion/clip.h"

namespace glamr {

// Number of output frames for `frames_in` input frames (0 in gives 0, 1 in gives 1).
int ResampledFrameCount(int frames_in, double fps_in, double fps_out);

// Rows are frames; every column is interpolated linearly in time.
Eigen::MatrixXd ResampleLinear(const Eigen::MatrixXd& rows, double fps_in, double fps_out);
// Rows are frames of axis-angle triplets (cols a multiple of 3); each triplet is slerped.
Eigen::MatrixXd ResampleAxisAngle(const Eigen::MatrixXd& aa_rows, double fps_in, double fps_out);
// Rows are frames of quaternions (w, x, y, z) (cols a multiple of 4); each is slerped along the
// shorter arc and comes out normalised.
Eigen::MatrixXd ResampleQuaternions(const Eigen::MatrixXd& quat_rows, double fps_in, double fps_out);

// The whole clip at fps_out (the same clip when the rates agree to 1e-9).
MotionClip ResampleClip(const MotionClip& clip, double fps_out = 30.0);

// Infilling of the rows where `visible` is false, for T x 3k rows of axis-angle triples (body
// pose, root orientation): SlerpInfill slerps each triple between the nearest visible frames
// on each side (holding at the ends); LastPoseInfill holds the last visible row (the next one
// before the first visible frame). With no visible frame at all the rows are zero. Throws
// when visible has the wrong length.
Eigen::MatrixXd SlerpInfill(const Eigen::MatrixXd& aa_rows, const std::vector<bool>& visible);
Eigen::MatrixXd LastPoseInfill(const Eigen::MatrixXd& rows, const std::vector<bool>& visible);

// For every run of invisible frames, the per-joint correction D = R_kept * R_net^T at the visible
// frame on each side (net: an infiller's output there) is slerped across the run and applied
// to the infilled rows: R(t) = D(t) R_net(t). A run with a visible frame on one side only gets
// that side's correction; one with none is left as it is. T x 3k axis-angle in and out; rows of
// `net` at visible frames that are not next to a run are not read. Throws on mismatched sizes.
Eigen::MatrixXd CorrectGapBoundaries(const Eigen::MatrixXd& net, const Eigen::MatrixXd& kept, const std::vector<bool>& visible);

}  // namespace glamr

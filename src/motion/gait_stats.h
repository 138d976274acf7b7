// How a motion moves over the ground: foot sliding, turn rate, steps. The same numbers for a
// clip, a library and a benchmark's ground truth, so that procedural and real motion can be
// compared (`glamr motion stats`, docs/motion-import.md). World z-up, metres, seconds.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "src/body/body_model.h"
#include "src/motion/clip.h"

namespace glamr {

struct GaitStats {
  int frames = 0;
  double duration_s = 0;
  // Median over frames of the horizontal speed of the lower ankle (the one with the smaller z
  // at frame t, differenced between t and t + 1). A planted stance foot gives about 0; a
  // skating foot gives the walking speed or more.
  double lower_ankle_speed_median_mps = 0;
  double root_speed_mean_mps = 0;  // mean horizontal pelvis speed
  // The facing direction (perpendicular to the hip and shoulder lines, averaged) smoothed by
  // a centred moving average of one second (a gait cycle, so the pelvis and shoulder
  // counter-rotation of every stride cancels; the window shrinks symmetrically at the ends),
  // then differenced: mean and 99th percentile of its absolute rate, and the total absolute
  // heading change.
  double turn_rate_mean_deg_s = 0, turn_rate_p99_deg_s = 0, heading_change_deg = 0;
  // Footfalls: runs of at least 0.1 s in which an ankle is within 4 cm of its clip's ground
  // height and moves slower than 0.3 m/s. Steps are consecutive footfalls of opposite feet;
  // their length is the horizontal distance between the two footprints.
  int steps = 0;
  double step_length_median_m = 0;
};

// From world joint positions per frame (SMPL order) at `fps`. Fewer than two frames give zeros.
GaitStats MeasureGait(const std::vector<JointMat>& joints_world, double fps);
// A clip posed by forward kinematics of `body` (with the clip's betas).
GaitStats MeasureGait(const MotionClip& clip, const BodyModel& body);

// Per-frame world joints of a clip (forward kinematics of the shaped rest skeleton).
std::vector<JointMat> ClipJointsWorld(const MotionClip& clip, const BodyModel& body);

}  // namespace glamr

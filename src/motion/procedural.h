// Procedural human motion for the default body when no motion capture is at hand: walking and
// jogging with planted feet, turns, starts, stops and pauses. Deterministic by seed (the same
// options give the same bytes), 30 fps by default, z-up world.
//
// How it is made: a path planner drives the pelvis (speed and turn rate with human limits on
// acceleration and turn rate; seeded segments of straight walking, gentle curves, turns,
// pauses and turns on the spot; optionally steering to stay inside a circular area). A gait
// clock, whose cadence follows the speed, lifts and sets down the feet; each footprint is
// placed where the pelvis will be at mid-stance, beside the path, so the inner step of a turn
// is shorter, and a foot never moves while it is on the ground (it only rolls about its heel
// after touching down and about its ball before lifting off). Leg inverse kinematics puts the
// ankles exactly on those targets; the pelvis height follows what the stance legs allow. The
// body leans into turns, the pelvis and torso counter-rotate and the arms swing against the
// legs. A clock that is stopped leaves both feet flat side by side.
#pragma once

#include <cstdint>
#include <string>

#include "src/motion/clip.h"

namespace glamr {

struct ProceduralMotionOptions {
  uint64_t seed = 0;
  double duration_s = 10.0;
  double fps = 30.0;
  std::string gait = "walk";          // "walk", "jog" or "mixed" (switches per path segment)
  double speed_scale = 1.0;           // scales the preferred speed (cadence and step follow)
  double max_turn_rate_deg_s = 90;    // peak turn rate of the path (turns, curves, turns on the spot)
  double straight_probability = 0.4;  // chance that a moving segment is straight (else a curve or a turn)
  double pause_probability = 0.1;     // chance that a segment is a pause (standing still)
  double start_standing_probability = 0.2;  // chance that the clip starts standing (then starts walking)
  double start_x_m = 0, start_y_m = 0;
  double start_heading_rad = 0;       // 0 faces +x
  // > 0: the pelvis stays inside the circle of this radius around (area_x_m, area_y_m): near
  // the edge the walker turns back toward the inside or stops, pauses and turns on the spot.
  // The start must lie inside the circle.
  double area_radius_m = 0;
  double area_x_m = 0, area_y_m = 0;
  std::string name;                   // clip name; default "procedural/<gait>-<seed>"
};

// One clip on the default body (betas zero): trans is the world pelvis position, root_orient
// includes the base orientation, licence "CC0", source "procedural", skeleton "smpl". The
// lowest foot point is on z = 0 in every frame with a foot on the ground.
// Throws on a non-positive duration or frame rate, an unknown gait, a non-positive speed scale
// or turn rate, or a start outside the area.
MotionClip ProceduralMotion(const ProceduralMotionOptions& options);

}  // namespace glamr

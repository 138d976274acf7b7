// Procedural human motion for the default body when no motion capture is at hand: walking and
// jogging along a path with turns, arm swing and counter-rotation of the torso. Deterministic by
// seed (the same options give the same bytes), 30 fps by default, z-up world, the lowest foot
// point on z = 0 in every frame except the flight phase of the jog.
#pragma once

#include <cstdint>
#include <string>

#include "src/motion/clip.h"

namespace glamr {

struct ProceduralMotionOptions {
  uint64_t seed = 0;
  double duration_s = 10.0;
  double fps = 30.0;
  std::string gait = "walk";        // "walk", "jog" or "mixed" (switches per path segment)
  double speed_scale = 1.0;         // scales stride length (cadence stays)
  double max_turn_rate_deg_s = 60;  // turns are drawn in [20, max] deg/s, either way
  double straight_probability = 0.4;  // chance that a path segment is straight
  double start_x_m = 0, start_y_m = 0;
  double start_heading_rad = 0;     // 0 faces +x
  std::string name;                 // clip name; default "procedural/<gait>-<seed>"
};

// One clip on the default body (betas zero): trans is the world pelvis position, root_orient
// includes the base orientation, licence "CC0", source "procedural", skeleton "smpl".
// Throws on a non-positive duration or frame rate, or an unknown gait.
MotionClip ProceduralMotion(const ProceduralMotionOptions& options);

}  // namespace glamr

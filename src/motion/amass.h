// AMASS .npz motions (poses, trans, betas, mocap_framerate): SMPL-H (52 joints, 156 numbers a
// frame) or SMPL-X (165) poses; the first 22 joints are SMPL's, SMPL's two hand joints (22, 23)
// get the identity. AMASS is already z-up; the clip is resampled to `fps` and, since the subject's
// SMPL-H shape is not our body, put on the ground with the default body's feet.
#pragma once

#include <string>

#include "src/motion/clip.h"

namespace glamr {

// Throws naming the file and field when a field is missing or of the wrong shape.
MotionClip ReadAmassNpz(const std::string& path, double fps = 30.0);

}  // namespace glamr

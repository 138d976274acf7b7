// Motion clips as AMASS-like .npz files, readable with numpy alone:
//   poses (T, 72) float64: root orientation gamma then body pose theta, axis-angle
//   trans (T, 3) float64, betas (B,) float64, mocap_framerate () float64,
//   name, source, licence, skeleton: 0-d unicode strings.
#pragma once

#include <string>

#include "src/motion/clip.h"

namespace glamr {

MotionClip ReadClipNpz(const std::string& path);
void WriteClipNpz(const MotionClip& clip, const std::string& path);

}  // namespace glamr

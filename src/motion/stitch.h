// Joins short clips into one longer clip: each part continues where the previous one ends,
// turned by a given angle, and the two are cross-faded over a transition chosen where their
// leg poses agree best (a motion-graph transition). Used to make the ten-second real clips of
// the embedded default (scenes/motion/README.md) from the short takes of the test split.
#pragma once

#include <string>
#include <vector>

#include "src/motion/clip.h"

namespace glamr {

struct StitchOptions {
  double blend_s = 0.8;            // cross-fade length
  double search_s = 1.0;           // how far into each next part the transition may start
  std::vector<double> turns_deg;   // per joint (parts - 1 values, or empty = 0): heading change, + = left
  std::string name, source, licence, skeleton;  // of the result (empty: the first part's)
};

// The parts must share the frame rate and have more frames than the cross-fade. The result
// starts with part 0 as it is; positions and headings of later parts follow the previous
// part's end (pelvis height kept from the parts). Throws naming the part that is too short or
// a frame-rate mismatch.
MotionClip StitchClips(const std::vector<MotionClip>& parts, const StitchOptions& options);

}  // namespace glamr

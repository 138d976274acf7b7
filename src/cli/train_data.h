// Training data shared by `glamr train infiller` and `glamr train trajpred`: the train and val
// splits of a motion library, or N procedural clips (for smoke tests), and a description of
// them (clips and minutes per licence and skeleton) for the weights' metadata.
#pragma once

#include <string>
#include <vector>

#include "src/motion/clip.h"

namespace glamr::cli {

struct TrainingData {
  std::vector<MotionClip> train, val;
  // "WHERE: N training clips, M min; [licence skeleton: clips, min] ..."
  std::string description;
};

// Exactly one of motions (a library folder) and procedural (> 0) must be given; `who` names
// the command in errors. Procedural data: N training clips and max(1, N / 10) validation
// clips of 20 s, mixed gaits, seeds 0, 1, ...
TrainingData LoadTrainingData(const std::string& motions, int procedural, const std::string& who);

}  // namespace glamr::cli

// Acclaim ASF skeletons and AMC motions: units (length scale, degrees or radians), per-bone
// `axis` (with its rotation order) and `dof` order, the root's `order`; plain or gzipped.
//
// Every bone becomes a joint at the bone's start whose rotation is C M C^-1 (C from `axis`,
// M the dof rotations applied in the listed order); leaf bones get an End Site "<bone>_end".
#pragma once

#include <string>

#include "src/motion/source_motion.h"

namespace glamr {

struct AsfOptions {
  double fps = 120.0;  // AMC files do not store their rate (CMU and HDM05 record at 120)
};

// Reads an ASF skeleton and one AMC motion. Throws naming file and line on a missing or
// malformed ASF, an unknown bone in the AMC, a bone with the wrong number of values, a
// non-numeric value, a truncated last frame or frame numbers out of sequence.
SourceMotion ReadAsfAmc(const std::string& asf_path, const std::string& amc_path, const AsfOptions& options = {});

}  // namespace glamr

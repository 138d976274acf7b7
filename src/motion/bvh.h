// BVH reader: any hierarchy, any channel order, 3 or 6 channels per joint (position channels
// set the local translation, rotation channels compose in the listed order, degrees), End Sites,
// plain or gzipped (by magic bytes).
#pragma once

#include <string>

#include "src/motion/source_motion.h"

namespace glamr {

// Throws naming the file and line on malformed input: a truncated file, a frame with the wrong
// number of values, a non-numeric value, an unknown channel, a bad channel count.
SourceMotion ReadBvh(const std::string& path);
// The same from text already in memory; `where` names it in errors.
SourceMotion ParseBvh(const std::string& text, const std::string& where);

}  // namespace glamr

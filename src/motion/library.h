// A motion library: a folder of clip .npz files (see clip_io.h) and index.json describing them,
// with a deterministic train/val/test split by source file.
#pragma once

#include <string>
#include <vector>

#include "src/motion/clip.h"

namespace glamr {

struct LibraryEntry {
  std::string file;      // clip file, relative to the library folder
  std::string name, source, licence, skeleton;
  std::string split;     // "train", "val" or "test"
  int frames = 0;
  double fps = 30.0;
};

// Reads DIR/index.json; throws naming the file and field when it is malformed.
std::vector<LibraryEntry> ReadLibraryIndex(const std::string& dir);
// Every clip of one split ("train", "val", "test" or "all"), in index order.
std::vector<MotionClip> LoadLibrarySplit(const std::string& dir, const std::string& split);

}  // namespace glamr

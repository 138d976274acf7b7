// A motion library: a folder of clip .npz files (see clip_io.h) and index.json describing them,
// with a deterministic train/val/test split by source file.
#pragma once

#include <cstdint>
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
// The splits a split selector names: "train", "val", "test", a '+'-joined list of them
// ("train+val") or "all" (every split). Throws on anything else (an empty name, a repeat).
std::vector<std::string> LibrarySplitSet(const std::string& selector);
// Whether two selectors share a split.
bool LibrarySplitsOverlap(const std::string& a, const std::string& b);
// The capture files a clip's `source` names, each as a key that two spellings of one file
// share: "mocap/cmu/bvh/06/06_02.bvh.gz" and "cmu/bvh/06/06_02.bvh" both give
// "cmu/bvh/06/06_02". A stitched clip's source lists its parts joined by " + "; words after a
// part's path (a note such as "(test split)") are dropped.
std::vector<std::string> LibrarySourceKeys(const std::string& source);
// Every clip of the splits a selector names (LibrarySplitSet), in index order.
std::vector<MotionClip> LoadLibrarySplit(const std::string& dir, const std::string& split);

// The writer side (used by `glamr motion import`).
struct LibrarySplitOptions {
  uint64_t seed = 0;
  double val_fraction = 0.1;
  double test_fraction = 0.1;
};
// The split of a source file: a hash of (seed, source path) picks train/val/test, so that every
// clip of one file lands in the same split and the same seed always gives the same answer.
std::string SplitForSource(const std::string& source, const LibrarySplitOptions& options);
// The clip file name used in a library for a clip name ("cmu/bvh/07/07_01" ->
// "cmu/bvh/07/07_01.npz"); characters outside [A-Za-z0-9._/-] become '_'.
std::string LibraryClipFile(const std::string& clip_name);
// Writes DIR/index.json (atomically) listing `entries` in the given order, with the seed.
void WriteLibraryIndex(const std::string& dir, const std::vector<LibraryEntry>& entries, uint64_t seed);
// Writes one clip into DIR (at LibraryClipFile(clip.name)) and returns its index entry.
LibraryEntry WriteLibraryClip(const std::string& dir, const MotionClip& clip, const LibrarySplitOptions& options);

}  // namespace glamr

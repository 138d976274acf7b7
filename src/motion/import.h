// `glamr motion import`: finds mocap files, reads them (BVH, ASF/AMC, AMASS npz), retargets them
// onto the SMPL tree and writes a motion library (one .npz per clip, index.json, quality.tsv).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "src/motion/library.h"
#include "src/motion/retarget.h"

namespace glamr {

struct MotionSourceFile {
  std::string path;   // as found on disk
  std::string rel;    // relative to the source root, prefixed by the root's folder name
  std::string kind;   // "bvh", "amc" or "amass"
  std::string asf;    // the ASF skeleton of an AMC file
};

// Every importable file under the given files/folders, sorted by relative path; AMC files are
// paired with the ASF in their folder whose name is the longest prefix of theirs (or the only
// ASF there). Throws when a path does not exist.
std::vector<MotionSourceFile> FindMotionFiles(const std::vector<std::string>& sources);

// Source group of a relative path for statistics ("cmu/bvh", "cmu/asf-amc", "cmu/daz", "hdm05",
// "bandai", else the first folder) and its licence tag ("CMU", "CC-BY-SA-3.0", "CC-BY-NC-4.0",
// "unknown").
std::string SourceGroup(const std::string& rel);
std::string SourceLicence(const std::string& rel);

// Reads and retargets one file; `user_mapping` (may be null) replaces automatic detection.
RetargetResult ImportMotionFile(const MotionSourceFile& f, const SkeletonMapping* user_mapping, double fps = 30.0);

struct ImportOptions {
  std::vector<std::string> sources;
  std::string out_dir;
  std::string mapping_yaml;  // optional user mapping for unknown skeletons
  std::string licence;       // optional licence tag for files the rules do not know
  LibrarySplitOptions split;
  double fps = 30.0;
  bool verbose = false;      // one line per clip on stdout
  // When out_dir already holds a library (index.json): kRefuse throws (naming --merge and
  // --force), kMerge keeps its clips and adds or replaces the imported ones (same split seed
  // required), kReplace deletes the clips its index lists and writes a new library.
  enum class Existing { kRefuse, kMerge, kReplace };
  Existing existing = Existing::kRefuse;
};

struct ImportedClip {
  std::string name, group, licence, skeleton, source, split, error;
  int frames = 0, source_frames = 0;
  RetargetQuality quality;
  std::string flag;  // RetargetFlag: "" when the clip passes the quality thresholds
};

struct ImportSummary {
  std::vector<ImportedClip> clips;  // failed ones have a non-empty error
  double seconds = 0;
  int64_t source_frames = 0;  // frames read from the files (before resampling)
  int failures() const;
  int flagged() const;  // imported clips with a quality flag (they are kept in the library)
};

// Imports everything; clips that fail are reported (never silently skipped) and the library
// holds the rest. Writes DIR/index.json and DIR/quality.tsv.
ImportSummary ImportMotionLibrary(const ImportOptions& options);

// Prints per-source tables (clips, minutes, frames, worst-bone p95 and inexact-bone mean angles,
// foot median, flagged clips) and every flagged clip with its reasons to stdout.
void PrintImportSummary(const ImportSummary& s);

}  // namespace glamr

// COCO-format keypoint annotations of a benchmark (docs/dataset-format.md "COCO export"): one
// image per frame, one annotation per person and frame with at least one keypoint in the image,
// the 17 COCO keypoints taken from the body's joints and five face vertices, visibility flags
// from the benchmark's per-joint visibility, and boxes from the posed mesh.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "src/body/body_model.h"

namespace glamr::synth {

// COCO's keypoint names in COCO's order.
extern const std::array<const char*, 17> kCocoKeypointNames;
// The SMPL joint each COCO keypoint comes from (body keypoints) or whose visibility it takes
// (the five face keypoints, which come from vertices: kCocoFaceFromVertex).
extern const std::array<int, 17> kCocoFromSmplJoint;
constexpr int kCocoFaceKeypoints = 5;  // nose, left_eye, right_eye, left_ear, right_ear

// The vertices used as nose, left eye, right eye, left ear and right ear, chosen on the rest
// template among the vertices skinned mostly to the head joint (the rule is in
// docs/dataset-format.md). Throws glamr::Error when the model has no head vertices.
std::array<int, kCocoFaceKeypoints> CocoFaceVertices(const BodyModel& model);

struct CocoExportStats {
  int sequences = 0, images = 0, annotations = 0;
  int labelled_keypoints = 0, visible_keypoints = 0;  // flags 1 or 2, and 2
  bool frames_missing = false;  // some sequence has no frames/ folder (video only)
};

// Writes the COCO keypoint JSON of `bench_dir` (a benchmark folder with complete seq_*
// sub-folders, or one sequence folder) to `out_path` atomically. Image paths are relative to
// `bench_dir`. Throws glamr::Error naming the file and field of any missing or inconsistent
// array.
CocoExportStats WriteCocoKeypoints(const std::string& bench_dir, const std::string& out_path);

}  // namespace glamr::synth

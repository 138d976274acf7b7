// Animated glTF 2.0 of people and cameras (`glamr export gltf`, docs/rendering.md "glTF
// export"): each person a skinned mesh with the 24 SMPL joints as its skin, a rotation channel
// per joint and a translation channel for the root, one keyframe per frame; each camera path an
// animated perspective camera node plus a line strip of its centres. The scene has one root
// node that turns the project's z-up world into glTF's y-up.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "render/result_view.h"
#include "src/body/body_model.h"

namespace glamr::render {

struct GltfPerson {
  std::string name;                  // node prefix, e.g. "result_person0"
  const BodyModel* model = nullptr;  // nullptr: DefaultBodyModel()
  BodyMotion motion;
  Eigen::Vector4d color_rgba{0.8, 0.5, 0.3, 1.0};
};

struct GltfCameraPath {
  std::string name;                     // e.g. "result_camera"
  std::vector<Mat34> cam_from_world;    // one per frame (OpenCV axes)
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  // for the field of view and aspect ratio
  int width = 0, height = 0;
  Eigen::Vector3d color_rgb{0.8, 0.2, 0.75};  // the path's line colour
};

struct GltfAnimation {
  double fps = 30;
  std::vector<GltfPerson> people;
  std::vector<GltfCameraPath> cameras;
};

// The shape a person's glTF mesh is built with: the mean of its betas rows (a glTF mesh has one
// rest shape), zero-padded or cut to the model's number of shape directions.
Eigen::VectorXd GltfRestBetas(const BodyModel& model, const BodyMotion& motion);

struct GltfExportStats {
  int people = 0, cameras = 0, frames = 0, joints = 0, vertices = 0;
  int vertices_over_4_influences = 0;  // kept their 4 largest weights, renormalised
  bool pose_blend_dropped = false;     // the model has pose blend shapes, which glTF skinning lacks
};

// Writes `animation` to `path` (.glb binary or .gltf with an embedded buffer, by extension)
// atomically. Every person and camera must have the same number of frames (>= 1). Throws
// glamr::Error naming the person or camera whose sizes are wrong.
GltfExportStats WriteAnimatedGltf(const GltfAnimation& animation, const std::string& path);

}  // namespace glamr::render

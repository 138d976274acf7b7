// The benchmark spec: what `glamr synth SPEC.yaml` builds. Every field is documented in
// docs/benchmark-spec.md; an unknown or ill-typed field is an error naming file, line and field.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace glamr::synth {

struct PersonSpec {
  // "procedural", "mocap" (a clip of a motion library) or "clip" (one clip .npz file); "auto"
  // in a spec file means mocap from the given library (the field or glamr synth --mocap), or
  // from the embedded default library DefaultMotionLibrary() when none is given.
  std::string motion = "procedural";
  std::string gait = "walk";          // procedural: walk, jog or mixed
  double speed_scale = 1.0;           // procedural
  double max_turn_rate_deg_s = 90.0;  // procedural: peak turn rate
  // procedural: > 0 keeps the walker inside a circle of this radius around `start` by steering
  // (turning back toward the inside near the edge, or stopping, pausing and turning on the
  // spot); 0 = unbounded. The walk starts at `start` plus its jitter either way.
  double area_radius_m = 0;
  std::string library;                // mocap: library folder (glamr motion import output)
  std::string split = "test";         // mocap: which split to draw from
  std::string clip;                   // mocap: clip name (empty = drawn by seed); clip: file path
  int clip_start_frame = -1;          // mocap/clip: first frame (-1 = drawn by seed)
  Eigen::Vector2d start_xy{0, 0};     // world xy of the pelvis at frame 0
  double heading_deg = 0;             // facing direction at frame 0 (0 = +x)
  double start_jitter_m = 0;          // per-sequence random offset of start_xy
  double heading_jitter_deg = 0;      // per-sequence random offset of heading
  std::vector<double> betas;          // shape (zero-padded to 10)
  std::string body = "default";       // "default" or an SMPL-layout .npz
};

struct CameraSpec {
  std::string type = "static";  // static, orbit, handheld, pan
  int width = 1000, height = 1000;
  double focal_px = 1000;       // used when fov_deg is 0
  double fov_deg = 0;           // vertical field of view; overrides focal_px when > 0
  Eigen::Vector3d position{6, 0, 1.4};
  Eigen::Vector3d look_at{0, 0, 1.0};
  // orbit: circles `look_at` at `radius_m` (0 = distance of position), height of position.
  double radius_m = 0;
  double orbit_deg_s = 10;
  // handheld: smooth random rotation (deg) and translation (m) shake around the static pose.
  double shake_deg = 1.5, shake_m = 0.03, shake_hz = 0.7;
  // pan: the camera stays at `position` and turns to keep person `track_person` centred,
  // following with a time constant of `track_lag_s`.
  int track_person = 0;
  double track_lag_s = 0.5;
};

struct CropSpec {
  bool enabled = true;
  int width = 300, height = 600;
  double magnitude_px = 200;   // amplitude of the window centre's swing
  double period_frames = 120;
  std::string axis = "x";      // x (horizontal) or y (vertical)
  double phase_rad = 0;
  int target_person = 0;       // whose bbox centre the window swings around
  // What obs.npz's K says: "exact" (the crop camera) or "approximate" (f = the larger crop
  // side, principal point at the crop centre, as Dynamic Human3.6M stores it).
  std::string assumed_intrinsics = "exact";
};

struct OccluderSpec {
  std::string type = "box";             // box, pillar, wall, gltf
  Eigen::Vector3d size{0.6, 0.6, 1.2};  // box: x, y, z extents; wall: length, thickness, height
  double radius_m = 0.25;               // pillar
  double height_m = 2.0;                // pillar
  std::string file;                     // gltf: .gltf/.glb path (relative to the spec's folder)
  double scale = 1.0;                   // gltf
  Eigen::Vector2d position{2, 0};       // xy of the base centre at frame 0
  double yaw_deg = 0;
  std::vector<Eigen::Vector2d> path;    // optional waypoints (xy) it moves along, back and forth
  double speed_mps = 0.5;
  Eigen::Vector3d color{0.55, 0.45, 0.35};
};

struct DetectionSpec {
  double miss_rate = 0.0;      // chance per frame that a burst of missed detections starts
  int burst_min = 3, burst_max = 20;
};

struct VisibilitySpec {
  double min_bbox_fraction = 0.8;      // of the person's box area inside the crop
  int min_joints_inside = 15;          // of the 17 Human3.6M-like joints inside the crop
  double min_unoccluded_fraction = 0.5;  // of sampled surface points not hidden by others
};

struct KeypointSpec {
  double noise_px = 2.0;
  double visible_conf = 0.9;
  double occluded_conf = 0.2;
};

struct EstimateSpec {
  double joint_rot_deg = 5.0;     // per-joint rotation noise (std of the angle per axis)
  double root_rot_deg = 3.0;      // camera-frame root orientation noise
  double depth_rel = 0.04;        // relative depth error std at depth_ref_m
  double depth_ref_m = 5.0;       // the relative error grows linearly with depth beyond this
  double lateral_px = 3.0;        // root position noise across the view, in pixels
  double shape_sigma = 0.3;       // per-person constant shape error std
  double correlation_frames = 8;  // time constant of the AR(1) noise (0 = white)
};

struct OutputSpec {
  std::string image_format = "jpg";  // jpg or png
  int jpeg_quality = 90;
  bool video = true;
  bool frames = true;
  bool masks = false;  // masks/NNNNNN.png: per-pixel instance ids (docs/dataset-format.md)
};

struct SynthSpec {
  std::string source;  // the YAML file
  std::string text;    // its contents (recorded in meta.json)
  int frames = 300;
  double fps = 30;
  uint64_t seed = 0;
  int sequences = 1;
  std::vector<PersonSpec> people;
  CameraSpec camera;
  CropSpec crop;
  std::vector<OccluderSpec> occluders;
  DetectionSpec detections;
  VisibilitySpec visibility;
  KeypointSpec keypoints;
  EstimateSpec estimates;
  OutputSpec output;
  std::string ground = "checker";  // checker, grid, none
  std::string scene;               // optional glTF backdrop (relative to the spec's folder)
};

// The motion library committed with the tool: ten-second real walking clips of the CMU
// database's test split (scenes/motion, README.md there), the default of `motion: auto`.
std::string DefaultMotionLibrary();

// Parses a spec file; relative paths in it resolve against its folder. `mocap_library`
// (may be empty) replaces people's `library: auto`.
SynthSpec LoadSynthSpec(const std::string& path, const std::string& mocap_library = "");
SynthSpec ParseSynthSpec(const std::string& yaml_text, const std::string& where, const std::string& base_dir,
                         const std::string& mocap_library = "");

}  // namespace glamr::synth

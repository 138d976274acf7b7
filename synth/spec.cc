#include "synth/spec.h"

#include <cmath>
#include <filesystem>

#include "src/core/config.h"
#include "src/core/fs.h"
#include "src/core/validate.h"

namespace glamr::synth {
namespace {

// Any number of a spec (metres, degrees, pixels): larger magnitudes are typos or corrupt files.
constexpr double kMaxSpecValue = 1e6;

struct Ctx {
  std::string file;
  std::string base_dir;
};

std::string Join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

template <class T> void Get(const YAML::Node& n, const char* key, T* out, const Ctx& c, const std::string& path) {
  *out = YamlGet<T>(n, key, *out, c.file, path);
}

template <int N>
void GetVec(const YAML::Node& n, const char* key, Eigen::Matrix<double, N, 1>* out, const Ctx& c, const std::string& path) {
  const YAML::Node v = n[key];
  if (!v || v.IsNull()) return;
  if (!v.IsSequence() || static_cast<int>(v.size()) != N)
    throw MakeError(YamlWhere(c.file, v, Join(path, key)), ": expected a list of ", N, " numbers");
  for (int i = 0; i < N; ++i) {
    try {
      (*out)[i] = v[i].as<double>();
    } catch (const YAML::Exception&) {
      throw MakeError(YamlWhere(c.file, v[i], Join(path, key)), ": '", YAML::Dump(v[i]), "' is not a number");
    }
    RequireInRange((*out)[i], -kMaxSpecValue, kMaxSpecValue, YamlWhere(c.file, v[i], Join(path, key)) + " element " + std::to_string(i));
  }
}

void GetNumbers(const YAML::Node& n, const char* key, std::vector<double>* out, const Ctx& c, const std::string& path) {
  const YAML::Node v = n[key];
  if (!v || v.IsNull()) return;
  if (!v.IsSequence()) throw MakeError(YamlWhere(c.file, v, Join(path, key)), ": expected a list of numbers");
  out->clear();
  for (const auto& e : v) {
    try {
      out->push_back(e.as<double>());
    } catch (const YAML::Exception&) {
      throw MakeError(YamlWhere(c.file, e, Join(path, key)), ": '", YAML::Dump(e), "' is not a number");
    }
    RequireInRange(out->back(), -kMaxSpecValue, kMaxSpecValue, YamlWhere(c.file, e, Join(path, key)));
  }
}

void OneOf(const YAML::Node& n, const char* key, const std::string& value, std::initializer_list<const char*> allowed,
           const Ctx& c, const std::string& path) {
  for (const char* a : allowed)
    if (value == a) return;
  std::string list;
  for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
  throw MakeError(YamlWhere(c.file, n[key] ? n[key] : n, Join(path, key)), ": '", value, "' is not one of ", list);
}

void Positive(const YAML::Node& n, const char* key, double v, const Ctx& c, const std::string& path, bool allow_zero = false) {
  if (allow_zero ? v < 0 : v <= 0)
    throw MakeError(YamlWhere(c.file, n[key] ? n[key] : n, Join(path, key)), ": must be ", allow_zero ? ">= 0" : "> 0", ", got ",
                    ShortNumber(v));
}

// Upper bounds: sizes that the machine could not hold and values that no scene has.
void AtMost(const YAML::Node& n, const char* key, double v, double hi, const Ctx& c, const std::string& path) {
  if (v > hi)
    throw MakeError(YamlWhere(c.file, n[key] ? n[key] : n, Join(path, key)), ": ", ShortNumber(v), " is more than the largest supported, ",
                    ShortNumber(hi));
}

// lo <= v <= hi, for fractions, confidences, qualities and counts of joints.
void Within(const YAML::Node& n, const char* key, double v, double lo, double hi, const Ctx& c, const std::string& path) {
  if (!(v >= lo && v <= hi))
    throw MakeError(YamlWhere(c.file, n[key] ? n[key] : n, Join(path, key)), ": must be in [", ShortNumber(lo), ", ", ShortNumber(hi),
                    "], got ", ShortNumber(v));
}

// A file the spec names must exist when the spec is read (not only when a frame is rendered).
void Exists(const YAML::Node& n, const char* key, const std::string& file, const Ctx& c, const std::string& path) {
  if (!file.empty() && !std::filesystem::is_regular_file(file))
    throw MakeError(YamlWhere(c.file, n[key] ? n[key] : n, Join(path, key)), ": '", file, "' is not a file");
}

std::string Resolve(const std::string& p, const Ctx& c) {
  if (p.empty() || std::filesystem::path(p).is_absolute()) return p;
  return (std::filesystem::path(c.base_dir) / p).lexically_normal().string();
}

PersonSpec ParsePerson(const YAML::Node& n, const Ctx& c, const std::string& path, const std::string& mocap_library) {
  CheckYamlKeys(n, {"motion", "gait", "speed_scale", "max_turn_rate_deg_s", "area_radius_m", "library", "split", "clip", "clip_start_frame",
                    "start", "heading_deg", "start_jitter_m", "heading_jitter_deg", "betas", "body"},
                c.file, path);
  PersonSpec p;
  Get(n, "motion", &p.motion, c, path);
  OneOf(n, "motion", p.motion, {"auto", "procedural", "mocap", "clip"}, c, path);
  Get(n, "gait", &p.gait, c, path);
  OneOf(n, "gait", p.gait, {"walk", "jog", "mixed"}, c, path);
  Get(n, "speed_scale", &p.speed_scale, c, path);
  Positive(n, "speed_scale", p.speed_scale, c, path);
  AtMost(n, "speed_scale", p.speed_scale, 10, c, path);
  Get(n, "max_turn_rate_deg_s", &p.max_turn_rate_deg_s, c, path);
  Positive(n, "max_turn_rate_deg_s", p.max_turn_rate_deg_s, c, path);
  Get(n, "area_radius_m", &p.area_radius_m, c, path);
  Positive(n, "area_radius_m", p.area_radius_m, c, path, true);
  Get(n, "library", &p.library, c, path);
  Get(n, "split", &p.split, c, path);
  OneOf(n, "split", p.split, {"train", "val", "test", "all"}, c, path);
  Get(n, "clip", &p.clip, c, path);
  Get(n, "clip_start_frame", &p.clip_start_frame, c, path);
  if (p.clip_start_frame < -1)
    throw MakeError(YamlWhere(c.file, n["clip_start_frame"], Join(path, "clip_start_frame")), ": must be -1 (drawn by seed) or a frame, got ",
                    p.clip_start_frame);
  GetVec<2>(n, "start", &p.start_xy, c, path);
  Get(n, "heading_deg", &p.heading_deg, c, path);
  Get(n, "start_jitter_m", &p.start_jitter_m, c, path);
  Positive(n, "start_jitter_m", p.start_jitter_m, c, path, true);
  if (p.area_radius_m > 0 && !(p.start_jitter_m < p.area_radius_m - 0.1))
    throw MakeError(YamlWhere(c.file, n, path), ": start_jitter_m (", p.start_jitter_m, ") must stay 0.1 m inside area_radius_m (",
                    p.area_radius_m, ")");
  Get(n, "heading_jitter_deg", &p.heading_jitter_deg, c, path);
  GetNumbers(n, "betas", &p.betas, c, path);
  if (p.betas.size() > 10) throw MakeError(YamlWhere(c.file, n["betas"], Join(path, "betas")), ": at most 10 betas");
  // Betas are in standard deviations of the body's shape space (+-1 is a documented change, +-3
  // a rare body); beyond +-10 the mesh degenerates (beta 0 = 500 made a 40 m person, exit 0).
  for (size_t i = 0; i < p.betas.size(); ++i)
    if (!(std::abs(p.betas[i]) <= 10))
      throw MakeError(YamlWhere(c.file, n["betas"][i], Join(path, "betas")), ": element ", i, " = ", ShortNumber(p.betas[i]),
                      " is outside [-10, 10] (shape coefficients are in standard deviations)");
  Get(n, "body", &p.body, c, path);
  if (p.body != "default") {
    p.body = Resolve(p.body, c);
    Exists(n, "body", p.body, c, path);
  }
  if (p.library == "auto" || (p.library.empty() && p.motion == "auto")) p.library = mocap_library;
  if (!p.library.empty()) p.library = Resolve(p.library, c);
  if (p.motion == "auto") {
    // Without a library: the real clips committed with the tool (scenes/motion).
    if (p.library.empty()) p.library = DefaultMotionLibrary();
    p.motion = "mocap";
  }
  if (p.motion == "mocap" && p.library.empty())
    throw MakeError(YamlWhere(c.file, n, path), ": motion 'mocap' needs a library (the field, or glamr synth --mocap DIR)");
  if (p.motion == "clip") {
    if (p.clip.empty()) throw MakeError(YamlWhere(c.file, n, path), ": motion 'clip' needs clip: FILE.npz");
    p.clip = Resolve(p.clip, c);
    Exists(n, "clip", p.clip, c, path);
  }
  return p;
}

}  // namespace

std::string DefaultMotionLibrary() { return GLAMR_DEFAULT_MOTION_DIR; }

namespace {
SynthSpec ParseSpec(const std::string& text, const std::string& where, const std::string& base_dir,
                    const std::string& mocap_library) {
  const Ctx c{where, base_dir};
  const YAML::Node root = LoadYamlString(text, where);
  if (!root.IsMap()) throw MakeError(where, ": a benchmark spec is a YAML mapping");
  CheckYamlKeys(root, {"frames", "fps", "seed", "sequences", "people", "camera", "crop", "occluders", "detections",
                       "visibility", "keypoints", "estimates", "output", "ground", "scene"},
                where, "");
  SynthSpec s;
  s.source = where;
  s.text = text;
  Get(root, "frames", &s.frames, c, "");
  Positive(root, "frames", s.frames, c, "");
  AtMost(root, "frames", s.frames, 1e6, c, "");
  Get(root, "fps", &s.fps, c, "");
  Positive(root, "fps", s.fps, c, "");
  AtMost(root, "fps", s.fps, 1000, c, "");
  Get(root, "seed", &s.seed, c, "");
  Get(root, "sequences", &s.sequences, c, "");
  Positive(root, "sequences", s.sequences, c, "");
  AtMost(root, "sequences", s.sequences, 1e5, c, "");
  Get(root, "ground", &s.ground, c, "");
  OneOf(root, "ground", s.ground, {"checker", "grid", "none"}, c, "");
  Get(root, "scene", &s.scene, c, "");
  s.scene = Resolve(s.scene, c);
  Exists(root, "scene", s.scene, c, "");

  const YAML::Node people = root["people"];
  if (!people || !people.IsSequence() || people.size() == 0)
    throw MakeError(YamlWhere(where, people ? people : root, "people"), ": needs a list of at least one person");
  // Every person is a skinned mesh posed, rendered and ray-cast every frame: 1,000 people in 40
  // frames ran past 90 s and 2 GB; a crowd of 100 is already far beyond the benchmarks.
  if (people.size() > 100)
    throw MakeError(YamlWhere(where, people, "people"), ": ", people.size(), " people is more than the largest supported, 100");
  for (size_t i = 0; i < people.size(); ++i)
    s.people.push_back(ParsePerson(people[i], c, "people[" + std::to_string(i) + "]", mocap_library));

  if (const YAML::Node n = root["camera"]) {
    const std::string p = "camera";
    CheckYamlKeys(n, {"type", "width", "height", "focal_px", "fov_deg", "position", "look_at", "radius_m", "orbit_deg_s",
                      "shake_deg", "shake_m", "shake_hz", "track_person", "track_lag_s"},
                  where, p);
    CameraSpec& k = s.camera;
    Get(n, "type", &k.type, c, p);
    OneOf(n, "type", k.type, {"static", "orbit", "handheld", "pan"}, c, p);
    Get(n, "width", &k.width, c, p);
    Positive(n, "width", k.width, c, p);
    AtMost(n, "width", k.width, 16384, c, p);
    Get(n, "height", &k.height, c, p);
    Positive(n, "height", k.height, c, p);
    AtMost(n, "height", k.height, 16384, c, p);
    Get(n, "focal_px", &k.focal_px, c, p);
    Positive(n, "focal_px", k.focal_px, c, p);
    AtMost(n, "focal_px", k.focal_px, kMaxSpecValue, c, p);
    Get(n, "fov_deg", &k.fov_deg, c, p);
    if (!(k.fov_deg >= 0 && k.fov_deg < 180))
      throw MakeError(YamlWhere(where, n["fov_deg"], p + ".fov_deg"), ": must be in (0, 180) degrees (or 0: use focal_px), got ",
                      ShortNumber(k.fov_deg));
    GetVec<3>(n, "position", &k.position, c, p);
    GetVec<3>(n, "look_at", &k.look_at, c, p);
    {
      // render::LookAt needs a view direction that is not vertical (world z is up).
      const Eigen::Vector3d d = k.look_at - k.position;
      const YAML::Node at = n["look_at"] ? n["look_at"] : n;
      if (d.norm() < 1e-9)
        throw MakeError(YamlWhere(where, at, p + ".look_at"), ": is the camera's position; the camera needs a direction to look in");
      if (d.head<2>().norm() < 1e-6 * d.norm())
        throw MakeError(YamlWhere(where, at, p + ".look_at"), ": lies straight above or below camera.position; the view must not be "
                        "vertical (world z is up)");
    }
    Get(n, "radius_m", &k.radius_m, c, p);
    Positive(n, "radius_m", k.radius_m, c, p, true);
    Get(n, "orbit_deg_s", &k.orbit_deg_s, c, p);
    Get(n, "shake_deg", &k.shake_deg, c, p);
    Positive(n, "shake_deg", k.shake_deg, c, p, true);
    Get(n, "shake_m", &k.shake_m, c, p);
    Positive(n, "shake_m", k.shake_m, c, p, true);
    Get(n, "shake_hz", &k.shake_hz, c, p);
    Positive(n, "shake_hz", k.shake_hz, c, p);
    Get(n, "track_person", &k.track_person, c, p);
    Get(n, "track_lag_s", &k.track_lag_s, c, p);
    Positive(n, "track_lag_s", k.track_lag_s, c, p, true);
    if (k.track_person < 0 || k.track_person >= static_cast<int>(s.people.size()))
      throw MakeError(YamlWhere(where, n, p + ".track_person"), ": no person ", k.track_person);
  }
  if (const YAML::Node n = root["crop"]) {
    const std::string p = "crop";
    CheckYamlKeys(n, {"enabled", "width", "height", "magnitude_px", "period_frames", "axis", "phase_rad", "target_person",
                      "assumed_intrinsics"},
                  where, p);
    CropSpec& k = s.crop;
    Get(n, "enabled", &k.enabled, c, p);
    Get(n, "width", &k.width, c, p);
    Positive(n, "width", k.width, c, p);
    Get(n, "height", &k.height, c, p);
    Positive(n, "height", k.height, c, p);
    Get(n, "magnitude_px", &k.magnitude_px, c, p);
    Get(n, "period_frames", &k.period_frames, c, p);
    Positive(n, "period_frames", k.period_frames, c, p);
    Get(n, "axis", &k.axis, c, p);
    OneOf(n, "axis", k.axis, {"x", "y"}, c, p);
    Get(n, "phase_rad", &k.phase_rad, c, p);
    Get(n, "target_person", &k.target_person, c, p);
    Get(n, "assumed_intrinsics", &k.assumed_intrinsics, c, p);
    OneOf(n, "assumed_intrinsics", k.assumed_intrinsics, {"exact", "approximate"}, c, p);
    if (k.target_person < 0 || k.target_person >= static_cast<int>(s.people.size()))
      throw MakeError(YamlWhere(where, n, p + ".target_person"), ": no person ", k.target_person);
    if (k.enabled && (k.width > s.camera.width || k.height > s.camera.height))
      throw MakeError(YamlWhere(where, n, p), ": crop ", k.width, "x", k.height, " is larger than the image ", s.camera.width,
                      "x", s.camera.height);
  }
  if (const YAML::Node occ = root["occluders"]) {
    if (!occ.IsSequence()) throw MakeError(YamlWhere(where, occ, "occluders"), ": expected a list");
    for (size_t i = 0; i < occ.size(); ++i) {
      const YAML::Node n = occ[i];
      const std::string p = "occluders[" + std::to_string(i) + "]";
      CheckYamlKeys(n, {"type", "size", "radius_m", "height_m", "file", "scale", "position", "yaw_deg", "path", "speed_mps",
                        "color"},
                    where, p);
      OccluderSpec o;
      Get(n, "type", &o.type, c, p);
      OneOf(n, "type", o.type, {"box", "pillar", "wall", "gltf"}, c, p);
      if (o.type == "wall") o.size = {3.0, 0.15, 2.2};
      GetVec<3>(n, "size", &o.size, c, p);
      for (int k = 0; k < 3; ++k)
        if (!(o.size[k] > 0))
          throw MakeError(YamlWhere(where, n["size"] ? n["size"] : n, p + ".size"), ": element ", k, " must be > 0, got ",
                          ShortNumber(o.size[k]));
      Get(n, "radius_m", &o.radius_m, c, p);
      Positive(n, "radius_m", o.radius_m, c, p);
      Get(n, "height_m", &o.height_m, c, p);
      Positive(n, "height_m", o.height_m, c, p);
      Get(n, "file", &o.file, c, p);
      o.file = Resolve(o.file, c);
      if (o.type == "gltf" && o.file.empty()) throw MakeError(YamlWhere(where, n, p), ": a gltf occluder needs file:");
      if (o.type == "gltf") Exists(n, "file", o.file, c, p);
      Get(n, "scale", &o.scale, c, p);
      Positive(n, "scale", o.scale, c, p);
      GetVec<2>(n, "position", &o.position, c, p);
      Get(n, "yaw_deg", &o.yaw_deg, c, p);
      if (const YAML::Node path = n["path"]) {
        if (!path.IsSequence()) throw MakeError(YamlWhere(where, path, p + ".path"), ": expected a list of [x, y] points");
        for (const auto& w : path) {
          if (!w.IsSequence() || w.size() != 2) throw MakeError(YamlWhere(where, w, p + ".path"), ": expected [x, y]");
          double xy[2];
          for (int k = 0; k < 2; ++k) {
            try {
              xy[k] = w[k].as<double>();
            } catch (const YAML::Exception&) {
              throw MakeError(YamlWhere(where, w[k], p + ".path"), ": '", YAML::Dump(w[k]), "' is not a number");
            }
            RequireInRange(xy[k], -kMaxSpecValue, kMaxSpecValue, YamlWhere(where, w[k], p + ".path"));
          }
          o.path.emplace_back(xy[0], xy[1]);
        }
      }
      Get(n, "speed_mps", &o.speed_mps, c, p);
      Positive(n, "speed_mps", o.speed_mps, c, p, true);
      GetVec<3>(n, "color", &o.color, c, p);
      for (int k = 0; k < 3; ++k)
        if (!(o.color[k] >= 0 && o.color[k] <= 1))
          throw MakeError(YamlWhere(where, n["color"] ? n["color"] : n, p + ".color"), ": element ", k, " must be in [0, 1] (RGB), got ",
                          ShortNumber(o.color[k]));
      s.occluders.push_back(o);
    }
  }
  if (const YAML::Node n = root["detections"]) {
    CheckYamlKeys(n, {"miss_rate", "burst_min", "burst_max"}, where, "detections");
    Get(n, "miss_rate", &s.detections.miss_rate, c, "detections");
    Get(n, "burst_min", &s.detections.burst_min, c, "detections");
    Get(n, "burst_max", &s.detections.burst_max, c, "detections");
    if (s.detections.miss_rate < 0 || s.detections.miss_rate > 1)
      throw MakeError(YamlWhere(where, n["miss_rate"], "detections.miss_rate"), ": must be in [0, 1]");
    if (s.detections.burst_min < 1 || s.detections.burst_max < s.detections.burst_min)
      throw MakeError(YamlWhere(where, n, "detections"), ": need 1 <= burst_min <= burst_max");
  }
  if (const YAML::Node n = root["visibility"]) {
    CheckYamlKeys(n, {"min_bbox_fraction", "min_joints_inside", "min_unoccluded_fraction"}, where, "visibility");
    Get(n, "min_bbox_fraction", &s.visibility.min_bbox_fraction, c, "visibility");
    Within(n, "min_bbox_fraction", s.visibility.min_bbox_fraction, 0, 1, c, "visibility");
    Get(n, "min_joints_inside", &s.visibility.min_joints_inside, c, "visibility");
    Within(n, "min_joints_inside", s.visibility.min_joints_inside, 0, 17, c, "visibility");  // of the 17 Human3.6M-like joints
    Get(n, "min_unoccluded_fraction", &s.visibility.min_unoccluded_fraction, c, "visibility");
    Within(n, "min_unoccluded_fraction", s.visibility.min_unoccluded_fraction, 0, 1, c, "visibility");
  }
  if (const YAML::Node n = root["keypoints"]) {
    CheckYamlKeys(n, {"noise_px", "visible_conf", "occluded_conf"}, where, "keypoints");
    Get(n, "noise_px", &s.keypoints.noise_px, c, "keypoints");
    Positive(n, "noise_px", s.keypoints.noise_px, c, "keypoints", true);
    Get(n, "visible_conf", &s.keypoints.visible_conf, c, "keypoints");
    Within(n, "visible_conf", s.keypoints.visible_conf, 0, 1, c, "keypoints");  // glamr run refuses others
    Get(n, "occluded_conf", &s.keypoints.occluded_conf, c, "keypoints");
    Within(n, "occluded_conf", s.keypoints.occluded_conf, 0, 1, c, "keypoints");
  }
  if (const YAML::Node n = root["estimates"]) {
    const std::string p = "estimates";
    CheckYamlKeys(n, {"joint_rot_deg", "root_rot_deg", "depth_rel", "depth_ref_m", "lateral_px", "shape_sigma",
                      "correlation_frames"},
                  where, p);
    EstimateSpec& e = s.estimates;
    // Standard deviations: >= 0 (a negative one was printed as "depth -10.0%" and used).
    Get(n, "joint_rot_deg", &e.joint_rot_deg, c, p);
    Positive(n, "joint_rot_deg", e.joint_rot_deg, c, p, true);
    Get(n, "root_rot_deg", &e.root_rot_deg, c, p);
    Positive(n, "root_rot_deg", e.root_rot_deg, c, p, true);
    Get(n, "depth_rel", &e.depth_rel, c, p);
    Positive(n, "depth_rel", e.depth_rel, c, p, true);
    Get(n, "depth_ref_m", &e.depth_ref_m, c, p);
    Positive(n, "depth_ref_m", e.depth_ref_m, c, p);
    Get(n, "lateral_px", &e.lateral_px, c, p);
    Positive(n, "lateral_px", e.lateral_px, c, p, true);
    Get(n, "shape_sigma", &e.shape_sigma, c, p);
    Positive(n, "shape_sigma", e.shape_sigma, c, p, true);
    Get(n, "correlation_frames", &e.correlation_frames, c, p);
    Positive(n, "correlation_frames", e.correlation_frames, c, p, true);
  }
  if (const YAML::Node n = root["output"]) {
    CheckYamlKeys(n, {"image_format", "jpeg_quality", "video", "frames", "masks"}, where, "output");
    Get(n, "image_format", &s.output.image_format, c, "output");
    OneOf(n, "image_format", s.output.image_format, {"jpg", "png"}, c, "output");
    Get(n, "jpeg_quality", &s.output.jpeg_quality, c, "output");
    Within(n, "jpeg_quality", s.output.jpeg_quality, 1, 100, c, "output");
    Get(n, "video", &s.output.video, c, "output");
    Get(n, "frames", &s.output.frames, c, "output");
    Get(n, "masks", &s.output.masks, c, "output");
  }
  if (!s.crop.enabled) {
    s.crop.width = s.camera.width;
    s.crop.height = s.camera.height;
  }
  return s;
}
}  // namespace

SynthSpec ParseSynthSpec(const std::string& text, const std::string& where, const std::string& base_dir,
                         const std::string& mocap_library) {
  try {
    return ParseSpec(text, where, base_dir, mocap_library);
  } catch (const YAML::Exception& e) {
    // A node of the wrong kind where the parser indexes or converts it (a list where a mapping
    // belongs, ...): name the file and the line.
    throw MakeError(where, e.mark.line >= 0 ? ":" + std::to_string(e.mark.line + 1) : std::string(), ": ", e.msg);
  }
}

SynthSpec LoadSynthSpec(const std::string& path, const std::string& mocap_library) {
  const std::string base = std::filesystem::path(path).parent_path().string();
  return ParseSynthSpec(ReadFileText(path), path, base, mocap_library);
}

}  // namespace glamr::synth

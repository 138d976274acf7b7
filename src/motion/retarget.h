// Retargeting source skeletons onto the SMPL 24-joint tree of the project's body model.
//
// Each SMPL joint is mapped onto a point of the source skeleton (a joint, or a point on the
// segment from a joint toward another). Per frame, the SMPL rotations are solved down the tree
// so that every SMPL bone points where its source bone points: the pelvis from the hip line and
// the spine, spine3 from the neck and the shoulder line, hips and shoulders with the twist that
// puts the knee and elbow bend in their hinge plane, every other joint by the smallest swing.
// Two SMPL landmarks have no counterpart in most mocap skeletons and are placed on the source's
// rigid segments at SMPL's proportions: the pelvis joint (on the hip frame, relative to the hip
// joints) and the collar joints (on the chest frame, relative to spine3).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "src/body/body_model.h"
#include "src/motion/clip.h"
#include "src/motion/source_motion.h"

namespace glamr {

// A point of the source skeleton: joint + t (toward - joint); `joint` empty = unmapped.
struct SourcePoint {
  std::string joint, toward;
  double t = 0;
};

struct SkeletonMapping {
  std::string skeleton;         // tag stored in clips, e.g. "cmu-mb-bvh"
  std::string up_axis = "y";    // the source's up axis: "y" or "z"
  bool drop_first_frame = false;  // the first frame is an added T-pose
  std::array<SourcePoint, kNumJoints> points;  // by SMPL joint; pelvis and collars are derived
  std::string where;            // "built-in" or the YAML file it came from
};

// SMPL joints every mapping must give (all but pelvis, collars and hands).
const std::vector<int>& RequiredMappedJoints();
// The five built-in tables: cmu-mb-bvh, cmu-asf (also HDM05), daz, bandai.
const std::vector<SkeletonMapping>& BuiltinMappings();
// Built-in table whose required joints all exist in `m`; throws listing the skeleton's joints
// and how to write a YAML mapping when none fits.
const SkeletonMapping& DetectMapping(const SourceMotion& m);
// A user mapping:  skeleton: NAME / up_axis: y|z / drop_first_frame: bool / joints: {SMPL_NAME:
// SOURCE_JOINT or {joint: J, toward: K, t: 0.5}}. Throws naming file, line and field.
SkeletonMapping LoadMappingYaml(const std::string& path);
// Throws when a required joint is unmapped or names a joint that `m` lacks.
void CheckMapping(const SkeletonMapping& map, const SourceMotion& m);

struct RetargetOptions {
  double fps = 30.0;
  const BodyModel* body = nullptr;  // default: DefaultBodyModel()
};

// Quality of one retargeted clip (what the importer prints). Angles are between each SMPL bone
// (forward kinematics of the retargeted body) and its source bone, per frame. Most bones are
// solved exactly (angle ~1e-13 deg), so statistics pooled over all bone-frame pairs hide the few
// that carry error; the per-clip numbers below look at those.
struct RetargetQuality {
  int frames = 0;
  int bones = 0;                  // SMPL bones measured (a source bone of non-zero length; of 23)
  double bone_mean_deg = 0, bone_max_deg = 0;  // over every measured bone-frame pair
  std::array<double, kNumJoints> bone_mean_by_joint_deg{};  // bone parent(j) -> j, 0 when unmapped
  // The 95th percentile over frames of each frame's worst bone angle.
  double worst_bone_p95_deg = 0;
  // Bones that are not solved exactly (their angle reaches kExactBoneDeg in some frame), and the
  // mean angle over them and their frames (0 when every bone is exact).
  int inexact_bones = 0;
  double inexact_bone_mean_deg = 0;
  // Bones ending at a required joint whose two ends are mapped but coincide (shorter than 1 mm)
  // in most frames: two SMPL joints on one source point, a mapping error the angles cannot see.
  int degenerate_bones = 0;
  double leg_scale = 1;           // body leg length / source leg length (root path scale)
  double foot_median_abs_m = 0;   // median |lowest foot point z| after grounding
  double ground_shift_m = 0;      // height removed to put the feet on the ground (at the plane's origin)
  double ground_slope = 0;        // tilt of the fitted ground plane (rise per metre), capped at 0.035
};

struct RetargetResult {
  MotionClip clip;
  RetargetQuality quality;
  Eigen::MatrixXd source_world;  // T x 3J: every source joint, z-up, scaled and grounded like the clip
  Eigen::MatrixXd mapped_world;  // T x 72: the source points of the SMPL joints (NaN when unmapped)
  Eigen::MatrixXd smpl_joints;   // T x 72: SMPL joints of the retargeted body (forward kinematics)
};

// A bone with an angle below this in every frame counts as solved exactly.
constexpr double kExactBoneDeg = 0.01;
// Flag thresholds of a retargeted clip (docs/motion-import.md).
struct RetargetThresholds {
  double worst_bone_p95_deg = 25.0;
  double inexact_bone_mean_deg = 12.0;
  double foot_median_abs_m = 0.03;
};
// "" when the clip passes, else the reasons, e.g. "worst-bone p95 41.2 deg >= 25".
std::string RetargetFlag(const RetargetQuality& quality, const RetargetThresholds& thresholds = {});

// Drops the T-pose frame when the mapping says so, resamples to options.fps (slerp/linear),
// retargets, scales the root path by the leg ratio and puts the lowest foot point on z = 0.
RetargetResult Retarget(const SourceMotion& m, const SkeletonMapping& map, const RetargetOptions& options = {});

// Median |z| of the lowest foot point and bone-angle statistics of an SMPL clip against
// mapped source points (T x 72, NaN rows unmapped); used by Retarget and the tests.
RetargetQuality MeasureQuality(const MotionClip& clip, const Eigen::MatrixXd& mapped_world, const BodyModel& body);

}  // namespace glamr

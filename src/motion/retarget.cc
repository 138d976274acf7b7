#include "src/motion/retarget.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "src/body/default_body.h"
#include "src/core/config.h"
#include "src/core/error.h"
#include "src/core/validate.h"
#include "src/core/rotation.h"
#include "src/motion/foot_ground.h"

namespace glamr {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

enum : int {
  kPelvis = 0, kLHip = 1, kRHip = 2, kSpine1 = 3, kLKnee = 4, kRKnee = 5, kSpine2 = 6, kLAnkle = 7, kRAnkle = 8,
  kSpine3 = 9, kLFoot = 10, kRFoot = 11, kNeck = 12, kLCollar = 13, kRCollar = 14, kHead = 15, kLShoulder = 16,
  kRShoulder = 17, kLElbow = 18, kRElbow = 19, kLWrist = 20, kRWrist = 21, kLHand = 22, kRHand = 23
};

SourcePoint P(const std::string& j, const std::string& toward = "", double t = 0) { return {j, toward, t}; }

// A table from left-side names; `right` turns a left name into the right one.
SkeletonMapping Table(const std::string& skeleton, bool drop_first, const std::vector<std::pair<int, SourcePoint>>& centre,
                      const std::vector<std::pair<int, SourcePoint>>& left, std::string (*right)(const std::string&)) {
  SkeletonMapping m;
  m.skeleton = skeleton;
  m.drop_first_frame = drop_first;
  m.where = "built-in";
  for (const auto& [j, p] : centre) m.points[j] = p;
  for (const auto& [j, p] : left) {
    m.points[j] = p;
    m.points[j + 1] = {right(p.joint), p.toward.empty() ? "" : right(p.toward), p.t};
  }
  return m;
}

std::string Replace(std::string s, const std::string& a, const std::string& b) {
  const size_t i = s.find(a);
  if (i != std::string::npos) s.replace(i, a.size(), b);
  return s;
}

// Orthonormal frame (columns) from a primary direction and a secondary one projected off it.
Mat3 Frame(const Vec3& primary, const Vec3& secondary) {
  const Vec3 e1 = primary.normalized();
  Vec3 e3 = e1.cross(secondary);
  if (e3.norm() < 1e-12) e3 = e1.unitOrthogonal();
  e3.normalize();
  Mat3 F;
  F.col(0) = e1;
  F.col(1) = e3.cross(e1);
  F.col(2) = e3;
  return F;
}

// Smallest rotation taking unit direction a to unit direction b.
Mat3 MinRotation(const Vec3& a, const Vec3& b) {
  const Vec3 c = a.cross(b);
  const double s = c.norm(), d = a.dot(b);
  if (s < 1e-12) {
    if (d > 0) return Mat3::Identity();
    return rot::AxisAngleToMatrix<double>(Vec3(a.unitOrthogonal() * 3.14159265358979323846));
  }
  return rot::AxisAngleToMatrix<double>(Vec3(c / s * std::atan2(s, d)));
}

bool Finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

}  // namespace

const std::vector<int>& RequiredMappedJoints() {
  static const std::vector<int> kReq = {kLHip,   kRHip,  kSpine1, kLKnee,     kRKnee,     kSpine2,  kLAnkle,
                                        kRAnkle, kSpine3, kLFoot,  kRFoot,     kNeck,      kHead,    kLShoulder,
                                        kRShoulder, kLElbow, kRElbow, kLWrist, kRWrist};
  return kReq;
}

const std::vector<SkeletonMapping>& BuiltinMappings() {
  static const std::vector<SkeletonMapping> kTables = [] {
    std::vector<SkeletonMapping> t;
    t.push_back(Table("cmu-mb-bvh", true,
                      {{kSpine1, P("Spine")}, {kSpine2, P("Spine", "Spine1", 0.5)}, {kSpine3, P("Spine1")},
                       {kNeck, P("Neck1")}, {kHead, P("Head")}},
                      {{kLHip, P("LeftUpLeg")}, {kLKnee, P("LeftLeg")}, {kLAnkle, P("LeftFoot")}, {kLFoot, P("LeftToeBase")},
                       {kLShoulder, P("LeftArm")}, {kLElbow, P("LeftForeArm")}, {kLWrist, P("LeftHand")},
                       {kLHand, P("LeftFingerBase")}},
                      [](const std::string& s) { return Replace(s, "Left", "Right"); }));
    t.push_back(Table("cmu-asf", false,
                      {{kSpine1, P("upperback")}, {kSpine2, P("thorax")}, {kSpine3, P("thorax", "lowerneck", 0.5)},
                       {kNeck, P("lowerneck")}, {kHead, P("head")}},
                      {{kLHip, P("lfemur")}, {kLKnee, P("ltibia")}, {kLAnkle, P("lfoot")}, {kLFoot, P("ltoes")},
                       {kLShoulder, P("lhumerus")}, {kLElbow, P("lradius")}, {kLWrist, P("lwrist")}, {kLHand, P("lfingers")}},
                      [](const std::string& s) { return "r" + s.substr(1); }));
    t.push_back(Table("daz", true,
                      {{kSpine1, P("abdomen")}, {kSpine2, P("chest")}, {kSpine3, P("chest", "neck", 0.3)},
                       {kNeck, P("neck")}, {kHead, P("head")}},
                      {{kLHip, P("lThigh")}, {kLKnee, P("lShin")}, {kLAnkle, P("lFoot")}, {kLFoot, P("lFoot_end")},
                       {kLShoulder, P("lShldr")}, {kLElbow, P("lForeArm")}, {kLWrist, P("lHand")}, {kLHand, P("lMid1")}},
                      [](const std::string& s) { return "r" + s.substr(1); }));
    t.push_back(Table("bandai", false,
                      {{kSpine1, P("Hips", "Spine", 0.6)}, {kSpine2, P("Spine")}, {kSpine3, P("Chest")}, {kNeck, P("Neck")},
                       {kHead, P("Head")}},
                      {{kLHip, P("UpperLeg_L")}, {kLKnee, P("LowerLeg_L")}, {kLAnkle, P("Foot_L")}, {kLFoot, P("Toes_L")},
                       {kLShoulder, P("UpperArm_L")}, {kLElbow, P("LowerArm_L")}, {kLWrist, P("Hand_L")}},
                      [](const std::string& s) { return Replace(s, "_L", "_R"); }));
    return t;
  }();
  return kTables;
}

void CheckMapping(const SkeletonMapping& map, const SourceMotion& m) {
  for (int j = 0; j < kNumJoints; ++j) {
    const SourcePoint& p = map.points[j];
    const bool required = std::find(RequiredMappedJoints().begin(), RequiredMappedJoints().end(), j) != RequiredMappedJoints().end();
    if (p.joint.empty()) {
      if (required) throw MakeError(m.file, ": mapping '", map.skeleton, "' (", map.where, ") does not map SMPL joint ", kSmplJointNames[j]);
      continue;
    }
    for (const std::string* n : {&p.joint, &p.toward})
      if (!n->empty() && m.JointIndex(*n) < 0)
        throw MakeError(m.file, ": mapping '", map.skeleton, "' (", map.where, ") maps SMPL joint ", kSmplJointNames[j],
                        " onto '", *n, "', which the skeleton does not have");
  }
  if (map.up_axis != "y" && map.up_axis != "z") throw MakeError(map.where, ": up_axis must be y or z, got '", map.up_axis, "'");
  // Two SMPL joints on one source point make a zero-length bone, which the quality flags; but
  // the hips on one point leave the pelvis without a left-right axis, and the solve would give
  // NaN for every frame: refuse that mapping.
  const SourcePoint& lh = map.points[kLHip];
  const SourcePoint& rh = map.points[kRHip];
  if (!lh.joint.empty() && lh.joint == rh.joint && lh.toward == rh.toward && lh.t == rh.t)
    throw MakeError(map.where, ": mapping '", map.skeleton, "' maps SMPL joints L_hip and R_hip onto the same source point '", lh.joint,
                    "'; the hips need two distinct source joints (the pelvis's left-right axis runs through them)");
}

const SkeletonMapping& DetectMapping(const SourceMotion& m) {
  for (const SkeletonMapping& t : BuiltinMappings()) {
    bool ok = true;
    for (int j = 0; j < kNumJoints && ok; ++j) {
      const SourcePoint& p = t.points[j];
      if (!p.joint.empty() && m.JointIndex(p.joint) < 0) ok = false;
      if (!p.toward.empty() && m.JointIndex(p.toward) < 0) ok = false;
    }
    if (ok) return t;
  }
  std::ostringstream os;
  os << m.file << ": unknown skeleton (no built-in mapping fits). Its " << m.num_joints() << " joints:";
  constexpr int kListed = 200;  // a message, not a dump: a generated skeleton may have thousands
  for (int j = 0; j < m.num_joints() && j < kListed; ++j) os << ' ' << m.joints[j].name;
  if (m.num_joints() > kListed) os << " ... (" << m.num_joints() - kListed << " more)";
  os << ".\nWrite a mapping YAML and pass it with --mapping FILE, e.g.\n"
        "  skeleton: my-skeleton\n  up_axis: y            # the source's up axis (y or z)\n"
        "  drop_first_frame: false\n  joints:               # SMPL joint: source joint (or {joint: A, toward: B, t: 0.5})\n";
  for (int j : RequiredMappedJoints()) os << "    " << kSmplJointNames[j] << ": ...\n";
  os << "  (L_hand and R_hand are optional; pelvis and collars are placed automatically)";
  throw Error(os.str());
}

SkeletonMapping LoadMappingYaml(const std::string& path) {
  const YAML::Node y = LoadYamlFile(path);
  if (!y.IsMap()) throw MakeError(path, ": a mapping file must be a YAML map");
  CheckYamlKeys(y, {"skeleton", "up_axis", "drop_first_frame", "joints"}, path, "");
  SkeletonMapping m;
  m.where = path;
  m.skeleton = YamlGet<std::string>(y, "skeleton", "custom", path, "");
  m.up_axis = YamlGet<std::string>(y, "up_axis", "y", path, "");
  if (m.up_axis != "y" && m.up_axis != "z") throw MakeError(YamlWhere(path, y["up_axis"], "up_axis"), ": must be y or z");
  m.drop_first_frame = YamlGet<bool>(y, "drop_first_frame", false, path, "");
  const YAML::Node joints = y["joints"];
  if (!joints || !joints.IsMap()) throw MakeError(path, ": field 'joints' is missing or not a map");
  for (const auto& kv : joints) {
    const std::string key = kv.first.as<std::string>();
    const std::string field = "joints." + key;
    const int j = SmplJointIndex(key);
    if (j < 0) throw MakeError(YamlWhere(path, kv.first, field), ": '", key, "' is not an SMPL joint name (pelvis, L_hip, ..., R_hand)");
    SourcePoint p;
    if (kv.second.IsScalar()) {
      p.joint = kv.second.as<std::string>();
    } else if (kv.second.IsMap()) {
      CheckYamlKeys(kv.second, {"joint", "toward", "t"}, path, field);
      p.joint = YamlGet<std::string>(kv.second, "joint", "", path, field);
      p.toward = YamlGet<std::string>(kv.second, "toward", "", path, field);
      p.t = YamlGet<double>(kv.second, "t", 0.0, path, field);
      if (p.joint.empty()) throw MakeError(YamlWhere(path, kv.second, field), ": needs 'joint'");
    } else {
      throw MakeError(YamlWhere(path, kv.second, field), ": expected a joint name or {joint, toward, t}");
    }
    m.points[j] = p;
  }
  for (int j : RequiredMappedJoints())
    if (m.points[j].joint.empty()) throw MakeError(path, ": field 'joints' does not map SMPL joint ", kSmplJointNames[j]);
  return m;
}

RetargetQuality MeasureQuality(const MotionClip& clip, const Eigen::MatrixXd& mapped, const BodyModel& body) {
  RetargetQuality q;
  const int T = clip.num_frames();
  q.frames = T;
  const JointMat rest = RestJoints(body, clip.betas);
  // angle(t, j) of bone parent(j) -> j; NaN where the bone is unmapped or degenerate.
  Eigen::MatrixXd angle = Eigen::MatrixXd::Constant(T, kNumJoints, kNaN);
  std::array<int, kNumJoints> degenerate{};
  JointMat pose;
  for (int t = 0; t < T; ++t) {
    pose.row(0) = clip.root_orient.row(t);
    for (int j = 1; j < kNumJoints; ++j) pose.row(j) = clip.pose_body.block<1, 3>(t, 3 * (j - 1));
    const JointMat J = ForwardKinematics(rest, body.parents, pose, clip.trans.row(t).transpose());
    for (int j = 1; j < kNumJoints; ++j) {
      const int p = body.parents[j];
      const Vec3 s = mapped.block<1, 3>(t, 3 * j).transpose() - mapped.block<1, 3>(t, 3 * p).transpose();
      if (!Finite(s)) continue;
      if (s.norm() < 1e-3) {
        ++degenerate[j];
        continue;
      }
      const Vec3 b = (J.row(j) - J.row(p)).transpose();
      angle(t, j) = std::atan2(b.cross(s).norm(), b.dot(s)) * kRadToDeg;
    }
  }
  double sum = 0, inexact_sum = 0;
  int64_t count = 0, inexact_count = 0;
  for (int j = 1; j < kNumJoints; ++j) {
    // Only bones that end at a required joint: optional hand bones may end at a source end site
    // of zero length (CMU MotionBuilder's LeftFingerBase); they are just not measured.
    const bool required = std::find(RequiredMappedJoints().begin(), RequiredMappedJoints().end(), j) != RequiredMappedJoints().end();
    if (required && 2 * degenerate[j] > T) ++q.degenerate_bones;
    double bone_sum = 0, bone_max = 0;
    int n = 0;
    for (int t = 0; t < T; ++t)
      if (std::isfinite(angle(t, j))) {
        bone_sum += angle(t, j);
        bone_max = std::max(bone_max, angle(t, j));
        ++n;
      }
    if (n == 0) continue;
    ++q.bones;
    q.bone_mean_by_joint_deg[j] = bone_sum / n;
    q.bone_max_deg = std::max(q.bone_max_deg, bone_max);
    sum += bone_sum;
    count += n;
    if (bone_max >= kExactBoneDeg) {
      ++q.inexact_bones;
      inexact_sum += bone_sum;
      inexact_count += n;
    }
  }
  if (count > 0) q.bone_mean_deg = sum / static_cast<double>(count);
  if (inexact_count > 0) q.inexact_bone_mean_deg = inexact_sum / static_cast<double>(inexact_count);
  std::vector<double> worst;
  worst.reserve(static_cast<size_t>(T));
  for (int t = 0; t < T; ++t) {
    double w = -1;
    for (int j = 1; j < kNumJoints; ++j)
      if (std::isfinite(angle(t, j))) w = std::max(w, angle(t, j));
    if (w >= 0) worst.push_back(w);
  }
  if (!worst.empty()) {
    const size_t k = static_cast<size_t>(std::floor(0.95 * static_cast<double>(worst.size() - 1)));
    std::nth_element(worst.begin(), worst.begin() + static_cast<std::ptrdiff_t>(k), worst.end());
    q.worst_bone_p95_deg = worst[k];
  }
  return q;
}

std::string RetargetFlag(const RetargetQuality& q, const RetargetThresholds& th) {
  std::ostringstream os;
  os.precision(3);
  auto add = [&](const std::string& s) { os << (os.tellp() > 0 ? "; " : "") << s; };
  auto num = [](double v) {
    std::ostringstream n;
    n.precision(3);
    n << v;
    return n.str();
  };
  if (q.worst_bone_p95_deg >= th.worst_bone_p95_deg)
    add("worst-bone p95 " + num(q.worst_bone_p95_deg) + " deg >= " + num(th.worst_bone_p95_deg));
  if (q.inexact_bone_mean_deg >= th.inexact_bone_mean_deg)
    add("inexact-bone mean " + num(q.inexact_bone_mean_deg) + " deg >= " + num(th.inexact_bone_mean_deg));
  if (q.degenerate_bones > 0) add(std::to_string(q.degenerate_bones) + " mapped bone(s) of zero length (two SMPL joints on one source point)");
  if (q.foot_median_abs_m >= th.foot_median_abs_m)
    add("foot median |z| " + num(1000 * q.foot_median_abs_m) + " mm >= " + num(1000 * th.foot_median_abs_m));
  return os.str();
}

RetargetResult Retarget(const SourceMotion& src_in, const SkeletonMapping& map, const RetargetOptions& o) {
  CheckMapping(map, src_in);
  const BodyModel& body = o.body ? *o.body : DefaultBodyModel();
  SourceMotion src = src_in;
  if (map.drop_first_frame) DropFirstFrames(&src, 1);
  TrimBlankFrames(&src);
  src = ResampleSource(src, o.fps);
  const int T = src.num_frames(), NJ = src.num_joints();
  if (T == 0) throw MakeError(src.file, ": no frames to retarget");

  // World positions, z-up.
  Eigen::MatrixXd world = SourceWorldPositions(src);
  if (map.up_axis == "y") {
    for (int t = 0; t < T; ++t)
      for (int j = 0; j < NJ; ++j) {
        const double y = world(t, 3 * j + 1), z = world(t, 3 * j + 2);
        world(t, 3 * j + 1) = -z;
        world(t, 3 * j + 2) = y;
      }
  }
  auto point = [&](int t, const SourcePoint& p) -> Vec3 {
    const int a = src.JointIndex(p.joint);
    Vec3 v = world.block<1, 3>(t, 3 * a).transpose();
    if (!p.toward.empty()) v += p.t * (world.block<1, 3>(t, 3 * src.JointIndex(p.toward)).transpose() - v);
    return v;
  };
  Eigen::MatrixXd mapped = Eigen::MatrixXd::Constant(T, 72, kNaN);
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < kNumJoints; ++j)
      if (!map.points[j].joint.empty()) mapped.block<1, 3>(t, 3 * j) = point(t, map.points[j]).transpose();

  // Leg ratio (median over frames of the source's hip-knee-ankle length, both sides).
  const JointMat rest = RestJoints(body, Eigen::VectorXd::Zero(body.num_betas()));
  auto rj = [&](int j) -> Vec3 { return rest.row(j).transpose(); };
  const double leg_body = 0.5 * ((rj(kLHip) - rj(kLKnee)).norm() + (rj(kLKnee) - rj(kLAnkle)).norm() +
                                 (rj(kRHip) - rj(kRKnee)).norm() + (rj(kRKnee) - rj(kRAnkle)).norm());
  std::vector<double> legs(T);
  for (int t = 0; t < T; ++t) {
    auto mj = [&](int j) -> Vec3 { return mapped.block<1, 3>(t, 3 * j).transpose(); };
    legs[t] = 0.5 * ((mj(kLHip) - mj(kLKnee)).norm() + (mj(kLKnee) - mj(kLAnkle)).norm() + (mj(kRHip) - mj(kRKnee)).norm() +
                     (mj(kRKnee) - mj(kRAnkle)).norm());
  }
  std::nth_element(legs.begin(), legs.begin() + T / 2, legs.end());
  const double leg_src = legs[T / 2];
  if (!(leg_src > 0)) throw MakeError(src.file, ": the mapped legs have zero length (check the mapping '", map.skeleton, "')");
  const double scale = leg_body / leg_src;
  world *= scale;
  mapped *= scale;

  // Rest frames of the derived landmarks.
  const Vec3 rest_mid_hip = 0.5 * (rj(kLHip) + rj(kRHip));
  const Mat3 pelvis_rest = Frame(rj(kLHip) - rj(kRHip), rj(kSpine1) - rest_mid_hip);
  const Mat3 chest_rest = Frame(rj(kNeck) - rj(kSpine3), rj(kLShoulder) - rj(kRShoulder));
  const double hip_width_rest = (rj(kLHip) - rj(kRHip)).norm();

  RetargetResult res;
  MotionClip& clip = res.clip;
  clip.fps = o.fps;
  clip.skeleton = map.skeleton;
  clip.source = src.file;
  clip.trans.resize(T, 3);
  clip.root_orient.resize(T, 3);
  clip.pose_body.resize(T, 69);
  clip.betas = Eigen::VectorXd::Zero(body.num_betas());

  std::array<Mat3, kNumJoints> G;
  for (int t = 0; t < T; ++t) {
    auto mj = [&](int j) -> Vec3 { return mapped.block<1, 3>(t, 3 * j).transpose(); };
    // Pelvis: hip frame; the pelvis joint sits where SMPL has it relative to the hips.
    const Vec3 mid_hip = 0.5 * (mj(kLHip) + mj(kRHip));
    G[kPelvis] = Frame(mj(kLHip) - mj(kRHip), mj(kSpine1) - mid_hip) * pelvis_rest.transpose();
    const double w = (mj(kLHip) - mj(kRHip)).norm() / hip_width_rest;
    const Vec3 pelvis = mid_hip + w * (G[kPelvis] * (rj(kPelvis) - rest_mid_hip));
    mapped.block<1, 3>(t, 0) = pelvis.transpose();
    // Collars: on the chest frame at SMPL's offsets from spine3.
    const Mat3 chest = Frame(mj(kNeck) - mj(kSpine3), mj(kLShoulder) - mj(kRShoulder)) * chest_rest.transpose();
    for (int k : {kLCollar, kRCollar}) mapped.block<1, 3>(t, 3 * k) = (mj(kSpine3) + chest * (rj(k) - rj(kSpine3))).transpose();

    for (int j = 1; j < kNumJoints; ++j) {
      const int p = body.parents[j];
      G[j] = G[p];
      int child = -1;
      for (int k = j + 1; k < kNumJoints; ++k)
        if (body.parents[k] == j) {
          child = k;
          break;
        }
      if (j == kSpine3) {
        G[j] = chest;
        continue;
      }
      if (child < 0) continue;  // leaves (feet, head, hands) keep their parent's orientation
      const Vec3 d = mj(child) - mj(j);
      if (!Finite(d) || d.norm() < 1e-9) continue;
      const Vec3 dn = d.normalized();
      G[j] = MinRotation((G[p] * (rj(child) - rj(j))).normalized(), dn) * G[p];
      // Hinge twist for hips and shoulders: put the knee / elbow bend in its flexion plane.
      if (j == kLHip || j == kRHip || j == kLShoulder || j == kRShoulder) {
        int grand = -1;
        for (int k = child + 1; k < kNumJoints; ++k)
          if (body.parents[k] == child) {
            grand = k;
            break;
          }
        const Vec3 lower = mj(grand) - mj(child);
        if (!Finite(lower) || lower.norm() < 1e-9) continue;
        const Vec3 hinge = dn.cross(lower.normalized());
        const double sin_bend = hinge.norm();
        const double weight = std::clamp((sin_bend - 0.17) / (0.42 - 0.17), 0.0, 1.0);
        if (weight <= 0) continue;
        const Vec3 axis_rest = j == kLHip || j == kRHip ? Vec3(1, 0, 0) : (j == kLShoulder ? Vec3(0, -1, 0) : Vec3(0, 1, 0));
        Vec3 u = G[j] * axis_rest;
        u -= u.dot(dn) * dn;
        Vec3 h = hinge / sin_bend;
        h -= h.dot(dn) * dn;
        if (u.norm() < 1e-9 || h.norm() < 1e-9) continue;
        const double ang = std::atan2(u.normalized().cross(h.normalized()).dot(dn), u.normalized().dot(h.normalized()));
        G[j] = rot::AxisAngleToMatrix<double>(Vec3(dn * (weight * ang))) * G[j];
      }
    }
    clip.root_orient.row(t) = rot::MatrixToAxisAngle<double>(G[kPelvis]).transpose();
    for (int j = 1; j < kNumJoints; ++j)
      clip.pose_body.block<1, 3>(t, 3 * (j - 1)) = rot::MatrixToAxisAngle<double>(Mat3(G[body.parents[j]].transpose() * G[j])).transpose();
    // trans = pelvis - rest pelvis (SMPL's convention; the default body's rest pelvis is 0).
    clip.trans.row(t) = (pelvis - rj(kPelvis)).transpose();
  }

  // Ground: the lowest foot point on z = 0.
  const FootGround feet(body);
  const Eigen::VectorXd low = feet.LowestZ(clip);
  const Eigen::MatrixXd pelvis_xy = clip.trans.leftCols(2);
  const GroundPlane plane = FitGroundPlane(low, pelvis_xy);
  Eigen::VectorXd shift(T);
  for (int t = 0; t < T; ++t) shift[t] = plane.At(pelvis_xy(t, 0), pelvis_xy(t, 1));
  clip.trans.col(2) -= shift;
  for (int j = 0; j < NJ; ++j) world.col(3 * j + 2) -= shift;
  for (int j = 0; j < kNumJoints; ++j) mapped.col(3 * j + 2) -= shift;
  const double g = plane.z0;
  // The solve must give numbers: a NaN here (degenerate source geometry) would otherwise end
  // as a clip of NaN and a quality line of "nan mm" that never flags.
  RequireAllFinite(clip.trans, src.file + ": retargeted root translation (degenerate source skeleton or mapping '" + map.skeleton + "')");
  RequireAllFinite(clip.root_orient, src.file + ": retargeted root orientation (mapping '" + map.skeleton + "')");
  RequireAllFinite(clip.pose_body, src.file + ": retargeted body pose (mapping '" + map.skeleton + "')");

  res.quality = MeasureQuality(clip, mapped, body);
  res.quality.leg_scale = scale;
  res.quality.ground_shift_m = g;
  res.quality.foot_median_abs_m = MedianAbs(low - shift);
  res.quality.ground_slope = std::hypot(plane.slope_x, plane.slope_y);
  res.source_world = std::move(world);
  res.mapped_world = std::move(mapped);
  res.smpl_joints.resize(T, 72);
  JointMat pose;
  for (int t = 0; t < T; ++t) {
    pose.row(0) = clip.root_orient.row(t);
    for (int j = 1; j < kNumJoints; ++j) pose.row(j) = clip.pose_body.block<1, 3>(t, 3 * (j - 1));
    const JointMat J = ForwardKinematics(rest, body.parents, pose, clip.trans.row(t).transpose());
    for (int j = 0; j < kNumJoints; ++j) res.smpl_joints.block<1, 3>(t, 3 * j) = J.row(j);
  }
  return res;
}

}  // namespace glamr

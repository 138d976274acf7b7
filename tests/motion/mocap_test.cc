// Real files from every source of ../shared/mocap: parsing, frame rate, retargeting quality
// (bone angles, ground), gzipped vs plain, malformed inputs, user mappings.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/rotation.h"
#include "src/motion/asf_amc.h"
#include "src/motion/bvh.h"
#include "src/motion/import.h"
#include "src/motion/retarget.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

struct Case {
  const char* file;
  const char* asf;  // AMC only
  const char* skeleton;
  double fps;
};

const Case kCases[] = {
    {"mocap/cmu/bvh/07/07_01.bvh", nullptr, "cmu-mb-bvh", 120},
    {"mocap/cmu/asf-amc/14/14_37.amc.gz", "mocap/cmu/asf-amc/14/14.asf", "cmu-asf", 120},
    {"mocap/cmu/daz/indian/04.bvh.gz", nullptr, "daz", 120},
    {"mocap/bandai/dataset-1/dataset-1_dash_normal_001.bvh.gz", nullptr, "bandai", 30},
    {"mocap/hdm05/train/3/HDM_bd_grabHighR_001_120.amc.gz", "mocap/hdm05/train/3/HDM_bd.asf", "cmu-asf", 120},
};

SourceMotion Read(const Case& c, const std::string& path) {
  if (c.asf) return ReadAsfAmc(test::SharedPath(c.asf), path);
  return ReadBvh(path);
}

TEST(Mocap, EverySourceParsesAndRetargetsWithinThresholds) {
  std::string root;
  GLAMR_REQUIRE_SHARED("mocap", root);
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.file);
    const std::string path = test::SharedPath(c.file);
    ASSERT_FALSE(path.empty()) << c.file << " missing";
    const SourceMotion m = Read(c, path);
    EXPECT_EQ(m.fps, c.fps);
    EXPECT_GT(m.num_frames(), 10);
    const SkeletonMapping& map = DetectMapping(m);
    EXPECT_EQ(map.skeleton, c.skeleton);
    const RetargetResult r = Retarget(m, map);
    EXPECT_EQ(r.clip.fps, 30);
    const int dropped = map.drop_first_frame ? 1 : 0;
    const double span = (m.num_frames() - 1 - dropped) / m.fps;
    EXPECT_EQ(r.clip.num_frames(), static_cast<int>(std::floor(span * 30 + 1e-9)) + 1);
    EXPECT_GE(r.quality.bones, 21);
    EXPECT_LT(r.quality.bone_mean_deg, 5.0);
    EXPECT_LT(r.quality.foot_median_abs_m, 0.03);
    // The bones that carry error (the pelvis's and spine3's children) are measured, and the clip
    // passes the thresholds the importer flags on.
    EXPECT_GE(r.quality.inexact_bones, 1);
    EXPECT_LE(r.quality.inexact_bones, 6);
    EXPECT_GT(r.quality.inexact_bone_mean_deg, r.quality.bone_mean_deg);
    EXPECT_GE(r.quality.worst_bone_p95_deg, r.quality.inexact_bone_mean_deg * 0.5);
    EXPECT_EQ(r.quality.degenerate_bones, 0);
    EXPECT_EQ(RetargetFlag(r.quality), "");
    // The root path is scaled by the leg ratio: pelvis height about the default body's.
    const double pelvis_med = [&] {
      std::vector<double> z(r.clip.trans.col(2).data(), r.clip.trans.col(2).data() + r.clip.num_frames());
      std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
      return z[z.size() / 2];
    }();
    EXPECT_GT(pelvis_med, 0.5);
    EXPECT_LT(pelvis_med, 1.05);
    EXPECT_TRUE(r.clip.trans.allFinite() && r.clip.pose_body.allFinite() && r.clip.root_orient.allFinite());
  }
}

// A walking clip of every BVH source: the body is upright, faces where it walks, and its knees
// flex about the model's +x axis (the hinge), as the SMPL convention wants.
TEST(Mocap, WalkingFacesForwardWithHingeKnees) {
  std::string root;
  GLAMR_REQUIRE_SHARED("mocap", root);
  for (const char* file : {"mocap/cmu/bvh/07/07_12.bvh", "mocap/bandai/dataset-2/dataset-2_walk_normal_001.bvh.gz",
                           "mocap/cmu/asf-amc/14/14_37.amc.gz"}) {
    SCOPED_TRACE(file);
    const std::string path = test::SharedPath(file);
    if (path.empty()) continue;
    const bool amc = std::string(file).find(".amc") != std::string::npos;
    const SourceMotion m = amc ? ReadAsfAmc(test::SharedPath("mocap/cmu/asf-amc/14/14.asf"), path) : ReadBvh(path);
    const RetargetResult r = Retarget(m, DetectMapping(m));
    const MotionClip& c = r.clip;
    double facing = 0, upright = 0, knee_x = 0, knee_other = 0;
    int moving = 0;
    for (int t = 1; t + 1 < c.num_frames(); ++t) {
      const Mat3 R = rot::AxisAngleToMatrix<double>(c.root_orient.row(t).transpose());
      upright += R.col(1).z();
      const Eigen::Vector2d v = (c.trans.row(t + 1).head(2) - c.trans.row(t - 1).head(2)).transpose() * 15.0;
      if (v.norm() > 0.3) {
        facing += R.col(2).head<2>().normalized().dot(v.normalized());
        ++moving;
      }
      for (int k : {4, 5}) {
        const Vec3 aa = c.pose_body.block<1, 3>(t, 3 * (k - 1)).transpose();
        knee_x += aa.x();
        knee_other += std::hypot(aa.y(), aa.z());
      }
    }
    const int n = c.num_frames() - 2;
    if (!amc) {  // 14_37 is not a walk
      ASSERT_GT(moving, n / 2);
      EXPECT_GT(facing / moving, 0.85);
    }
    EXPECT_GT(upright / n, 0.9);
    EXPECT_GT(knee_x / (2 * n), 0.1);                // flexed on average, about +x
    EXPECT_LT(knee_other, 0.35 * std::abs(knee_x));  // little off-hinge rotation
  }
}

// Deliberately wrong mappings: two SMPL joints on one source joint. The correct table passes;
// spine1 on the left hip's joint turns the pelvis sideways (one bone of 23 wrong in every
// frame, which a percentile pooled over all bone-frame pairs does not see); the left wrist on
// the elbow's joint gives a forearm of zero length. Both must be flagged.
TEST(Mocap, WrongMappingsAreFlagged) {
  std::string p;
  GLAMR_REQUIRE_SHARED("mocap/cmu/bvh/07/07_01.bvh", p);
  const SourceMotion m = ReadBvh(p);
  const SkeletonMapping& good = DetectMapping(m);
  const RetargetResult ok = Retarget(m, good);
  EXPECT_EQ(RetargetFlag(ok.quality), "");

  SkeletonMapping spine = good;
  spine.points[SmplJointIndex("spine1")] = good.points[SmplJointIndex("L_hip")];
  const RetargetResult bad = Retarget(m, spine);
  SCOPED_TRACE("spine1 on LeftUpLeg");
  EXPECT_GT(bad.quality.worst_bone_p95_deg, 2 * RetargetThresholds{}.worst_bone_p95_deg);
  EXPECT_GT(bad.quality.worst_bone_p95_deg, 5 * ok.quality.worst_bone_p95_deg);
  EXPECT_NE(RetargetFlag(bad.quality).find("worst-bone p95"), std::string::npos) << RetargetFlag(bad.quality);
  // The pooled statistic stays small: most bones are still solved exactly.
  std::vector<double> pooled;
  for (int t = 0; t < bad.clip.num_frames(); ++t)
    for (int j = 1; j < 24; ++j) {
      const int par = DefaultBodyModel().parents[j];
      const Vec3 s = (bad.mapped_world.block<1, 3>(t, 3 * j) - bad.mapped_world.block<1, 3>(t, 3 * par)).transpose();
      const Vec3 b = (bad.smpl_joints.block<1, 3>(t, 3 * j) - bad.smpl_joints.block<1, 3>(t, 3 * par)).transpose();
      if (s.allFinite() && s.norm() > 1e-3) pooled.push_back(std::atan2(b.cross(s).norm(), b.dot(s)) * 180 / M_PI);
    }
  std::sort(pooled.begin(), pooled.end());
  EXPECT_LT(pooled[static_cast<size_t>(0.95 * (pooled.size() - 1))], 12.0) << "the pooled p95 would have flagged it";

  SkeletonMapping wrist = good;
  wrist.points[SmplJointIndex("L_wrist")] = good.points[SmplJointIndex("L_elbow")];
  const RetargetResult zero = Retarget(m, wrist);
  EXPECT_EQ(zero.quality.degenerate_bones, 1);
  EXPECT_NE(RetargetFlag(zero.quality).find("zero length"), std::string::npos) << RetargetFlag(zero.quality);
}

TEST(Mocap, CmuTPoseFrameIsDroppedAndBlankFramesTrimmed) {
  std::string p;
  GLAMR_REQUIRE_SHARED("mocap/cmu/bvh/07/07_01.bvh", p);
  const SourceMotion m = ReadBvh(p);
  // Arm elevation of the left upper arm (elbow height minus shoulder height) at clip frame 0.
  auto arm_drop = [](const RetargetResult& r) { return r.smpl_joints(0, 3 * 16 + 2) - r.smpl_joints(0, 3 * 18 + 2); };
  const RetargetResult with = Retarget(m, DetectMapping(m));
  SkeletonMapping keep = DetectMapping(m);
  keep.drop_first_frame = false;
  const RetargetResult without = Retarget(m, keep);
  EXPECT_LT(std::abs(arm_drop(without)), 0.06);  // the added T-pose: arms horizontal
  EXPECT_GT(arm_drop(with), 0.15);               // walking: arms hang
  // 07_12 holds an all-zero frame after its T-pose: trimmed, so the clip does not start at the origin.
  std::string q;
  GLAMR_REQUIRE_SHARED("mocap/cmu/bvh/07/07_12.bvh", q);
  const SourceMotion m12 = ReadBvh(q);
  const RetargetResult r12 = Retarget(m12, DetectMapping(m12));
  EXPECT_LT((r12.clip.trans.row(1) - r12.clip.trans.row(0)).norm(), 0.1);
  EXPECT_EQ(r12.clip.num_frames(), static_cast<int>(std::floor((m12.num_frames() - 3) / 4.0)) + 1);
}

TEST(Mocap, GzippedAndPlainGiveIdenticalClips) {
  std::string p;
  GLAMR_REQUIRE_SHARED("mocap/cmu/bvh/07/07_12.bvh", p);
  const std::string dir = test::TempDir("gz");
  ASSERT_EQ(test::RunCommand("gzip -c " + p + " > " + dir + "/07_12.bvh.gz", nullptr), 0);
  const SourceMotion a = ReadBvh(p), b = ReadBvh(dir + "/07_12.bvh.gz");
  const RetargetResult ra = Retarget(a, DetectMapping(a)), rb = Retarget(b, DetectMapping(b));
  EXPECT_EQ(ra.clip.trans, rb.clip.trans);
  EXPECT_EQ(ra.clip.pose_body, rb.clip.pose_body);
  EXPECT_EQ(ra.clip.root_orient, rb.clip.root_orient);
  // And an AMC: the shared copy is gzipped, a plain copy must match.
  std::string amc, asf;
  GLAMR_REQUIRE_SHARED("mocap/cmu/asf-amc/14/14_37.amc.gz", amc);
  GLAMR_REQUIRE_SHARED("mocap/cmu/asf-amc/14/14.asf", asf);
  ASSERT_EQ(test::RunCommand("gzip -dc " + amc + " > " + dir + "/14_37.amc", nullptr), 0);
  const SourceMotion c = ReadAsfAmc(asf, amc), d = ReadAsfAmc(asf, dir + "/14_37.amc");
  EXPECT_EQ(c.local_quat, d.local_quat);
  EXPECT_EQ(c.local_trans, d.local_trans);
}

TEST(Mocap, MalformedAmcAndMissingAsf) {
  std::string amc, asf;
  GLAMR_REQUIRE_SHARED("mocap/cmu/asf-amc/14/14_37.amc.gz", amc);
  GLAMR_REQUIRE_SHARED("mocap/cmu/asf-amc/14/14.asf", asf);
  const std::string dir = test::TempDir("amc");
  const std::string text = ReadMaybeGzipped(amc);
  auto error_of = [&](const std::string& body, const std::string& asf_path) {
    AtomicWriteFile(dir + "/x.amc", body);
    try {
      ReadAsfAmc(asf_path, dir + "/x.amc");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string unknown = text;
  unknown.replace(unknown.find("\nthorax "), 8, "\nthoracks ");
  EXPECT_NE(error_of(unknown, asf).find("unknown bone 'thoracks'"), std::string::npos) << error_of(unknown, asf);
  EXPECT_NE(error_of(unknown, asf).find("x.amc:"), std::string::npos);
  std::string nonnum = text;
  nonnum.replace(nonnum.find("\nlowerback ") + 11, 1, "q");
  EXPECT_NE(error_of(nonnum, asf).find("is not a number"), std::string::npos) << error_of(nonnum, asf);
  // Truncated in the middle of a frame.
  const std::string cut = text.substr(0, text.find("\nrhumerus", text.size() / 2));
  EXPECT_NE(error_of(cut, asf).find("has no values for bone"), std::string::npos) << error_of(cut, asf);
  std::string extra = text;
  extra.replace(extra.find("\nrtibia ") + 8, 0, "1 ");
  EXPECT_NE(error_of(extra, asf).find("more values than its 1 dof"), std::string::npos) << error_of(extra, asf);
  EXPECT_NE(error_of(text, dir + "/none.asf").find("its ASF skeleton " + dir + "/none.asf is missing"), std::string::npos);
  // A broken ASF names its line.
  std::string bad_asf = ReadFileText(asf);
  bad_asf.replace(bad_asf.find("length 7.51824"), 14, "length seven");
  AtomicWriteFile(dir + "/bad.asf", bad_asf);
  const std::string e = error_of(text, dir + "/bad.asf");
  EXPECT_NE(e.find("bad.asf:"), std::string::npos) << e;
  EXPECT_NE(e.find("'seven' is not a number"), std::string::npos) << e;
}

TEST(Mocap, UnknownSkeletonAndUserMapping) {
  std::string p;
  GLAMR_REQUIRE_SHARED("mocap/cmu/bvh/07/07_12.bvh", p);
  // Rename every joint: no built-in table fits, the error lists the joints and the YAML form.
  std::string text = ReadFileText(p);
  for (const char* n : {"LeftUpLeg", "RightUpLeg"})
    for (size_t i; (i = text.find(std::string("JOINT ") + n)) != std::string::npos;) text.replace(i + 6, std::strlen(n), std::string("My") + n);
  const SourceMotion m = ParseBvh(text, "renamed.bvh");
  try {
    DetectMapping(m);
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("renamed.bvh: unknown skeleton"), std::string::npos) << w;
    EXPECT_NE(w.find("MyLeftUpLeg"), std::string::npos);
    EXPECT_NE(w.find("--mapping"), std::string::npos);
    EXPECT_NE(w.find("L_hip: ..."), std::string::npos);
  }
  // The user mapping for the renamed skeleton gives the same clip as the built-in table.
  const std::string dir = test::TempDir("map");
  std::ofstream(dir + "/m.yaml") << "skeleton: renamed\nup_axis: y\ndrop_first_frame: true\njoints:\n"
                                    "  L_hip: MyLeftUpLeg\n  R_hip: MyRightUpLeg\n  L_knee: LeftLeg\n  R_knee: RightLeg\n"
                                    "  L_ankle: LeftFoot\n  R_ankle: RightFoot\n  L_foot: LeftToeBase\n  R_foot: RightToeBase\n"
                                    "  spine1: Spine\n  spine2: {joint: Spine, toward: Spine1, t: 0.5}\n  spine3: Spine1\n"
                                    "  neck: Neck1\n  head: Head\n  L_shoulder: LeftArm\n  R_shoulder: RightArm\n"
                                    "  L_elbow: LeftForeArm\n  R_elbow: RightForeArm\n  L_wrist: LeftHand\n  R_wrist: RightHand\n"
                                    "  L_hand: LeftFingerBase\n  R_hand: RightFingerBase\n";
  const SkeletonMapping user = LoadMappingYaml(dir + "/m.yaml");
  const SourceMotion orig = ReadBvh(p);
  const RetargetResult a = Retarget(m, user), b = Retarget(orig, DetectMapping(orig));
  EXPECT_EQ(a.clip.skeleton, "renamed");
  EXPECT_TRUE(a.clip.pose_body.isApprox(b.clip.pose_body, 1e-12));
  // Mapping errors name the file and field.
  std::ofstream(dir + "/bad.yaml") << "skeleton: x\njoints:\n  L_hipp: A\n";
  try {
    LoadMappingYaml(dir + "/bad.yaml");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml:3"), std::string::npos) << e.what();
  }
  std::ofstream(dir + "/miss.yaml") << "joints:\n  L_hip: NoSuchJoint\n";
  EXPECT_THROW(LoadMappingYaml(dir + "/miss.yaml"), Error);
}

TEST(Mocap, FindsFilesPairsAsfAndTagsLicences) {
  std::string root;
  GLAMR_REQUIRE_SHARED("mocap/hdm05/train/3", root);
  const std::vector<MotionSourceFile> f = FindMotionFiles({root});
  ASSERT_FALSE(f.empty());
  for (const MotionSourceFile& x : f) {
    EXPECT_EQ(x.kind, "amc");
    const std::string asf = std::filesystem::path(x.asf).filename().string();
    const std::string amc = std::filesystem::path(x.path).filename().string();
    EXPECT_EQ(amc.rfind(asf.substr(0, asf.size() - 4), 0), 0u) << amc << " paired with " << asf;
  }
  EXPECT_EQ(SourceGroup("mocap/cmu/bvh/07/07_01.bvh"), "cmu/bvh");
  EXPECT_EQ(SourceLicence("mocap/hdm05/train/3/x.amc.gz"), "CC-BY-SA-3.0");
  EXPECT_EQ(SourceLicence("mocap/bandai/dataset-1/x.bvh.gz"), "CC-BY-NC-4.0");
  EXPECT_EQ(SourceLicence("mocap/cmu/daz/indian/04.bvh.gz"), "CMU");
  EXPECT_EQ(SourceLicence("elsewhere/x.bvh"), "unknown");
}

}  // namespace
}  // namespace glamr

// Bad numbers in motion input end in an error naming file, line or field (or, for real-world
// quirks, a warning): BVH and AMC values, frame counts and times, AMASS widths and values, clip
// files with NaN, mappings that put both hips on one joint, imports into an existing library.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>

#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/npy.h"
#include "src/motion/amass.h"
#include "src/motion/asf_amc.h"
#include "src/motion/bvh.h"
#include "src/motion/clip_io.h"
#include "src/motion/library.h"
#include "src/motion/procedural.h"
#include "src/motion/retarget.h"
#include "tests/motion/tiny_bvh.h"
#include "tests/test_util.h"

namespace glamr {
namespace {
namespace fs = std::filesystem;

const char* const kTiny = test::kTinyBvh;

std::string With(const std::string& from, const std::string& to) {
  std::string t = kTiny;
  t.replace(t.find(from), from.size(), to);
  return t;
}

std::string BvhError(const std::string& text) {
  return test::ErrorOf([&] { ParseBvh(text, "t.bvh"); });
}

TEST(ValidateBvh, InfiniteAndHugeValuesNameTheLine) {
  std::string e = BvhError(With("1 2 3 0", "1 inf 3 0"));
  EXPECT_NE(e.find("t.bvh:19: 'inf' (a channel value) is not finite"), std::string::npos) << e;
  e = BvhError(With("1 2 3 0", "1 1e300 3 0"));
  EXPECT_NE(e.find("t.bvh:19: '1e300' (a channel value) is beyond the plausible magnitude 1e+09"), std::string::npos) << e;
  e = BvhError(With("OFFSET 0 -10 0", "OFFSET 0 -1e999 0"));
  EXPECT_NE(e.find("t.bvh:8: '-1e999' (an OFFSET value) is not finite"), std::string::npos) << e;
}

TEST(ValidateBvh, FrameTimeHasASanityBound) {
  std::string e = BvhError(With("Frame Time: 0.0083333", "Frame Time: 100"));
  EXPECT_NE(e.find("t.bvh:18: frame time 100 s is outside [1e-05, 1] s"), std::string::npos) << e;
  e = BvhError(With("Frame Time: 0.0083333", "Frame Time: 0"));
  EXPECT_NE(e.find("frame time must be positive, got 0"), std::string::npos) << e;
}

TEST(ValidateBvh, AbsurdFrameCountsAreRangeErrorsNotOverflowsOrBadAlloc) {
  std::string e = BvhError(With("Frames: 2", "Frames: 999999999999"));
  EXPECT_NE(e.find("t.bvh:17: '999999999999' (the frame count) is beyond the plausible magnitude 1e+09"), std::string::npos) << e;
  EXPECT_EQ(e.find("-2147483648"), std::string::npos) << e;
  e = BvhError(With("Frames: 2", "Frames: 2e9"));
  EXPECT_NE(e.find("t.bvh:17: '2e9' (the frame count) is beyond the plausible magnitude"), std::string::npos) << e;
  e = BvhError(With("Frames: 2", "Frames: 2.5"));
  EXPECT_NE(e.find("t.bvh:17: the frame count: 2.5 is not a whole number"), std::string::npos) << e;
  // A large count that fits: the frames are what the file holds (2), with a warning; nothing
  // is allocated from the header's number.
  const SourceMotion m = ParseBvh(With("Frames: 2", "Frames: 900000000"), "t.bvh");
  EXPECT_EQ(m.num_frames(), 2);
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find("t.bvh:17: the header declares 900000000 frames, the file holds 2"), std::string::npos) << m.warnings[0];
}

// assimp-testmodels' Boxing_Toes.bvh holds 3070 frames and declares 3069: read every complete
// frame and warn, in either direction.
TEST(ValidateBvh, FrameCountQuirkKeepsTheFramesAndWarns) {
  const SourceMotion more = ParseBvh(std::string(kTiny) + "0 0 0 0 0 0 45 0 0\n", "t.bvh");
  EXPECT_EQ(more.num_frames(), 3);
  ASSERT_EQ(more.warnings.size(), 1u);
  EXPECT_NE(more.warnings[0].find("declares 2 frames, the file holds 3"), std::string::npos) << more.warnings[0];
  const std::string t = kTiny;
  const SourceMotion fewer = ParseBvh(t.substr(0, t.rfind("0 90 0 90")), "t.bvh");
  EXPECT_EQ(fewer.num_frames(), 1);
  ASSERT_EQ(fewer.warnings.size(), 1u);
  EXPECT_NE(fewer.warnings[0].find("(truncated?)"), std::string::npos) << fewer.warnings[0];
  EXPECT_TRUE(ParseBvh(kTiny, "t.bvh").warnings.empty());
  // A frame cut in the middle is still an error: that is damage, not a miscount.
  EXPECT_NE(BvhError(t.substr(0, t.rfind(" 0 0 90 0 0"))).find("frame 1 has 4 values, expected 9"), std::string::npos);
  EXPECT_NE(BvhError(t.substr(0, t.find("1 2 3 0"))).find("no frame data"), std::string::npos);
}

// Files saved by Windows editors start with a UTF-8 byte-order mark; classic Mac files end lines
// with a lone CR. Both are read as the plain file, with a warning, and errors keep their lines.
TEST(ValidateBvh, ByteOrderMarkAndLoneCrLineEndingsAreReadWithAWarning) {
  const SourceMotion plain = ParseBvh(kTiny, "t.bvh");
  std::string cr = kTiny;
  for (char& c : cr)
    if (c == '\n') c = '\r';
  for (const std::string& text : {"\xEF\xBB\xBF" + std::string(kTiny), cr, "\xEF\xBB\xBF" + cr}) {
    testing::internal::CaptureStderr();
    const SourceMotion m = ParseBvh(text, "t.bvh");
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_NE(err.find("glamr: warning: t.bvh: "), std::string::npos) << err;
    EXPECT_EQ(m.num_joints(), plain.num_joints());
    ASSERT_EQ(m.num_frames(), plain.num_frames());
    EXPECT_EQ(m.local_quat, plain.local_quat);
    EXPECT_EQ(m.local_trans, plain.local_trans);
  }
  std::string bad = cr;
  bad.replace(bad.find("1 2 3 0"), 7, "1 inf 3 0");
  testing::internal::CaptureStderr();
  const std::string e = BvhError(bad);
  testing::internal::GetCapturedStderr();
  EXPECT_NE(e.find("t.bvh:19: 'inf' (a channel value) is not finite"), std::string::npos) << e;
}

// A generated skeleton of 100,000 joints took a minute to fail and printed every joint name; the
// reader now stops at 10,000 joints, and the unknown-skeleton message lists at most 200.
TEST(ValidateBvh, AbsurdJointCountsAreRefusedAndNotListed) {
  auto chain = [](int n) {
    std::string t = "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n";
    for (int i = 0; i < n; ++i) t += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n";
    for (int i = 0; i <= n; ++i) t += "}\n";
    t += "MOTION\nFrames: 1\nFrame Time: 0.0333333\n";
    for (int k = 0; k < 6 + 3 * n; ++k) t += "0 ";
    return t + "\n";
  };
  const auto start = std::chrono::steady_clock::now();
  const std::string e = BvhError(chain(20000));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0);
  EXPECT_NE(e.find("t.bvh:40002: more than 10000 joints (End Sites included)"), std::string::npos) << e;
  const SourceMotion m = ParseBvh(chain(300), "t.bvh");
  const std::string u = test::ErrorOf([&] { DetectMapping(m); });
  EXPECT_NE(u.find("unknown skeleton (no built-in mapping fits). Its 301 joints: Hips j0 j1"), std::string::npos) << u;
  EXPECT_NE(u.find(" j198 ... (101 more)"), std::string::npos) << u;
  EXPECT_EQ(u.find(" j199"), std::string::npos) << u;
}

// The frame count of a procedural clip is an int: a duration of 1e9 s overflowed it and wrote a
// 1-frame clip with exit code 0.
TEST(ValidateProcedural, DurationsBeyondAMillionFramesAreRefused) {
  ProceduralMotionOptions o;
  o.duration_s = 1e9;
  const std::string e = test::ErrorOf([&] { ProceduralMotion(o); });
  EXPECT_NE(e.find("procedural motion: 1e+09 s at 30 fps is 3e+10 frames, more than the largest supported, 1e+06"), std::string::npos) << e;
  o.duration_s = 2;
  EXPECT_EQ(ProceduralMotion(o).num_frames(), 60);
}

TEST(ValidateAmc, InfiniteAndHugeValuesNameTheLine) {
  std::string amc, asf;
  GLAMR_REQUIRE_SHARED("mocap/cmu/asf-amc/14/14_37.amc.gz", amc);
  GLAMR_REQUIRE_SHARED("mocap/cmu/asf-amc/14/14.asf", asf);
  const std::string dir = test::TempDir("validate-amc");
  const std::string text = ReadMaybeGzipped(amc);
  for (const std::string& bad : {std::string("inf"), std::string("1e300")}) {
    std::string t = text;
    const size_t p = t.find("\nlowerback ") + 11;
    t.replace(p, t.find(' ', p) - p, bad);
    AtomicWriteFile(dir + "/x.amc", t);
    const std::string e = test::ErrorOf([&] { ReadAsfAmc(asf, dir + "/x.amc"); });
    EXPECT_NE(e.find(dir + "/x.amc:"), std::string::npos) << e;
    EXPECT_NE(e.find("'" + bad + "' (a dof value) is"), std::string::npos) << e;
  }
}

NpzMap AmassLike(int T, int width) {
  NpzMap m;
  m["poses"] = NdArray::From<double>({T, width}, std::vector<double>(static_cast<size_t>(T) * width, 0.01));
  std::vector<double> trans(static_cast<size_t>(T) * 3, 0.5);
  m["trans"] = NdArray::From<double>({T, 3}, trans);
  m["mocap_framerate"] = NdArray::From<double>({}, {30.0});
  return m;
}

TEST(ValidateAmass, OnlyTheDocumentedPoseWidths) {
  const std::string dir = test::TempDir("validate-amass");
  for (int width : {100, 72, 66, 168}) {
    WriteNpz(dir + "/w.npz", AmassLike(10, width));
    const std::string e = test::ErrorOf([&] { ReadAmassNpz(dir + "/w.npz"); });
    EXPECT_NE(e.find("field 'poses' has shape (10, " + std::to_string(width) + "), expected (T, 156) (SMPL-H) or (T, 165) (SMPL-X)"),
              std::string::npos)
        << e;
  }
}

TEST(ValidateAmass, NonFiniteValuesAndRatesAreNamed) {
  const std::string dir = test::TempDir("validate-amass-nan");
  NpzMap m = AmassLike(10, 156);
  std::vector<double> trans(30, 0.5);
  trans[3 * 4 + 1] = INFINITY;
  m["trans"] = NdArray::From<double>({10, 3}, trans);
  WriteNpz(dir + "/t.npz", m);
  std::string e = test::ErrorOf([&] { ReadAmassNpz(dir + "/t.npz"); });
  EXPECT_NE(e.find(dir + "/t.npz: field 'trans': element (4, 1) is inf"), std::string::npos) << e;
  m = AmassLike(10, 156);
  m["mocap_framerate"] = NdArray::From<double>({}, {NAN});
  WriteNpz(dir + "/r.npz", m);
  e = test::ErrorOf([&] { ReadAmassNpz(dir + "/r.npz"); });
  EXPECT_NE(e.find("field 'mocap_framerate': nan is not a finite number"), std::string::npos) << e;
}

MotionClip SmallClip() {
  MotionClip c;
  c.name = "c";
  c.fps = 30;
  c.trans = Eigen::MatrixXd::Zero(4, 3);
  c.root_orient = Eigen::MatrixXd::Zero(4, 3);
  c.pose_body = Eigen::MatrixXd::Zero(4, 69);
  c.betas = Eigen::VectorXd::Zero(10);
  return c;
}

TEST(ValidateClip, NaNClipsAreNeitherWrittenNorRead) {
  const std::string dir = test::TempDir("validate-clip");
  MotionClip c = SmallClip();
  c.trans(2, 0) = NAN;
  std::string e = test::ErrorOf([&] { WriteClipNpz(c, dir + "/c.npz"); });
  EXPECT_NE(e.find("clip 'c' field 'trans': element (2, 0) is nan"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(dir + "/c.npz"));
  WriteClipNpz(SmallClip(), dir + "/ok.npz");
  NpzMap m = ReadNpz(dir + "/ok.npz");
  std::vector<double> poses(4 * 72, 0.0);
  poses[72 + 5] = NAN;
  m["poses"] = NdArray::From<double>({4, 72}, poses);
  WriteNpz(dir + "/bad.npz", m);
  e = test::ErrorOf([&] { ReadClipNpz(dir + "/bad.npz"); });
  EXPECT_NE(e.find(dir + "/bad.npz: field 'poses': element (1, 5) is nan"), std::string::npos) << e;
}

TEST(ValidateMapping, BothHipsOnOneSourceJointIsRefused) {
  std::string bvh;
  GLAMR_REQUIRE_SHARED("mocap/cmu/bvh/07/07_12.bvh", bvh);
  const std::string dir = test::TempDir("validate-mapping");
  AtomicWriteFile(dir + "/hips.yaml", std::string(R"(skeleton: one-hip
up_axis: y
joints:
  L_hip: RightUpLeg
  R_hip: RightUpLeg
  spine1: Spine
  L_knee: LeftLeg
  R_knee: RightLeg
  spine2: {joint: Spine, toward: Spine1, t: 0.5}
  L_ankle: LeftFoot
  R_ankle: RightFoot
  spine3: Spine1
  L_foot: LeftToeBase
  R_foot: RightToeBase
  neck: Neck1
  head: Head
  L_shoulder: LeftArm
  R_shoulder: RightArm
  L_elbow: LeftForeArm
  R_elbow: RightForeArm
  L_wrist: LeftHand
  R_wrist: RightHand
)"));
  const SkeletonMapping map = LoadMappingYaml(dir + "/hips.yaml");
  const SourceMotion m = ReadBvh(bvh);
  const std::string e = test::ErrorOf([&] { Retarget(m, map); });
  EXPECT_NE(e.find(dir + "/hips.yaml: mapping 'one-hip' maps SMPL joints L_hip and R_hip onto the same source point 'RightUpLeg'"),
            std::string::npos)
      << e;
}

TEST(ValidateImport, AnExistingLibraryIsRefusedMergedOrReplaced) {
  std::string bvh, bandai;
  GLAMR_REQUIRE_SHARED("mocap/cmu/bvh/07/07_12.bvh", bvh);
  GLAMR_REQUIRE_SHARED("mocap/bandai/dataset-2/dataset-2_walk_normal_001.bvh.gz", bandai);
  const std::string dir = test::TempDir("validate-import");
  const std::string glamr = test::GlamrBinary();
  std::string out;
  ASSERT_EQ(test::RunCommand(glamr + " motion import " + bvh + " --out " + dir + "/lib", &out), 0) << out;
  ASSERT_EQ(ReadLibraryIndex(dir + "/lib").size(), 1u);
  const std::string first = dir + "/lib/" + ReadLibraryIndex(dir + "/lib")[0].file;
  // Again into the same folder: refused, nothing changed.
  EXPECT_EQ(test::RunCommand(glamr + " motion import " + bandai + " --out " + dir + "/lib", &out), 1) << out;
  EXPECT_NE(out.find("already holds a motion library (1 clips in index.json); pass --merge"), std::string::npos) << out;
  EXPECT_NE(out.find("--force"), std::string::npos) << out;
  EXPECT_EQ(ReadLibraryIndex(dir + "/lib").size(), 1u);
  // --merge keeps the old clip and adds the new one.
  ASSERT_EQ(test::RunCommand(glamr + " motion import " + bandai + " --out " + dir + "/lib --merge", &out), 0) << out;
  EXPECT_EQ(ReadLibraryIndex(dir + "/lib").size(), 2u);
  EXPECT_TRUE(fs::exists(first));
  // --merge with another split seed would mix splits: refused.
  EXPECT_EQ(test::RunCommand(glamr + " motion import " + bandai + " --out " + dir + "/lib --merge --seed 9", &out), 1) << out;
  EXPECT_NE(out.find("give --seed 0"), std::string::npos) << out;
  // --force replaces: the old clips are deleted, not orphaned.
  ASSERT_EQ(test::RunCommand(glamr + " motion import " + bandai + " --out " + dir + "/lib --force", &out), 0) << out;
  ASSERT_EQ(ReadLibraryIndex(dir + "/lib").size(), 1u);
  EXPECT_FALSE(fs::exists(first));
}

}  // namespace
}  // namespace glamr

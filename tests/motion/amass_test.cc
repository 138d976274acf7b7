// The AMASS reader on synthetic AMASS-layout files (no AMASS data is shipped).
#include "src/motion/amass.h"

#include <gtest/gtest.h>

#include "src/core/error.h"
#include "src/core/npy.h"
#include "src/core/rotation.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

// T frames at `fps` of an SMPL-H pose: 52 joints x 3, with distinct body rotations per frame.
NpzMap AmassLike(int T, double fps, int pose_width = 156) {
  std::vector<double> poses(static_cast<size_t>(T) * pose_width, 0.0), trans(static_cast<size_t>(T) * 3);
  const Vec3 base = rot::QuatToAxisAngle<double>(Quat(0.5, 0.5, 0.5, 0.5));  // upright, facing +x
  for (int t = 0; t < T; ++t) {
    for (int k = 0; k < 3; ++k) poses[static_cast<size_t>(t) * pose_width + k] = base[k];
    for (int j = 1; j < 22; ++j) poses[static_cast<size_t>(t) * pose_width + 3 * j] = 0.01 * j + 0.001 * t;
    for (int j = 22; j < pose_width / 3; ++j) poses[static_cast<size_t>(t) * pose_width + 3 * j + 1] = 0.5;  // hands
    trans[3 * t] = 0.02 * t;
    trans[3 * t + 1] = 1.0;
    trans[3 * t + 2] = 0.9;
  }
  NpzMap m;
  m["poses"] = NdArray::From<double>({T, pose_width}, poses);
  m["trans"] = NdArray::From<double>({T, 3}, trans);
  m["betas"] = NdArray::From<double>({16}, std::vector<double>(16, 0.1));
  m["mocap_framerate"] = NdArray::From<double>({}, {fps});
  m["gender"] = NdArray::FromString("neutral");
  return m;
}

TEST(Amass, ReadsSmplhAndResamplesTo30Fps) {
  const std::string dir = test::TempDir("amass");
  WriteNpz(dir + "/a.npz", AmassLike(121, 60.0));
  const MotionClip c = ReadAmassNpz(dir + "/a.npz", 30.0);
  ASSERT_EQ(c.num_frames(), 61);  // 2 s at 30 fps
  EXPECT_DOUBLE_EQ(c.fps, 30.0);
  for (int t = 0; t < c.num_frames(); ++t) {
    // Output frame t is input frame 2t: body joints 1..21 carried over, SMPL's hands identity.
    for (int j = 1; j < 22; ++j) EXPECT_NEAR(c.pose_body(t, 3 * (j - 1)), 0.01 * j + 0.002 * t, 1e-9) << t << " " << j;
    EXPECT_NEAR(c.pose_body.rightCols(6).cwiseAbs().maxCoeff(), 0.0, 1e-12) << t;
    // Horizontal path kept (z-up world already); heading kept.
    EXPECT_NEAR(c.trans(t, 0) - c.trans(0, 0), 0.04 * t, 1e-9);
    EXPECT_NEAR(c.trans(t, 1) - c.trans(0, 1), 0.0, 1e-9);
    EXPECT_LT(rot::GeodesicAngle<double>(rot::AxisAngleToQuat<double>(c.root_orient.row(t).transpose()),
                                         Quat(0.5, 0.5, 0.5, 0.5)),
              1e-9);
  }
}

TEST(Amass, SmplxWidthIsAccepted) {
  const std::string dir = test::TempDir("amassx");
  WriteNpz(dir + "/x.npz", AmassLike(30, 30.0, 165));
  EXPECT_EQ(ReadAmassNpz(dir + "/x.npz", 30.0).num_frames(), 30);
}

TEST(Amass, MissingOrMisshapenFieldsAreNamed) {
  const std::string dir = test::TempDir("amassbad");
  for (const char* field : {"poses", "trans"}) {
    NpzMap m = AmassLike(10, 30.0);
    m.erase(field);
    WriteNpz(dir + "/m.npz", m);
    try {
      ReadAmassNpz(dir + "/m.npz");
      FAIL() << field;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
  NpzMap m = AmassLike(10, 30.0);
  m["poses"] = NdArray::From<double>({10, 50}, std::vector<double>(500, 0.0));
  WriteNpz(dir + "/w.npz", m);
  try {
    ReadAmassNpz(dir + "/w.npz");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("poses"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace glamr

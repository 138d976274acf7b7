// Instance masks (`output: masks`): the renderer's instance ids as written per frame, checked
// against the Embree visibility of the joints and against the files RunSynth writes.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "render/renderer.h"
#include "src/core/config.h"
#include "src/core/error.h"
#include "src/core/rotation.h"
#include "src/motion/clip_io.h"
#include "synth/random.h"
#include "synth/spec.h"
#include "synth/synth.h"
#include "tests/test_util.h"

namespace glamr::synth {
namespace {
namespace fs = std::filesystem;

// A person standing at the origin, facing the camera at x = 5; a pillar half in front of them.
SynthSpec MaskSpec(const std::string& dir, int frames, bool masks) {
  MotionClip c;
  c.name = "test/standing";
  c.source = "test";
  c.licence = "CC0";
  c.skeleton = "smpl";
  c.trans = Eigen::MatrixXd::Zero(frames, 3);
  c.trans.col(2).setConstant(0.94);
  c.root_orient = rot::QuatToAxisAngle<double>(Eigen::Vector4d(0.5, 0.5, 0.5, 0.5)).transpose().replicate(frames, 1);
  c.pose_body = Eigen::MatrixXd::Zero(frames, 69);
  c.betas = Eigen::VectorXd::Zero(10);
  WriteClipNpz(c, dir + "/standing.npz");
  const std::string yaml = "frames: " + std::to_string(frames) + R"(
seed: 5
people:
  - motion: clip
    clip: )" + dir + "/standing.npz" + R"(
    heading_deg: 180
camera:
  width: 320
  height: 320
  focal_px: 400
  position: [5, 0, 1.0]
  look_at: [0, 0, 0.9]
crop:
  width: 200
  height: 300
  magnitude_px: 40
  period_frames: 20
occluders:
  - type: pillar
    radius_m: 0.12
    height_m: 3
    position: [2.5, 0.12]
output:
  image_format: png
  masks: )" + (masks ? "true" : "false") + "\n";
  return ParseSynthSpec(yaml, "masks.yaml", dir);
}

TEST(InstanceMask, RendererIdsPlusOneInTheNarrowestType) {
  cv::Mat ids(1, 4, CV_32S);
  ids.at<int>(0, 0) = render::kNoInstance;
  ids.at<int>(0, 1) = 0;
  ids.at<int>(0, 2) = 3;
  ids.at<int>(0, 3) = 100;  // the first occluder
  cv::Mat m8, m16;
  InstanceMask(&ids, 101, &m8);
  ASSERT_EQ(m8.type(), CV_8U);
  EXPECT_EQ(m8.at<uint8_t>(0, 0), 0);
  EXPECT_EQ(m8.at<uint8_t>(0, 1), 1);
  EXPECT_EQ(m8.at<uint8_t>(0, 2), 4);
  EXPECT_EQ(m8.at<uint8_t>(0, 3), kMaskOccluderBase);
  InstanceMask(&ids, 300, &m16);
  ASSERT_EQ(m16.type(), CV_16U);
  EXPECT_EQ(m16.at<uint16_t>(0, 3), kMaskOccluderBase);
  cv::Mat wrong(1, 1, CV_8U);
  EXPECT_THROW(InstanceMask(&wrong, 10, &m8), Error);
}

// Where the ray casting (Embree) says a joint is seen, the rendered mask (GL) shows the person
// at its projection; where it says an occluder hides it, the mask shows that occluder.
TEST(SynthMasks, AgreeWithTheJointVisibility) {
  const std::string dir = test::TempDir("synth-masks");
  const SynthSpec spec = MaskSpec(dir, 20, true);
  std::map<int, cv::Mat> masks;
  const Sequence s = SimulateSequence(spec, 0, 1, [&](int t, const void*, const void* m) {
    ASSERT_NE(m, nullptr);
    masks[t] = static_cast<const cv::Mat*>(m)->clone();
  });
  ASSERT_EQ(masks.size(), 20u);
  int seen_agree = 0, seen = 0, hidden_agree = 0, hidden = 0;
  for (int t = 0; t < 20; ++t) {
    const cv::Mat& m = masks[t];
    ASSERT_EQ(m.type(), CV_8U);
    ASSERT_EQ(m.cols, spec.crop.width);
    ASSERT_EQ(m.rows, spec.crop.height);
    for (int y = 0; y < m.rows; ++y)
      for (int x = 0; x < m.cols; ++x) {
        const int v = m.at<uint8_t>(y, x);
        ASSERT_TRUE(v == 0 || v == 1 || v == kMaskOccluderBase) << v;
      }
    for (int j = 0; j < kNumJoints; ++j) {
      if (!s.joint_in_crop[0][t][j]) continue;
      const Eigen::Vector3d X = s.joints_world[0][t].row(j).transpose();
      const Eigen::Vector3d u = s.K_crop[t] * (s.cam_from_world[t].leftCols<3>() * X + s.cam_from_world[t].col(3));
      const int px = static_cast<int>(u.x() / u.z()), py = static_cast<int>(u.y() / u.z());
      if (px < 0 || py < 0 || px >= m.cols || py >= m.rows) continue;
      const int v = m.at<uint8_t>(py, px);
      if (s.joint_visible[0][t][j]) {
        ++seen;
        seen_agree += v == 1;
      } else {
        ++hidden;
        hidden_agree += v == kMaskOccluderBase;
      }
    }
  }
  ASSERT_GT(seen, 50);
  ASSERT_GT(hidden, 20);  // the pillar hides part of the body
  EXPECT_GE(seen_agree, 0.95 * seen) << seen_agree << " / " << seen;
  EXPECT_GE(hidden_agree, 0.9 * hidden) << hidden_agree << " / " << hidden;
}

TEST(SynthMasks, WrittenAsPngsWithALegendOnlyWhenAskedFor) {
  const std::string dir = test::TempDir("synth-masks-run");
  SynthOptions o;
  o.out_dir = dir + "/out";
  o.sequences = 1;
  o.quiet = true;
  const SynthSpec spec = MaskSpec(dir, 6, true);
  const auto r = RunSynth(spec, o);
  ASSERT_EQ(r.size(), 1u);
  std::map<int, cv::Mat> sunk;
  SimulateSequence(spec, 0, DeriveSeed(spec.seed, "sequence", 0),
                   [&](int t, const void*, const void* m) { sunk[t] = static_cast<const cv::Mat*>(m)->clone(); });
  for (int t = 0; t < 6; ++t) {
    char name[32];
    std::snprintf(name, sizeof(name), "masks/%06d.png", t);
    const cv::Mat read = cv::imread((fs::path(r[0].dir) / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(read.empty()) << name;
    ASSERT_EQ(read.type(), CV_8U);
    EXPECT_EQ(cv::countNonZero(read != sunk[t]), 0) << name;
    EXPECT_GT(cv::countNonZero(read == 1), 100) << name;
  }
  const nlohmann::json meta = ReadJsonFile(r[0].dir + "/meta.json");
  EXPECT_EQ(meta["masks"]["ids"]["1"], "person 0");
  EXPECT_EQ(meta["masks"]["ids"][std::to_string(kMaskOccluderBase)], "occluder 0 (pillar)");

  SynthOptions o2 = o;
  o2.out_dir = dir + "/nomasks";
  const auto r2 = RunSynth(MaskSpec(dir, 6, false), o2);
  EXPECT_FALSE(fs::exists(fs::path(r2[0].dir) / "masks"));
  EXPECT_FALSE(ReadJsonFile(r2[0].dir + "/meta.json").contains("masks"));
}

}  // namespace
}  // namespace glamr::synth

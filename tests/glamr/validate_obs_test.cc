// Observations with absurd values stop at the pipeline's entry with the file, field, person
// and frame named (not "cost inf -> inf" and cameras at 1e300).
#include <gtest/gtest.h>

#include "src/core/npy.h"
#include "src/glamr/observations.h"
#include "tests/glamr/scene_fixture.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

TEST(ValidateObservations, HugeRootDepthKeypointsAndIntrinsicsAreNamed) {
  const test::Scene s = test::MakeScene({});
  const std::string dir = test::TempDir("validate-obs");
  test::WriteObsNpz(s, dir + "/obs.npz");
  const NpzMap m = ReadNpz(dir + "/obs.npz");

  NpzMap big = m;
  std::vector<double> rc = m.at("est_root_cam").As<double>();
  rc[3 * 6 + 0] = 1e300;
  big["est_root_cam"] = NdArray::From<double>({1, s.T, 3}, rc);
  WriteNpz(dir + "/big.npz", big);
  std::string e = test::ErrorOf([&] { LoadObservations(dir + "/big.npz"); });
  EXPECT_NE(e.find(dir + "/big.npz: field 'est_root_cam' person 0, frame 6 holds 1e+300, beyond the plausible magnitude 10000"),
            std::string::npos)
      << e;

  NpzMap kp = m;
  std::vector<double> k = m.at("keypoints_2d").As<double>();
  k[5] = -INFINITY;
  kp["keypoints_2d"] = NdArray::From<double>({1, s.T, 24, 3}, k);
  WriteNpz(dir + "/kp.npz", kp);
  e = test::ErrorOf([&] { LoadObservations(dir + "/kp.npz"); });
  EXPECT_NE(e.find("field 'keypoints_2d' has a non-finite value at person 0, frame 0"), std::string::npos) << e;

  NpzMap K = m;
  K["K"] = NdArray::From<double>({3, 3}, {1e300, 0, 500, 0, 1e300, 500, 0, 0, 1});
  WriteNpz(dir + "/K.npz", K);
  e = test::ErrorOf([&] { LoadObservations(dir + "/K.npz"); });
  EXPECT_NE(e.find("field 'K' frame 0 is not an intrinsic matrix"), std::string::npos) << e;

  NpzMap fps = m;
  fps["fps"] = NdArray::From<double>({}, {INFINITY});
  WriteNpz(dir + "/fps.npz", fps);
  e = test::ErrorOf([&] { LoadObservations(dir + "/fps.npz"); });
  EXPECT_NE(e.find("field 'fps': inf is not a finite number"), std::string::npos) << e;
}

TEST(ValidateObservations, VisibilityIsZeroOrOne) {
  const test::Scene s = test::MakeScene({});
  const std::string dir = test::TempDir("validate-obs-vis");
  test::WriteObsNpz(s, dir + "/obs.npz");
  const NpzMap m = ReadNpz(dir + "/obs.npz");
  std::vector<double> v(static_cast<size_t>(s.T), 1.0);
  NpzMap ok = m;
  ok["visible"] = NdArray::From<double>({1, s.T}, v);  // 0/1 as floats is a bool
  WriteNpz(dir + "/ok.npz", ok);
  EXPECT_EQ(test::ErrorOf([&] { LoadObservations(dir + "/ok.npz"); }), "");
  for (double bad : {0.5, 2.0, static_cast<double>(NAN)}) {
    std::vector<double> b = v;
    b[7] = bad;
    NpzMap nm = m;
    nm["visible"] = NdArray::From<double>({1, s.T}, b);
    WriteNpz(dir + "/bad.npz", nm);
    const std::string e = test::ErrorOf([&] { LoadObservations(dir + "/bad.npz"); });
    EXPECT_NE(e.find("bad.npz: field 'visible' person 0, frame 7 holds"), std::string::npos) << bad << ": " << e;
    EXPECT_NE(e.find("expected 0 or 1"), std::string::npos) << e;
  }
}

// A transposed K (cx, cy in the bottom row) passed the old check (fx, fy > 0, K[2][2] = 1) and
// ran with the principal point at 0.
TEST(ValidateObservations, TransposedIntrinsicsAreNamed) {
  const test::Scene s = test::MakeScene({});
  const std::string dir = test::TempDir("validate-obs-kt");
  test::WriteObsNpz(s, dir + "/obs.npz");
  NpzMap K = ReadNpz(dir + "/obs.npz");
  EXPECT_EQ(test::ErrorOf([&] { LoadObservations(dir + "/obs.npz"); }), "");
  K["K"] = NdArray::From<double>({3, 3}, {1000, 0, 0, 0, 1000, 0, 320, 240, 1});
  WriteNpz(dir + "/K.npz", K);
  const std::string e = test::ErrorOf([&] { LoadObservations(dir + "/K.npz"); });
  EXPECT_NE(e.find(dir + "/K.npz: field 'K' frame 0: K[2][0] = 320, expected 0 (an intrinsic matrix is [[fx, s, cx], [0, fy, cy], [0, 0, 1]]; is it transposed?)"),
            std::string::npos)
      << e;
}

// Confidences outside [0, 1] (a detector's percentages, -1 for a missing joint) were compared
// with kp2d_min_conf as they were: every occluded keypoint kept, or every keypoint dropped.
TEST(ValidateObservations, ConfidencesOutsideZeroOneAreNamed) {
  const test::Scene s = test::MakeScene({});
  const std::string dir = test::TempDir("validate-obs-conf");
  test::WriteObsNpz(s, dir + "/obs.npz");
  const NpzMap m = ReadNpz(dir + "/obs.npz");
  const std::vector<double> k = m.at("keypoints_2d").As<double>();
  for (double bad : {90.0, -1.0, 1.5}) {
    std::vector<double> kb = k;
    for (size_t a = 2; a < kb.size(); a += 3) kb[a] *= bad;
    NpzMap c = m;
    c["keypoints_2d"] = NdArray::From<double>({1, s.T, 24, 3}, kb);
    WriteNpz(dir + "/conf.npz", c);
    const std::string e = test::ErrorOf([&] { LoadObservations(dir + "/conf.npz"); });
    EXPECT_NE(e.find(dir + "/conf.npz: field 'keypoints_2d' person 0, frame 0, joint 0: confidence "), std::string::npos) << e;
    EXPECT_NE(e.find(" is outside [0, 1]"), std::string::npos) << e;
    EXPECT_EQ(e.find("(percentages? divide by 100)") != std::string::npos, bad > 1) << e;
  }
}

// String arrays where numbers belong failed with "NdArray: a string array cannot be read as
// numbers", naming neither the file nor the field.
TEST(ValidateObservations, StringArraysNameTheField) {
  const test::Scene s = test::MakeScene({});
  const std::string dir = test::TempDir("validate-obs-str");
  test::WriteObsNpz(s, dir + "/obs.npz");
  const NpzMap m = ReadNpz(dir + "/obs.npz");
  for (const std::string field : {"visible", "K", "est_betas"}) {
    NpzMap str = m;
    str[field] = NdArray::FromString("1");
    WriteNpz(dir + "/str.npz", str);
    const std::string e = test::ErrorOf([&] { LoadObservations(dir + "/str.npz"); });
    EXPECT_NE(e.find(dir + "/str.npz: field '" + field + "' holds strings"), std::string::npos) << e;
  }
}

TEST(ValidateObservations, TheEntryCheckCatchesObservationsBuiltInMemory) {
  const test::Scene s = test::MakeScene({});
  const std::string dir = test::TempDir("validate-obs-mem");
  test::WriteObsNpz(s, dir + "/obs.npz");
  Observations o = LoadObservations(dir + "/obs.npz");
  EXPECT_EQ(test::ErrorOf([&] { CheckObservations(o); }), "");
  o.est_pose_body[0](3, 7) = NAN;
  EXPECT_NE(test::ErrorOf([&] { CheckObservations(o); }).find("field 'est_pose_body' has a non-finite value at person 0, frame 3"),
            std::string::npos);
  o = LoadObservations(dir + "/obs.npz");
  o.K.pop_back();
  EXPECT_NE(test::ErrorOf([&] { CheckObservations(o); }).find("intrinsics"), std::string::npos);
}

}  // namespace
}  // namespace glamr

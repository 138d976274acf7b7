#include "eval/sfm.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <nlohmann/json.hpp>

#include "src/body/default_body.h"
#include "src/core/config.h"
#include "src/core/error.h"
#include "tests/test_util.h"

namespace glamr::eval {
namespace {

// A camera circling the origin at radius 5 m, height 1.5 m, looking at (0, 0, 1).
std::vector<Eigen::Matrix4d> Orbit(int T, double deg_per_frame) {
  std::vector<Eigen::Matrix4d> out;
  for (int t = 0; t < T; ++t) {
    const double a = t * deg_per_frame * M_PI / 180;
    const Eigen::Vector3d c(5 * std::cos(a), 5 * std::sin(a), 1.5), target(0, 0, 1);
    const Eigen::Vector3d fwd = (target - c).normalized(), right = fwd.cross(Eigen::Vector3d::UnitZ()).normalized(),
                          down = fwd.cross(right);
    Eigen::Matrix3d R;
    R << right.transpose(), down.transpose(), fwd.transpose();
    Eigen::Matrix4d C = Eigen::Matrix4d::Identity();
    C.topLeftCorner<3, 3>() = R;
    C.topRightCorner<3, 1>() = -R * c;
    out.push_back(C);
  }
  return out;
}

TEST(CompareCameraPaths, SimilarityAndWorldRotationAreFree) {
  const std::vector<Eigen::Matrix4d> truth = Orbit(30, 1.0);
  // The same path in another world frame (turned, moved) and at another scale: no error.
  Eigen::Matrix4d world_from_other = Eigen::Matrix4d::Identity();
  world_from_other.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, 0.3, 1).normalized()).toRotationMatrix();
  world_from_other.topRightCorner<3, 1>() = Eigen::Vector3d(3, -2, 1);
  std::vector<Eigen::Matrix4d> other;
  for (const Eigen::Matrix4d& C : truth) {
    Eigen::Matrix4d D = C * world_from_other;
    D.topRightCorner<3, 1>() *= 0.3;  // centres scaled by 0.3
    other.push_back(D);
  }
  const CameraPathErrors e = CompareCameraPaths(other, truth);
  EXPECT_LT(e.rot_max_deg, 1e-6);
  EXPECT_LT(e.centre_max_m, 1e-6);
  EXPECT_NEAR(e.path_length_m, 29 * 5 * M_PI / 180, 1e-3);
  // A still camera against the orbit that turns 29 degrees: best aligned to the middle of the
  // turn, 14.5 degrees off at both ends.
  const CameraPathErrors s = CompareCameraPaths(std::vector<Eigen::Matrix4d>(30, truth[0]), truth);
  EXPECT_NEAR(s.rot_max_deg, 14.5, 0.05);
  EXPECT_GT(s.centre_max_m, 1.0);
  EXPECT_THROW(CompareCameraPaths(truth, Orbit(10, 1.0)), Error);
}

// Points of a scene around the origin (a ground patch and a few standing ones), as COLMAP would
// triangulate them, in its arbitrary units (`unit` metres each).
std::vector<Eigen::Vector3d> ScenePoints(double unit) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = -5; i <= 5; ++i)
    for (int j = -5; j <= 5; ++j) pts.emplace_back(0.4 * i / unit, 0.4 * j / unit, 0);
  for (int k = 0; k < 20; ++k) pts.emplace_back(std::cos(k) * 2 / unit, std::sin(k) * 2 / unit, 0.1 * k / unit);
  return pts;
}

std::vector<Eigen::Vector3d> Centres(const std::vector<Eigen::Matrix4d>& cams, double unit) {
  std::vector<Eigen::Vector3d> out;
  for (const Eigen::Matrix4d& C : cams) out.push_back(-C.topLeftCorner<3, 3>().transpose() * C.topRightCorner<3, 1>() / unit);
  return out;
}

TEST(ParallaxFailure, StaticCameraAndPureRotationFailAnOrbitPasses) {
  const double min_ratio = SfmOptions().min_baseline_ratio;
  double ratio = -1;
  // An orbit of 24 degrees at 5 m (120 frames of a 6 deg/s orbit): centres spread ~0.6 m.
  for (double unit : {1.0, 0.13}) {  // COLMAP's scale is arbitrary: the ratio does not depend on it
    EXPECT_EQ(ParallaxFailure(Centres(Orbit(120, 0.2), unit), ScenePoints(unit), min_ratio, &ratio), "");
    EXPECT_NEAR(ratio, 0.12, 0.03);
  }
  // dynamic-h36m: a static camera whose crop moves; COLMAP puts the centres a few mm apart.
  std::vector<Eigen::Vector3d> still;
  for (int t = 0; t < 100; ++t) still.push_back(Eigen::Vector3d(5 + 0.003 * std::sin(t), 0.002 * std::cos(3 * t), 1.5));
  const std::string why = ParallaxFailure(still, ScenePoints(1), min_ratio, &ratio);
  EXPECT_EQ(why.rfind("no parallax", 0), 0u) << why;
  EXPECT_LT(ratio, 0.002);
  // A pure rotation (one centre) and a hand-held camera shaking by 3 cm at 5 m fail too.
  EXPECT_NE(ParallaxFailure(std::vector<Eigen::Vector3d>(50, Eigen::Vector3d(5, 0, 1.5)), ScenePoints(1), min_ratio, &ratio), "");
  EXPECT_EQ(ratio, 0);
  std::vector<Eigen::Vector3d> shake;
  for (int t = 0; t < 100; ++t) shake.push_back(Eigen::Vector3d(5 + 0.03 * std::sin(0.3 * t), 0.03 * std::cos(0.2 * t), 1.5));
  EXPECT_NE(ParallaxFailure(shake, ScenePoints(1), min_ratio, &ratio), "");
  EXPECT_GT(ratio, 0.002);
  // Nothing registered or triangulated: a failure, not a division by zero.
  EXPECT_NE(ParallaxFailure({}, ScenePoints(1), min_ratio, &ratio), "");
  EXPECT_NE(ParallaxFailure(still, {}, min_ratio, &ratio), "");
}

TEST(PanFailure, APanWithASliverOfTranslationFailsAnOrbitAndASidewaysMovePass) {
  const double min_per_rad = SfmOptions().min_baseline_per_turn;
  auto rotations = [](const std::vector<Eigen::Matrix4d>& cams) {
    std::vector<Eigen::Matrix3d> out;
    for (const Eigen::Matrix4d& C : cams) out.push_back(C.topLeftCorner<3, 3>());
    return out;
  };
  double ratio = 0, turn = 0;
  // The orbit of 24 degrees: turn RMS ~ 24 / sqrt(12) deg, baseline ratio ~0.12: about 1 a radian.
  const std::vector<Eigen::Matrix4d> orbit = Orbit(120, 0.2);
  ASSERT_EQ(ParallaxFailure(Centres(orbit, 1), ScenePoints(1), 0.02, &ratio), "");
  EXPECT_EQ(PanFailure(rotations(orbit), ratio, min_per_rad, &turn), "");
  EXPECT_NEAR(turn * 180 / M_PI, 24 / std::sqrt(12.0), 0.3);
  EXPECT_GT(ratio / turn, 0.7);
  // dynamic-h36m as COLMAP reconstructed it (16 December 2026): the crop's swing read as a pan
  // of +-18 degrees under the assumed intrinsics (13.8 deg RMS), with centres spread 0.028 and,
  // in a second run, 0.043 of the scene depth: both above the 2 % parallax floor.
  std::vector<Eigen::Matrix3d> pan;
  for (int t = 0; t < 101; ++t)
    pan.push_back(Eigen::AngleAxisd(18 * M_PI / 180 * std::sin(2 * M_PI * t / 40.0), Eigen::Vector3d::UnitY()).toRotationMatrix());
  const std::string why = PanFailure(pan, 0.028, min_per_rad, &turn);
  EXPECT_EQ(why.rfind("no parallax: a pan", 0), 0u) << why;
  EXPECT_NEAR(turn * 180 / M_PI, 18 / std::sqrt(2.0), 0.5);
  EXPECT_NE(PanFailure(pan, 0.043, min_per_rad, &turn), "");
  // A camera that moves sideways without turning passes whatever its (non-zero) baseline.
  EXPECT_EQ(PanFailure(std::vector<Eigen::Matrix3d>(30, Eigen::Matrix3d::Identity()), 0.05, min_per_rad, &turn), "");
  EXPECT_EQ(turn, 0);
}

TEST(SequenceSfmCameras, RecordsWhyWithoutMasksAndCachesTheRecord) {
  const std::string dir = test::TempDir("sfm-nomasks");
  std::filesystem::create_directories(dir + "/seq/frames");
  Observations obs;
  obs.num_frames = 3;
  obs.num_people = 1;
  obs.K.assign(3, Eigen::Matrix3d::Identity());
  SfmOptions o;
  o.colmap = "/nonexistent/colmap";
  const SfmCameras c = SequenceSfmCameras(DefaultBodyModel(), dir + "/seq", obs, dir + "/cache", o);
  EXPECT_FALSE(c.record.ok);
  EXPECT_NE(c.record.failure.find("frames/"), std::string::npos) << c.record.failure;
  EXPECT_TRUE(c.cam_from_world.empty());
  EXPECT_FALSE(c.record.cached);
  const SfmCameras again = SequenceSfmCameras(DefaultBodyModel(), dir + "/seq", obs, dir + "/cache", o);
  EXPECT_TRUE(again.record.cached);
  EXPECT_EQ(again.record.failure, c.record.failure);
  EXPECT_EQ(ReadJsonFile(dir + "/cache/record.json")["record"]["ok"], false);
}

// Writes an executable shell script (a stand-in COLMAP).
void WriteScript(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
  std::filesystem::permissions(path, std::filesystem::perms::owner_all);
}

// A sequence folder of T flat 64 x 48 frames with empty masks, and observations that give
// only its intrinsics (for the stand-in COLMAP runs below).
Observations FlatSequence(const std::string& seq, int T) {
  std::filesystem::create_directories(seq + "/frames");
  std::filesystem::create_directories(seq + "/masks");
  Observations obs;
  obs.num_frames = T;
  obs.num_people = 1;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  K(0, 0) = K(1, 1) = 100;
  K(0, 2) = 32;
  K(1, 2) = 24;
  obs.K.assign(T, K);
  for (int t = 0; t < T; ++t) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.png", t);
    cv::imwrite(seq + "/frames/" + name, cv::Mat(48, 64, CV_8UC3, cv::Scalar(40 * t, 90, 160)));
    cv::imwrite(seq + "/masks/" + name, cv::Mat::zeros(48, 64, CV_8U));
  }
  return obs;
}

// COLMAP 3.8's mapper exits with status 1 when it finds no initial pair (a pure rotation, too
// little texture): the record says SfM made no reconstruction, with the mean feature count, and
// COLMAP's log is kept. A stand-in `colmap` script plays that run.
TEST(SequenceSfmCameras, MapperWithoutInitialPairIsNoReconstruction) {
  const std::string dir = test::TempDir("sfm-noinit");
  const std::string seq = dir + "/seq";
  const int T = 4;
  const Observations obs = FlatSequence(seq, T);
  const std::string fake = dir + "/colmap";
  WriteScript(fake, "#!/bin/sh\n"
                  "case \"$1\" in\n"
                  "  feature_extractor) echo '  Features:        120'; echo '  Features:        80' ;;\n"
                  "  sequential_matcher) echo 'Matching image [1/4]' ;;\n"
                  "  mapper) echo 'ERROR: failed to create sparse model'; exit 1 ;;\n"
                  "  *) exit 3 ;;\n"
                  "esac\n");
  SfmOptions o;
  o.colmap = fake;
  const SfmCameras c = SequenceSfmCameras(DefaultBodyModel(), seq, obs, dir + "/cache", o);
  EXPECT_FALSE(c.record.ok);
  EXPECT_EQ(c.record.failure.rfind("COLMAP made no reconstruction: no initial pair", 0), 0u) << c.record.failure;
  EXPECT_NE(c.record.failure.find("(100 features an image"), std::string::npos) << c.record.failure;
  EXPECT_DOUBLE_EQ(c.record.features_per_image, 100);
  EXPECT_EQ(c.record.frames_used, T);
  EXPECT_TRUE(c.cam_from_world.empty());
  EXPECT_TRUE(std::filesystem::exists(dir + "/cache/colmap.log"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/cache/work"));
  EXPECT_EQ(c.record.mapper_attempts, 1);  // no initial pair is the footage, not bad luck: not run again
  // Any other COLMAP failure names the command and its exit status (not the raw wait status).
  WriteScript(fake, "#!/bin/sh\necho 'ERROR: no such database'; exit 2\n");
  const SfmCameras d = SequenceSfmCameras(DefaultBodyModel(), seq, obs, dir + "/cache2", o);
  EXPECT_EQ(d.record.failure, "colmap feature_extractor failed (exit status 2): ERROR: no such database");
}

// A broken model (here one frame of four registered) sends the mapper round again with the next
// random seed, up to mapper_attempts runs; the record counts them and the failure says so. A
// stand-in `colmap` logs each mapper call and makes the same one-frame model every time.
TEST(SequenceSfmCameras, BrokenModelRunsTheMapperAgainWithAnotherSeed) {
  const std::string dir = test::TempDir("sfm-retry");
  const std::string seq = dir + "/seq";
  const int T = 4;
  const Observations obs = FlatSequence(seq, T);
  const std::string fake = dir + "/colmap", calls = dir + "/mapper_calls.txt";
  WriteScript(fake, "#!/bin/sh\n"
                  "out=''; prev=''\n"
                  "for a in \"$@\"; do [ \"$prev\" = --output_path ] && out=$a; prev=$a; done\n"
                  "case \"$1\" in\n"
                  "  feature_extractor) echo '  Features:        100' ;;\n"
                  "  sequential_matcher) ;;\n"
                  "  mapper) echo \"$2 $3\" >> " + test::ShellQuote(calls) + "; mkdir -p \"$out/0\" ;;\n"
                  "  model_converter)\n"
                  "    printf '1 1 0 0 0 0 0 0 1 000000.png\\n\\n' > \"$out/images.txt\"\n"
                  "    printf '1 0 0 0 0 0 0 0.5\\n' > \"$out/points3D.txt\" ;;\n"
                  "  *) exit 3 ;;\n"
                  "esac\n");
  SfmOptions o;
  o.colmap = fake;
  o.mapper_attempts = 3;
  const SfmCameras c = SequenceSfmCameras(DefaultBodyModel(), seq, obs, dir + "/cache", o);
  EXPECT_FALSE(c.record.ok);
  EXPECT_EQ(c.record.failure, "only 1 of 4 frames registered in the largest of 1 models (3 mapper attempts)");
  EXPECT_EQ(c.record.mapper_attempts, 3);
  EXPECT_EQ(c.record.models, 1);  // the last run's, not a sum over the runs
  std::ifstream f(calls);
  std::stringstream log;
  log << f.rdbuf();
  EXPECT_EQ(log.str(), "--random_seed 0\n--random_seed 1\n--random_seed 2\n");
  EXPECT_EQ(ReadJsonFile(dir + "/cache/record.json")["record"]["mapper_attempts"], 3);
  // One attempt: the same failure, without the count.
  std::filesystem::remove(calls);
  o.mapper_attempts = 1;
  const SfmCameras d = SequenceSfmCameras(DefaultBodyModel(), seq, obs, dir + "/cache1", o);
  EXPECT_EQ(d.record.failure, "only 1 of 4 frames registered in the largest of 1 models");
  EXPECT_EQ(d.record.mapper_attempts, 1);
}

}  // namespace
}  // namespace glamr::eval

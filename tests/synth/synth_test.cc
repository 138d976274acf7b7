#include "synth/synth.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>

#include "render/renderer.h"
#include "src/core/config.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/npy.h"
#include "src/core/rotation.h"
#include "src/motion/clip_io.h"
#include "src/motion/library.h"
#include "synth/geometry.h"
#include "synth/random.h"
#include "synth/raycast.h"
#include "synth/spec.h"
#include "tests/test_util.h"

namespace glamr::synth {
namespace {
namespace fs = std::filesystem;

TEST(Crop, DynamicHuman36mGeometryByHand) {
  CropSpec c;  // 300 x 600, 200 px, period 120, axis x
  // t = 0: no swing; centre (500, 500) -> origin (350, 200).
  CropWindow w = OscillatingCrop(c, 0, {500, 500}, 1000, 1000);
  EXPECT_EQ(w.x0, 350);
  EXPECT_EQ(w.y0, 200);
  EXPECT_EQ(w.width, 300);
  EXPECT_EQ(w.height, 600);
  // t = 30: sin(pi/2) = 1 -> centre x 700 -> x0 550.
  w = OscillatingCrop(c, 30, {500, 500}, 1000, 1000);
  EXPECT_EQ(w.x0, 550);
  // t = 90: centre x 300 -> x0 150; t = 10: 200 sin(pi/6) = 100 -> 600 -> 450.
  EXPECT_EQ(OscillatingCrop(c, 90, {500, 500}, 1000, 1000).x0, 150);
  EXPECT_EQ(OscillatingCrop(c, 10, {500, 500}, 1000, 1000).x0, 450);
  // Rounding of the centre: 500.6 + 0 -> 501 -> 351.
  EXPECT_EQ(OscillatingCrop(c, 0, {500.6, 500}, 1000, 1000).x0, 351);
  // Clamped inside the image at both ends.
  EXPECT_EQ(OscillatingCrop(c, 30, {900, 100}, 1000, 1000).x0, 700);
  EXPECT_EQ(OscillatingCrop(c, 30, {900, 100}, 1000, 1000).y0, 0);
  EXPECT_EQ(OscillatingCrop(c, 90, {50, 990}, 1000, 1000).x0, 0);
  EXPECT_EQ(OscillatingCrop(c, 90, {50, 990}, 1000, 1000).y0, 400);
  // Vertical axis and phase.
  c.axis = "y";
  c.phase_rad = M_PI / 2;
  w = OscillatingCrop(c, 0, {500, 500}, 1000, 1000);
  EXPECT_EQ(w.x0, 350);
  EXPECT_EQ(w.y0, 400);
  c.enabled = false;
  w = OscillatingCrop(c, 30, {500, 500}, 640, 480);
  EXPECT_EQ(w.x0, 0);
  EXPECT_EQ(w.width, 640);
  EXPECT_EQ(w.height, 480);
}

TEST(Crop, IntrinsicsAndBoxFraction) {
  Eigen::Matrix3d K;
  K << 1000, 0, 499.5, 0, 1000, 499.5, 0, 0, 1;
  const CropWindow w{350, 200, 300, 600};
  const Eigen::Matrix3d Kc = CropIntrinsics(K, w);
  EXPECT_DOUBLE_EQ(Kc(0, 2), 149.5);
  EXPECT_DOUBLE_EQ(Kc(1, 2), 299.5);
  EXPECT_DOUBLE_EQ(Kc(0, 0), 1000);
  const Eigen::Matrix3d Ka = ApproximateCropIntrinsics(w);
  EXPECT_DOUBLE_EQ(Ka(0, 0), 600);
  EXPECT_DOUBLE_EQ(Ka(0, 2), 149.5);
  // The crop covers pixel centres 350..649, i.e. [349.5, 649.5).
  EXPECT_DOUBLE_EQ(BoxFractionInside({400, 300, 500, 400}, w), 1.0);
  EXPECT_DOUBLE_EQ(BoxFractionInside({599.5, 300, 699.5, 400}, w), 0.5);
  EXPECT_DOUBLE_EQ(BoxFractionInside({700, 300, 800, 400}, w), 0.0);
  EXPECT_DOUBLE_EQ(BoxFractionInside({400, 100, 500, 300}, w), 0.5 + 0.5 / 200.0);
}

TEST(Raycast, BoxOccludesWhatIsBehindItNotItsOwner) {
  OcclusionTester t;
  const render::Mesh box = render::BoxMesh({1, -0.5, 0}, {1.5, 0.5, 2});
  t.SetMesh(100, box.vertices_world, box.faces);
  const render::Mesh body = render::BoxMesh({2.8, -0.2, 0.5}, {3.2, 0.2, 1.5});
  t.SetMesh(0, body.vertices_world, body.faces);
  t.Commit();
  const Eigen::Vector3d cam(-3, 0, 1);
  EXPECT_TRUE(t.Occluded(cam, {3, 0, 1}, 0));      // behind the box
  EXPECT_FALSE(t.Occluded(cam, {0.5, 0, 1}, 0));   // in front of the box
  EXPECT_FALSE(t.Occluded(cam, {3, 0, 3}, 0));     // above it
  EXPECT_FALSE(t.Occluded({5, 0, 1}, {3, 0, 1}, 0));  // inside its own body, seen from the other side
  EXPECT_TRUE(t.Occluded({5, 0, 1}, {1.25, 0, 1}, 100));  // the body hides the box's centre
  // Moving the box out of the way updates the scene.
  const render::Mesh moved = render::BoxMesh({1, 3, 0}, {1.5, 4, 2});
  t.SetMesh(100, moved.vertices_world, moved.faces);
  t.Commit();
  EXPECT_FALSE(t.Occluded(cam, {3, 0, 1}, 0));
}

std::string WriteStandingClip(const std::string& dir, int frames) {
  MotionClip c;
  c.name = "test/standing";
  c.source = "test";
  c.licence = "CC0";
  c.skeleton = "smpl";
  c.trans = Eigen::MatrixXd::Zero(frames, 3);
  c.trans.col(2).setConstant(0.94);
  const Vec3 base = rot::QuatToAxisAngle<double>(Quat(0.5, 0.5, 0.5, 0.5));
  c.root_orient = base.transpose().replicate(frames, 1);
  c.pose_body = Eigen::MatrixXd::Zero(frames, 69);
  // Arms down so the box is narrow.
  for (int t = 0; t < frames; ++t) {
    c.pose_body(t, 3 * 15 + 2) = -1.2;  // L_shoulder (joint 16) about z
    c.pose_body(t, 3 * 16 + 2) = 1.2;   // R_shoulder
  }
  c.betas = Eigen::VectorXd::Zero(10);
  WriteClipNpz(c, dir + "/standing.npz");
  return dir + "/standing.npz";
}

SynthSpec StandingSpec(const std::string& dir, int frames, const std::string& extra = "") {
  const std::string clip = WriteStandingClip(dir, frames);
  const std::string yaml = "frames: " + std::to_string(frames) + R"(
seed: 5
people:
  - motion: clip
    clip: )" + clip + R"(
    heading_deg: 180
camera:
  type: static
  width: 640
  height: 640
  focal_px: 800
  position: [5, 0, 1.0]
  look_at: [0, 0, 0.9]
crop:
  width: 240
  height: 480
  magnitude_px: 300
  period_frames: 120
)" + extra;
  return ParseSynthSpec(yaml, "test.yaml", dir);
}

TEST(Synth, VisibilityFollowsTheCropSwing) {
  const std::string dir = test::TempDir("synth-vis");
  const Sequence s = SimulateSequence(StandingSpec(dir, 120), 0, 1);
  ASSERT_EQ(s.num_frames, 120);
  int checked = 0;
  for (int t = 0; t < 120; ++t) {
    const double sw = std::abs(std::sin(2 * M_PI * t / 120.0)) * 300;
    if (sw < 20) {
      EXPECT_TRUE(s.visible[0][t]) << t;
      ++checked;
    }
    if (sw > 200) {
      EXPECT_FALSE(s.visible[0][t]) << t;  // the window has swung away
      ++checked;
    }
    if (!s.visible[0][t]) {
      EXPECT_EQ(s.keypoints[0][t].cwiseAbs().maxCoeff(), 0.0);
      EXPECT_EQ(s.bbox[0][t].cwiseAbs().maxCoeff(), 0.0);
      EXPECT_EQ(s.est_root_cam[0][t].norm(), 0.0);
    } else {
      // Keypoints of joints inside the crop land near the projected ground truth.
      const Eigen::Vector3d X = s.joints_world[0][t].row(0).transpose();
      const Eigen::Vector3d c = s.cam_from_world[t].leftCols<3>() * X + s.cam_from_world[t].col(3);
      const Eigen::Vector3d u = s.K_crop[t] * c;
      EXPECT_LT((s.keypoints[0][t].row(0).head<2>().transpose() - u.head<2>() / u.z()).norm(), 10.0);
    }
  }
  EXPECT_GT(checked, 40);
}

TEST(Synth, OccluderInFrontHidesThePerson) {
  const std::string dir = test::TempDir("synth-occ");
  // A wall between camera (x = 5) and person (x = 0) hides everything.
  SynthSpec spec = StandingSpec(dir, 30, R"(occluders:
  - type: wall
    size: [0.2, 3.0, 2.5]
    position: [2.5, 0]
)");
  spec.crop.magnitude_px = 0;
  const Sequence hidden = SimulateSequence(spec, 0, 1);
  spec.occluders.clear();
  const Sequence seen = SimulateSequence(spec, 0, 1);
  for (int t = 0; t < 30; ++t) {
    EXPECT_TRUE(seen.visible[0][t]);
    EXPECT_FALSE(hidden.visible[0][t]);
    int vis = 0;
    for (int j = 0; j < kNumJoints; ++j) vis += hidden.joint_visible[0][t][j];
    EXPECT_EQ(vis, 0);
    for (int j = 0; j < kNumJoints; ++j) EXPECT_TRUE(hidden.joint_in_crop[0][t][j]);
  }
}

TEST(Synth, MissedDetectionsComeInBursts) {
  const std::string dir = test::TempDir("synth-miss");
  SynthSpec spec = StandingSpec(dir, 600, "detections:\n  miss_rate: 0.05\n  burst_min: 4\n  burst_max: 9\n");
  spec.crop.magnitude_px = 0;
  const Sequence s = SimulateSequence(spec, 0, 3);
  int bursts = 0;
  for (int t = 0; t < 600;) {
    if (!s.dropped[0][t]) {
      EXPECT_TRUE(s.visible[0][t]);
      ++t;
      continue;
    }
    int len = 0;
    while (t < 600 && s.dropped[0][t]) {
      EXPECT_FALSE(s.visible[0][t]);
      ++len;
      ++t;
    }
    ++bursts;
    if (t < 600) {
      EXPECT_GE(len, 4);
      EXPECT_LE(len, 18);  // two bursts may touch
    }
  }
  EXPECT_GT(bursts, 5);
}

TEST(Synth, ApproximateIntrinsicsGiveEstimatesInTheCropsVirtualCamera) {
  const std::string dir = test::TempDir("synth-virtual");
  SynthSpec exact = StandingSpec(dir, 120, "");
  exact.crop.magnitude_px = 80;  // the person stays in view while the window swings
  exact.crop.assumed_intrinsics = "exact";
  SynthSpec approx = exact;
  approx.crop.assumed_intrinsics = "approximate";
  const Sequence a = SimulateSequence(exact, 0, 1), b = SimulateSequence(approx, 0, 1);
  int checked = 0;
  double min_yaw = 1e9, max_yaw = -1e9;
  for (int t = 0; t < 120; ++t) {
    if (!a.visible[0][t]) continue;
    ASSERT_TRUE(b.visible[0][t]);
    const Eigen::Vector3d ea = a.est_root_cam[0][t], eb = b.est_root_cam[0][t];
    // Same pixel: the exact estimate through the crop camera, the approximate one through K_assumed.
    const Eigen::Vector3d ua = a.K_crop[t] * ea, ub = b.K_assumed[t] * eb;
    EXPECT_LT((ua.head<2>() / ua.z() - ub.head<2>() / ub.z()).norm(), 1e-6) << t;
    // Depth from apparent size under the assumed focal length.
    EXPECT_NEAR(eb.z(), ea.z() * b.K_assumed[t](0, 0) / b.K_crop[t](0, 0), 1e-9) << t;
    // The root orientation turns with the virtual camera: the relative rotation is the crop's look direction.
    const Eigen::Matrix3d Ra = rot::AxisAngleToMatrix<double>(a.est_root_orient_cam[0][t]);
    const Eigen::Matrix3d Rb = rot::AxisAngleToMatrix<double>(b.est_root_orient_cam[0][t]);
    const Eigen::Matrix3d Rv = Ra * Rb.transpose();
    EXPECT_LT((Rv - VirtualCropRotation(b.K_crop[t], b.K_assumed[t])).norm(), 1e-9) << t;
    const double yaw = std::atan2(Rv(0, 2), Rv(2, 2));
    min_yaw = std::min(min_yaw, yaw), max_yaw = std::max(max_yaw, yaw);
    ++checked;
  }
  EXPECT_GT(checked, 60);
  // An 80 px swing at f = 800 looks like the camera panning by about +-5.7 degrees.
  EXPECT_GT(max_yaw - min_yaw, 2 * 0.8 * std::atan(80.0 / 800.0));
}

TEST(Synth, MeasuredEstimateNoiseMatchesItsConfiguration) {
  const std::string dir = test::TempDir("synth-noise");
  SynthSpec spec = StandingSpec(dir, 1500);
  spec.crop.magnitude_px = 0;
  spec.estimates.correlation_frames = 3;
  const Sequence s = SimulateSequence(spec, 0, 9);
  ASSERT_GT(s.errors.frames, 1400);
  EXPECT_NEAR(s.errors.joint_rot_axis_deg, spec.estimates.joint_rot_deg, 0.2 * spec.estimates.joint_rot_deg);
  // The root noise is applied per axis: its geodesic RMS is sqrt(3) times the per-axis std.
  EXPECT_NEAR(s.errors.root_rot_deg / std::sqrt(3.0), spec.estimates.root_rot_deg, 0.2 * spec.estimates.root_rot_deg);
  // Depth: the person stands 5 m away, where the relative error is depth_rel (plus a little
  // from the lateral noise).
  EXPECT_NEAR(s.errors.root_depth_rel, spec.estimates.depth_rel, 0.2 * spec.estimates.depth_rel);
  // Errors of the order of a modern per-frame estimator.
  EXPECT_GT(s.errors.mpjpe_mm, 40);
  EXPECT_LT(s.errors.mpjpe_mm, 130);
  EXPECT_LT(s.errors.pa_mpjpe_mm, s.errors.mpjpe_mm);
}

TEST(Synth, SameSeedSameBytesOtherSeedOtherBytes) {
  const std::string dir = test::TempDir("synth-det");
  const SynthSpec spec = StandingSpec(dir, 60, "detections:\n  miss_rate: 0.05\n");
  fs::create_directories(dir + "/a");
  fs::create_directories(dir + "/b");
  fs::create_directories(dir + "/c");
  WriteSequenceArrays(SimulateSequence(spec, 0, 42), dir + "/a");
  WriteSequenceArrays(SimulateSequence(spec, 0, 42), dir + "/b");
  WriteSequenceArrays(SimulateSequence(spec, 0, 43), dir + "/c");
  for (const char* f : {"/gt.npz", "/obs.npz"}) EXPECT_EQ(ReadFileBytes(dir + "/a" + f), ReadFileBytes(dir + "/b" + f)) << f;
  EXPECT_NE(ReadFileBytes(dir + "/a/obs.npz"), ReadFileBytes(dir + "/c/obs.npz"));
}

TEST(Synth, ProceduralWalkStaysInItsArea) {
  const std::string dir = test::TempDir("synth-area");
  const SynthSpec spec = ParseSynthSpec(R"(frames: 300
people:
  - motion: procedural
    start: [1, 2]
    area_radius_m: 2.0
)",
                                        "a.yaml", dir);
  const Sequence s = SimulateSequence(spec, 0, 4);
  for (int t = 0; t < 300; ++t) EXPECT_LT((s.motion[0].trans.row(t).head<2>() - Eigen::RowVector2d(1, 2)).norm(), 2.0 + 1e-9) << t;
}

using test::ErrorOf;

TEST(Spec, UnknownAndIllTypedFieldsAreNamed) {
  std::string m = ErrorOf([] { ParseSynthSpec("frames: 10\npeople:\n  - motion: procedural\ncamera:\n  typ: static\n", "s.yaml", "."); });
  EXPECT_NE(m.find("s.yaml:5"), std::string::npos) << m;
  EXPECT_NE(m.find("camera.typ"), std::string::npos) << m;
  m = ErrorOf([] { ParseSynthSpec("frames: ten\npeople:\n  - motion: procedural\n", "s.yaml", "."); });
  EXPECT_NE(m.find("s.yaml:1"), std::string::npos) << m;
  EXPECT_NE(m.find("'frames'"), std::string::npos) << m;
  m = ErrorOf([] { ParseSynthSpec("people:\n  - motion: dance\n", "s.yaml", "."); });
  EXPECT_NE(m.find("people[0].motion"), std::string::npos) << m;
  m = ErrorOf([] { ParseSynthSpec("people:\n  - motion: procedural\ncrop:\n  width: 3000\n", "s.yaml", "."); });
  EXPECT_NE(m.find("larger than the image"), std::string::npos) << m;
  m = ErrorOf([] { ParseSynthSpec("frames: 10\n", "s.yaml", "."); });
  EXPECT_NE(m.find("people"), std::string::npos) << m;
  m = ErrorOf([] { ParseSynthSpec("people:\n  - motion: mocap\n", "s.yaml", "."); });
  EXPECT_NE(m.find("needs a library"), std::string::npos) << m;
  m = ErrorOf([] { ParseSynthSpec("people:\n  - motion: procedural\n    area_radius_m: 1\n    start_jitter_m: 1\n", "s.yaml", "."); });
  EXPECT_NE(m.find("start_jitter_m (1) must stay 0.1 m inside area_radius_m"), std::string::npos) << m;
  m = ErrorOf([] { ParseSynthSpec("people:\n  - motion: procedural\n    max_turn_rate_deg_s: 0\n", "s.yaml", "."); });
  EXPECT_NE(m.find("people[0].max_turn_rate_deg_s"), std::string::npos) << m;
  m = ErrorOf([] {
    ParseSynthSpec("people:\n  - motion: procedural\ncamera:\n  position: [0, 0, 1]\n  look_at: [0, 0, 1]\n", "s.yaml", ".");
  });
  EXPECT_NE(m.find("s.yaml:5: field 'camera.look_at': is the camera's position"), std::string::npos) << m;
  m = ErrorOf([] {
    ParseSynthSpec("people:\n  - motion: procedural\ncamera:\n  position: [0, 0, 5]\n  look_at: [0, 0, 0]\n", "s.yaml", ".");
  });
  EXPECT_NE(m.find("camera.look_at': lies straight above or below"), std::string::npos) << m;
}

TEST(Spec, PresetsParse) {
  for (const char* p : {"dynamic-h36m.yaml", "occluded-walk.yaml", "crowd.yaml"}) {
    const SynthSpec s = LoadSynthSpec(std::string(GLAMR_SOURCE_DIR) + "/scenes/" + p);
    EXPECT_EQ(s.frames, 300) << p;
    for (const PersonSpec& ps : s.people) {  // no library given: the committed clips
      EXPECT_EQ(ps.motion, "mocap") << p;
      EXPECT_EQ(ps.library, DefaultMotionLibrary()) << p;
    }
    const SynthSpec m = LoadSynthSpec(std::string(GLAMR_SOURCE_DIR) + "/scenes/" + p, "/some/library");
    for (const PersonSpec& ps : m.people) {
      EXPECT_EQ(ps.motion, "mocap") << p;
      EXPECT_EQ(ps.library, "/some/library") << p;
    }
  }
  // motion: procedural stays procedural.
  EXPECT_EQ(ParseSynthSpec("people:\n  - motion: procedural\n", "s.yaml", ".").people[0].motion, "procedural");
}

TEST(Spec, DefaultMotionIsTheCommittedRealClips) {
  // The embedded default library: real CMU clips of the test split, long enough for a
  // 300-frame sequence, and a sequence of the default preset is built from one of them.
  const std::vector<LibraryEntry> index = ReadLibraryIndex(DefaultMotionLibrary());
  ASSERT_GE(index.size(), 3u);
  for (const LibraryEntry& e : index) {
    EXPECT_EQ(e.licence, "CMU") << e.name;
    EXPECT_EQ(e.split, "test") << e.name;
    EXPECT_GE(e.frames, 300) << e.name;
  }
  const SynthSpec spec = LoadSynthSpec(std::string(GLAMR_SOURCE_DIR) + "/scenes/dynamic-h36m.yaml");
  const Sequence s = SimulateSequence(spec, 0, 5);
  ASSERT_EQ(s.motion_sources.size(), 1u);
  EXPECT_NE(s.motion_sources[0].find("test split"), std::string::npos) << s.motion_sources[0];
  EXPECT_EQ(s.motion_licences[0], "CMU");
  EXPECT_EQ(s.motion[0].name.rfind("embedded/", 0), 0u) << s.motion[0].name;
}

TEST(Synth, WritesCompleteResumableSequences) {
  const std::string dir = test::TempDir("synth-run");
  SynthSpec spec = StandingSpec(dir, 12);
  spec.camera.width = 320;
  spec.camera.height = 320;
  spec.crop.width = 160;
  spec.crop.height = 240;
  spec.crop.magnitude_px = 0;
  SynthOptions o;
  o.out_dir = dir + "/out";
  o.sequences = 2;
  o.quiet = true;
  const auto r1 = RunSynth(spec, o);
  ASSERT_EQ(r1.size(), 2u);
  for (const auto& r : r1) {
    EXPECT_FALSE(r.skipped);
    for (const char* f : {"gt.npz", "obs.npz", "meta.json", "video.mp4", "COMPLETE", "frames/000000.jpg", "frames/000011.jpg"})
      EXPECT_TRUE(fs::exists(fs::path(r.dir) / f)) << r.dir << "/" << f;
  }
  // Only final folders remain; a second run skips both.
  int entries = 0;
  for (const auto& e : fs::directory_iterator(o.out_dir)) entries += e.is_directory();
  EXPECT_EQ(entries, 2);
  const auto before = ReadFileBytes(r1[0].dir + "/obs.npz");
  const auto r2 = RunSynth(spec, o);
  EXPECT_TRUE(r2[0].skipped && r2[1].skipped);
  // An incomplete folder (no COMPLETE) is rebuilt, with the same bytes.
  fs::remove(fs::path(r1[0].dir) / "COMPLETE");
  const auto r3 = RunSynth(spec, o);
  EXPECT_FALSE(r3[0].skipped);
  EXPECT_TRUE(r3[1].skipped);
  EXPECT_EQ(ReadFileBytes(r1[0].dir + "/obs.npz"), before);
  const nlohmann::json meta = ReadJsonFile(r1[0].dir + "/meta.json");
  EXPECT_EQ(meta["people"][0]["licence"], "CC0");
  // Shards split the work.
  SynthOptions s0 = o, s1 = o;
  s0.out_dir = s1.out_dir = dir + "/sharded";
  s0.shard_count = s1.shard_count = 2;
  s1.shard_index = 1;
  EXPECT_EQ(RunSynth(spec, s0).size(), 1u);
  EXPECT_EQ(RunSynth(spec, s1)[0].index, 1);
}

TEST(Random, DeterministicAndRoughlyNormal) {
  Rng a(7), b(7);
  double sum = 0, sq = 0;
  for (int i = 0; i < 20000; ++i) {
    const double x = a.Normal();
    EXPECT_EQ(x, b.Normal());
    sum += x;
    sq += x * x;
  }
  EXPECT_NEAR(sum / 20000, 0.0, 0.03);
  EXPECT_NEAR(sq / 20000, 1.0, 0.04);
  EXPECT_NE(DeriveSeed(1, "a", 0), DeriveSeed(1, "a", 1));
  EXPECT_NE(DeriveSeed(1, "a", 0), DeriveSeed(1, "b", 0));
}

}  // namespace
}  // namespace glamr::synth

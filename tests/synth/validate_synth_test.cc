// Specs with non-finite or absurd numbers are errors naming line and field; synth into a folder
// made from another spec or seed refuses (naming --force) instead of keeping the old sequences.
#include <gtest/gtest.h>

#include <filesystem>
#include <unistd.h>

#include "src/core/config.h"
#include "src/core/fs.h"
#include "synth/spec.h"
#include "synth/synth.h"
#include "tests/test_util.h"

namespace glamr::synth {
namespace {
namespace fs = std::filesystem;

const char* kPeople = "people:\n  - motion: procedural\n";

std::string SpecError(const std::string& yaml) {
  return test::ErrorOf([&] { ParseSynthSpec(yaml, "s.yaml", "."); });
}

TEST(ValidateSpec, NonFiniteNumbersNameLineAndField) {
  std::string e = SpecError(std::string(kPeople) + "camera:\n  position: [.nan, 0, 1]\n");
  EXPECT_NE(e.find("s.yaml:4: field 'camera.position' element 0: nan is not a finite number"), std::string::npos) << e;
  e = SpecError(std::string(kPeople) + "camera:\n  focal_px: .inf\n");
  EXPECT_NE(e.find("s.yaml:4: field 'camera.focal_px': '.inf' is not a finite number"), std::string::npos) << e;
  e = SpecError(std::string(kPeople) + "camera:\n  look_at: [0, 1e300, 1]\n");
  EXPECT_NE(e.find("field 'camera.look_at' element 1 = 1e+300 is outside [-1e+06, 1e+06]"), std::string::npos) << e;
  e = SpecError("people:\n  - motion: procedural\n    betas: [0, .nan]\n");
  EXPECT_NE(e.find("field 'people[0].betas': nan is not a finite number"), std::string::npos) << e;
  e = SpecError(std::string(kPeople) + "occluders:\n  - type: box\n    path: [[0, 0], [.inf, 1]]\n");
  EXPECT_NE(e.find("field 'occluders[0].path': inf is not a finite number"), std::string::npos) << e;
}

TEST(ValidateSpec, AbsurdSizesAreRangeErrorsNotBadAlloc) {
  std::string e = SpecError(std::string("frames: 2000000000\n") + kPeople);
  EXPECT_NE(e.find("s.yaml:1: field 'frames': 2e+09 is more than the largest supported, 1e+06"), std::string::npos) << e;
  e = SpecError(std::string("sequences: 100000000\n") + kPeople);
  EXPECT_NE(e.find("field 'sequences'"), std::string::npos) << e;
  e = SpecError(std::string(kPeople) + "camera:\n  width: 1000000\n");
  EXPECT_NE(e.find("field 'camera.width': 1e+06 is more than the largest supported, 16384"), std::string::npos) << e;
  const std::string dir = test::TempDir("validate-spec-dir");
  EXPECT_NE(test::ErrorOf([&] { LoadSynthSpec(dir); }).find("is a folder, expected a file"), std::string::npos);
}

// Fields that took any number: a visibility threshold no person can meet (visible 0%), keypoint
// confidences outside [0, 1], negative noise, a JPEG quality of 500, betas of 500 (a 40 m person),
// 1,000 people (past 90 s and 2 GB), negative sizes and colours beyond RGB, files that do not
// exist; each with exit code 0 before. Each case names the line and the field.
TEST(ValidateSpec, FieldsOutsideTheirMeaningfulRangeNameLineAndField) {
  const std::string p = kPeople;
  struct Case {
    std::string yaml, want;
  };
  std::string crowd = "people:\n";
  for (int i = 0; i < 101; ++i) crowd += "  - motion: procedural\n";
  const std::vector<Case> cases = {
      {p + "visibility:\n  min_bbox_fraction: 2\n", "s.yaml:4: field 'visibility.min_bbox_fraction': must be in [0, 1], got 2"},
      {p + "visibility:\n  min_joints_inside: 30\n", "s.yaml:4: field 'visibility.min_joints_inside': must be in [0, 17], got 30"},
      {p + "visibility:\n  min_unoccluded_fraction: -0.5\n", "field 'visibility.min_unoccluded_fraction': must be in [0, 1], got -0.5"},
      {p + "keypoints:\n  visible_conf: 2\n", "s.yaml:4: field 'keypoints.visible_conf': must be in [0, 1], got 2"},
      {p + "keypoints:\n  occluded_conf: -1\n", "field 'keypoints.occluded_conf': must be in [0, 1], got -1"},
      {p + "keypoints:\n  noise_px: -2\n", "s.yaml:4: field 'keypoints.noise_px': must be >= 0, got -2"},
      {p + "estimates:\n  depth_rel: -0.1\n", "s.yaml:4: field 'estimates.depth_rel': must be >= 0, got -0.1"},
      {p + "estimates:\n  shape_sigma: -1\n", "field 'estimates.shape_sigma': must be >= 0, got -1"},
      {p + "output:\n  jpeg_quality: 500\n", "s.yaml:4: field 'output.jpeg_quality': must be in [1, 100], got 500"},
      {"people:\n  - motion: procedural\n    betas: [0, 500]\n",
       "s.yaml:3: field 'people[0].betas': element 1 = 500 is outside [-10, 10] (shape coefficients are in standard deviations)"},
      {"people:\n  - motion: procedural\n    speed_scale: 0\n", "s.yaml:3: field 'people[0].speed_scale': must be > 0, got 0"},
      {"people:\n  - motion: procedural\n    speed_scale: 100\n", "field 'people[0].speed_scale': 100 is more than the largest supported, 10"},
      {"people:\n  - motion: procedural\n    clip_start_frame: -5\n", "s.yaml:3: field 'people[0].clip_start_frame': must be -1"},
      {"people:\n  - motion: clip\n    clip: /nonexistent/walk.npz\n", "s.yaml:3: field 'people[0].clip': '/nonexistent/walk.npz' is not a file"},
      {"people:\n  - motion: procedural\n    body: /nonexistent/smpl.npz\n", "field 'people[0].body': '/nonexistent/smpl.npz' is not a file"},
      {crowd, "s.yaml:2: field 'people': 101 people is more than the largest supported, 100"},
      {p + "scene: /nonexistent/backdrop.gltf\n", "s.yaml:3: field 'scene': '/nonexistent/backdrop.gltf' is not a file"},
      {p + "camera:\n  fov_deg: 200\n", "s.yaml:4: field 'camera.fov_deg': must be in (0, 180) degrees"},
      {p + "camera:\n  type: orbit\n  radius_m: -3\n", "s.yaml:5: field 'camera.radius_m': must be >= 0, got -3"},
      {p + "camera:\n  type: handheld\n  shake_m: -1\n", "field 'camera.shake_m': must be >= 0, got -1"},
      {p + "occluders:\n  - type: box\n    size: [-1, 1, 1]\n", "s.yaml:5: field 'occluders[0].size': element 0 must be > 0, got -1"},
      {p + "occluders:\n  - type: pillar\n    radius_m: 0\n", "field 'occluders[0].radius_m': must be > 0, got 0"},
      {p + "occluders:\n  - type: box\n    color: [5, 0, 0]\n", "s.yaml:5: field 'occluders[0].color': element 0 must be in [0, 1] (RGB), got 5"},
      {p + "occluders:\n  - type: box\n    speed_mps: -1\n", "field 'occluders[0].speed_mps': must be >= 0, got -1"},
      {p + "occluders:\n  - type: gltf\n    file: /nonexistent/crate.gltf\n", "field 'occluders[0].file': '/nonexistent/crate.gltf' is not a file"},
  };
  for (const Case& c : cases) {
    const std::string e = SpecError(c.yaml);
    EXPECT_NE(e.find(c.want), std::string::npos) << c.yaml << "\n" << e;
  }
  // The presets are inside every range.
  for (const char* preset : {"dynamic-h36m.yaml", "occluded-walk.yaml", "crowd.yaml"})
    EXPECT_EQ(test::ErrorOf([&] { LoadSynthSpec(std::string(GLAMR_SOURCE_DIR) + "/scenes/" + preset); }), "") << preset;
}

// A small spec; EXTRA (YAML top-level fields) goes before `output:`, read as if from DIR.
SynthSpec Tiny(int frames, const std::string& extra = "", const std::string& dir = ".") {
  return ParseSynthSpec("frames: " + std::to_string(frames) + R"(
seed: 3
people:
  - motion: procedural
camera:
  width: 160
  height: 160
  focal_px: 200
crop:
  enabled: false
)" + extra + R"(output:
  frames: false
  video: false
)",
                        dir == "." ? "tiny.yaml" : dir + "/tiny.yaml", dir);
}

TEST(ValidateSynth, AnotherSpecOrSeedInTheFolderIsRefusedNamingForce) {
  const std::string dir = test::TempDir("validate-synth");
  SynthOptions o;
  o.out_dir = dir + "/bench";
  o.sequences = 3;
  o.quiet = true;
  ASSERT_EQ(RunSynth(Tiny(6), o).size(), 3u);
  const nlohmann::json meta = ReadJsonFile(dir + "/bench/seq_0000/meta.json");
  EXPECT_EQ(meta["spec_crc32"].get<std::string>().size(), 8u);
  // The same spec and seed: resumed (skipped).
  const auto again = RunSynth(Tiny(6), o);
  EXPECT_TRUE(again[0].skipped);
  // Another seed.
  SynthOptions other = o;
  other.override_seed = true;
  other.seed = 9;
  std::string e = test::ErrorOf([&] { RunSynth(Tiny(6), other); });
  EXPECT_NE(e.find("holds 3 sequence(s) made from another spec or seed than tiny.yaml with seed 9"), std::string::npos) << e;
  EXPECT_NE(e.find("--force"), std::string::npos) << e;
  // Another spec, fewer sequences: refused, then with force regenerated and the extra old
  // sequence deleted.
  SynthOptions fewer = o;
  fewer.sequences = 2;
  e = test::ErrorOf([&] { RunSynth(Tiny(8), fewer); });
  EXPECT_NE(e.find("another spec"), std::string::npos) << e;
  fewer.force = true;
  const auto r = RunSynth(Tiny(8), fewer);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_FALSE(r[0].skipped);
  EXPECT_FALSE(fs::exists(dir + "/bench/seq_0002"));
  EXPECT_EQ(ReadJsonFile(dir + "/bench/seq_0001/meta.json")["frames"], 8);
}

// An interrupted glamr synth left seq_NNNN.partial-PID folders that no later run removed.
TEST(ValidateSynth, HalfWrittenSequencesOfAnInterruptedRunAreRemoved) {
  const std::string dir = test::TempDir("validate-synth-partial");
  SynthOptions o;
  o.out_dir = dir + "/bench";
  o.sequences = 2;
  o.quiet = true;
  ASSERT_EQ(RunSynth(Tiny(4), o).size(), 2u);
  // A dead process's half-written sequences (pid 4194304 is above Linux's largest), one of a
  // complete sequence and one of a missing one; and one of a live process (this one's parent).
  for (const std::string& name : {std::string("seq_0000.partial-4194304"), std::string("seq_0001.partial-4194304"), "seq_0000.partial-" + std::to_string(::getppid())})
    fs::create_directories(dir + "/bench/" + name + "/frames");
  fs::remove_all(dir + "/bench/seq_0001");
  const auto r = RunSynth(Tiny(4), o);
  EXPECT_TRUE(r[0].skipped);
  EXPECT_FALSE(r[1].skipped);
  EXPECT_FALSE(fs::exists(dir + "/bench/seq_0000.partial-4194304"));
  EXPECT_FALSE(fs::exists(dir + "/bench/seq_0001.partial-4194304"));
  EXPECT_TRUE(fs::exists(dir + "/bench/seq_0000.partial-" + std::to_string(::getppid())));
  EXPECT_TRUE(fs::exists(dir + "/bench/seq_0001/COMPLETE"));
}

// A sequence that fails with an error (here a glTF occluder that is not JSON) left its
// seq_NNNN.partial-PID folder behind.
TEST(ValidateSynth, AFailedSequenceLeavesNoPartialFolder) {
  const std::string dir = test::TempDir("validate-synth-fail");
  AtomicWriteFile(dir + "/crate.gltf", std::string("not json\n"));
  const SynthSpec spec = Tiny(3, "occluders:\n  - type: gltf\n    file: crate.gltf\n", dir);
  SynthOptions o;
  o.out_dir = dir + "/bench";
  o.quiet = true;
  const std::string e = test::ErrorOf([&] { RunSynth(spec, o); });
  EXPECT_NE(e.find("crate.gltf"), std::string::npos) << e;
  ASSERT_TRUE(fs::exists(dir + "/bench"));
  EXPECT_TRUE(fs::is_empty(dir + "/bench")) << fs::directory_iterator(dir + "/bench")->path();
}

}  // namespace
}  // namespace glamr::synth

// Specs with non-finite or absurd numbers are errors naming line and field; synth into a folder
// made from another spec or seed refuses (naming --force) instead of keeping the old sequences.
#include <gtest/gtest.h>

#include <filesystem>

#include "src/core/config.h"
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

SynthSpec Tiny(int frames) {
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
output:
  frames: false
  video: false
)",
                        "tiny.yaml", ".");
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

}  // namespace
}  // namespace glamr::synth

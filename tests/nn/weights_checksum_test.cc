// Weights files carry the CRC-32 of their weights: flipped bytes are rejected at load instead of
// silently changing the numbers, the committed models carry one, and files from before
// checksums (the committed models of the commit before) still load, with a warning, and can be
// stamped in place without changing a single number.
#include <gtest/gtest.h>

#include <filesystem>

#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/nn/infiller.h"
#include "src/nn/nn_common.h"
#include "src/nn/trajpred.h"
#include "tests/test_util.h"

namespace glamr::nn {
namespace {
namespace fs = std::filesystem;

InfillerConfig Small() {
  InfillerConfig c;
  c.d_model = 16;
  c.heads = 2;
  c.feedforward = 16;
  c.latent = 4;
  c.encoder_layers = c.posterior_layers = c.prior_layers = c.decoder_layers = 1;
  c.mlp_hidden1 = 16;
  c.mlp_hidden2 = 8;
  return c;
}

Eigen::MatrixXd InfillOf(const Infiller& inf) {
  const int T = 40;
  Eigen::MatrixXd pose(T, 69);
  for (int t = 0; t < T; ++t)
    for (int c = 0; c < 69; ++c) pose(t, c) = 0.01 * ((t * 7 + c * 3) % 11);
  std::vector<bool> vis(T, true);
  for (int t = 12; t < 25; ++t) vis[t] = false;
  InfillOptions o;
  o.prior_mean = true;
  return Infill(inf, pose, vis, o).samples.at(0);
}

TEST(WeightsChecksum, SavedFilesCarryOneAndFlippedBytesNeverChangeTheNumbers) {
  const std::string dir = test::TempDir("weights-crc");
  const Infiller inf(Small(), 3);
  inf.Save(dir + "/w.pt", "{\"note\": \"test\"}");
  const WeightsFileInfo info = InspectWeightsFile(dir + "/w.pt");
  EXPECT_EQ(info.format, "glamr-infiller-v1");
  ASSERT_TRUE(info.has_checksum);
  EXPECT_EQ(info.checksum.size(), 8u);
  const Eigen::MatrixXd want = InfillOf(Infiller::Load(dir + "/w.pt"));
  // Flip one byte at positions spread over the file: each copy either fails to load with an
  // error naming the file, or (padding, unused header fields) gives exactly the same numbers.
  const std::vector<uint8_t> bytes = ReadFileBytes(dir + "/w.pt");
  int rejected = 0, by_checksum = 0;
  for (int k = 1; k < 64; ++k) {
    std::vector<uint8_t> b = bytes;
    b[b.size() * k / 64] ^= 0x10;
    AtomicWriteFile(dir + "/f.pt", b.data(), b.size());
    try {
      const Eigen::MatrixXd got = InfillOf(Infiller::Load(dir + "/f.pt"));
      EXPECT_EQ(got, want) << "byte " << b.size() * k / 64 << " changed the numbers without an error";
    } catch (const Error& e) {
      ++rejected;
      const std::string m = e.what();
      EXPECT_NE(m.find(dir + "/f.pt"), std::string::npos) << m;
      // Our weights checksum, or the zip entry's CRC-32 (the torch-free reader checks both).
      by_checksum += m.find("weights checksum mismatch") != std::string::npos || m.find("CRC error") != std::string::npos;
    }
  }
  EXPECT_GT(rejected, 32);
  EXPECT_GT(by_checksum, 16);  // most of the file is tensor data: a checksum is what catches it
}

TEST(WeightsChecksum, CommittedModelsCarryOne) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(std::string(GLAMR_SOURCE_DIR) + "/models")) {
    if (e.path().extension() != ".pt") continue;
    const WeightsFileInfo info = InspectWeightsFile(e.path().string());
    EXPECT_TRUE(info.has_checksum) << e.path() << " has no weights checksum: `glamr model checksum --write " << e.path().string() << "`";
    ++n;
  }
  EXPECT_GE(n, 2);
}

// The committed models as they were before checksums (git history) load with a warning, and
// stamping them keeps every prediction bit-identical.
TEST(WeightsChecksum, OldFilesStampedInPlaceKeepTheirNumbers) {
  const std::string dir = test::TempDir("weights-stamp");
  const std::string src = GLAMR_SOURCE_DIR;
  std::string out;
  // b6a2801: the last commit whose models carry no checksum.
  if (test::RunCommand("git -C " + test::ShellQuote(src) + " cat-file -e b6a2801:models/infiller.pt", &out) != 0)
    GTEST_SKIP() << "the git history with the models before checksums is not available (shallow clone?): " << out;
  ASSERT_EQ(test::RunCommand("git -C " + test::ShellQuote(src) + " show b6a2801:models/infiller.pt > " + dir + "/inf.pt", &out), 0) << out;
  ASSERT_EQ(test::RunCommand("git -C " + test::ShellQuote(src) + " show b6a2801:models/trajpred_pipeline.pt > " + dir + "/tp.pt", &out), 0)
      << out;
  EXPECT_FALSE(InspectWeightsFile(dir + "/inf.pt").has_checksum);
  const Eigen::MatrixXd inf_before = InfillOf(Infiller::Load(dir + "/inf.pt"));
  Eigen::MatrixXd pose(20, 69);
  for (int t = 0; t < 20; ++t)
    for (int c = 0; c < 69; ++c) pose(t, c) = 0.02 * ((t + c) % 7);
  TrajPredictOptions po;
  po.prior_mean = true;
  const TrajSample tp_before = PredictTrajectory(TrajPredictor::Load(dir + "/tp.pt"), pose, po).at(0);
  const std::string crc = StampWeightsFile(dir + "/inf.pt");
  EXPECT_EQ(crc.size(), 8u);
  StampWeightsFile(dir + "/tp.pt");
  EXPECT_TRUE(InspectWeightsFile(dir + "/inf.pt").has_checksum);
  EXPECT_EQ(InspectWeightsFile(dir + "/inf.pt").checksum, crc);
  EXPECT_EQ(InfillOf(Infiller::Load(dir + "/inf.pt")), inf_before);
  const TrajSample tp_after = PredictTrajectory(TrajPredictor::Load(dir + "/tp.pt"), pose, po).at(0);
  EXPECT_EQ(tp_after.trans, tp_before.trans);
  EXPECT_EQ(tp_after.root_orient, tp_before.root_orient);
  // Stamping again changes nothing.
  const std::vector<uint8_t> b = ReadFileBytes(dir + "/inf.pt");
  EXPECT_EQ(StampWeightsFile(dir + "/inf.pt"), crc);
  EXPECT_EQ(ReadFileBytes(dir + "/inf.pt"), b);
}

}  // namespace
}  // namespace glamr::nn

// The torch-free inference (weights_reader, eigen_layers, InfillerEigenNet, TrajPredEigenNet)
// against LibTorch on the committed models: the same tensors, the same forward passes and the
// same Infill / PredictTrajectory outputs; and damaged files give clear errors.
#include <gtest/gtest.h>
#include <zip.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <random>

#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/motion/procedural.h"
#include "src/nn/infiller_net.h"
#include "src/nn/nn_common.h"
#include "src/nn/nn_common_torch.h"
#include "src/nn/trajpred_net.h"
#include "src/nn/weights_reader.h"
#include "tests/test_util.h"

namespace glamr::nn {
namespace {

std::string Model(const std::string& name) { return std::string(GLAMR_SOURCE_DIR) + "/models/" + name; }

#define SKIP_IF_ABSENT(path) \
  if (!std::filesystem::exists(path)) GTEST_SKIP() << (path) << " is absent (not committed in this checkout)"

const char* const kInfillers[] = {"infiller.pt", "infiller_motion.pt", "infiller_modes.pt"};
const char* const kPredictors[] = {"trajpred.pt", "trajpred_noego.pt", "trajpred_pipeline.pt", "trajpred_run.pt"};

// The module's tensors as LibTorch's reader gives them (InputArchive, the path training uses).
template <class Net, class Config>
NamedTensors TorchTensors(const std::string& path, const std::string& format,
                          Config (*from_json)(const std::string&, const std::string&), std::string* config_text) {
  torch::serialize::InputArchive archive;
  *config_text = OpenWeightsFile(path, format, "a checkpoint", &archive);
  Net net(from_json(*config_text, path));
  ReadWeightsFileModule(archive, format, *config_text, path, net.get());
  return ModuleTensors(*net);
}

void ExpectSameTensors(const NamedTensors& a, const NamedTensors& b, const std::string& path) {
  ASSERT_EQ(a.size(), b.size()) << path;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].name, b[i].name) << path;
    EXPECT_EQ(a[i].shape, b[i].shape) << path << " " << a[i].name;
    ASSERT_EQ(a[i].data.size(), b[i].data.size()) << path << " " << a[i].name;
    EXPECT_EQ(0, std::memcmp(a[i].data.data(), b[i].data.data(), a[i].data.size() * sizeof(float))) << path << " " << a[i].name;
  }
}

float MaxDiff(const MatF& a, const MatF& b) {
  EXPECT_EQ(a.rows(), b.rows());
  EXPECT_EQ(a.cols(), b.cols());
  if (a.rows() != b.rows() || a.cols() != b.cols()) return 1e9f;
  return (a - b).cwiseAbs().maxCoeff();
}
double MaxDiff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  EXPECT_EQ(a.rows(), b.rows());
  EXPECT_EQ(a.cols(), b.cols());
  if (a.rows() != b.rows() || a.cols() != b.cols()) return 1e9;
  return (a - b).cwiseAbs().maxCoeff();
}

// A walk of the default body (procedural motion): T x 69 body pose.
Eigen::MatrixXd Walk(int frames) {
  ProceduralMotionOptions o;
  o.seed = 7;
  o.duration_s = frames / 30.0;
  o.gait = "mixed";
  Eigen::MatrixXd p = ProceduralMotion(o).pose_body;
  return p.topRows(std::min<Eigen::Index>(frames, p.rows()));
}

TEST(TorchFree, EveryTensorReadsAsTorchReadsIt) {
  torch::set_num_threads(1);
  for (const char* name : kInfillers) {
    const std::string path = Model(name);
    SKIP_IF_ABSENT(path);
    std::string config;
    const NamedTensors t = TorchTensors<InfillerNet>(path, kInfillerFormat, &InfillerConfigFromJson, &config);
    const WeightsFileContents f = ReadWeightsFileNoTorch(path);
    EXPECT_EQ(f.format, kInfillerFormat);
    EXPECT_EQ(f.config, config);
    EXPECT_TRUE(f.has_checksum) << path;
    ExpectSameTensors(f.tensors, t, path);
    VerifyWeightsFileChecksum(f, path);
    const Infiller inf = Infiller::Load(path);
    EXPECT_EQ(inf.metadata(), f.metadata);
    EXPECT_EQ(InfillerConfigToJson(inf.config()), InfillerConfigToJson(InfillerConfigFromJson(config, path)));
  }
  for (const char* name : kPredictors) {
    const std::string path = Model(name);
    SKIP_IF_ABSENT(path);
    std::string config;
    const NamedTensors t = TorchTensors<TrajPredNet>(path, kTrajPredFormat, &TrajPredConfigFromJson, &config);
    const WeightsFileContents f = ReadWeightsFileNoTorch(path);
    EXPECT_EQ(f.format, kTrajPredFormat);
    EXPECT_EQ(f.config, config);
    ExpectSameTensors(f.tensors, t, path);
    EXPECT_EQ(TrajPredictor::Load(path).metadata(), f.metadata);
  }
}

TEST(TorchFree, InfillerForwardAndInfillMatchTorch) {
  torch::set_num_threads(1);
  const Eigen::MatrixXd pose = Walk(160);
  const int T = static_cast<int>(pose.rows());
  std::vector<bool> vis(T, true);
  for (int t = 12; t < 70; ++t) vis[t] = false;
  for (int t = 100; t < 118; ++t) vis[t] = false;
  for (int t = T - 9; t < T; ++t) vis[t] = false;
  for (const char* name : kInfillers) {
    const std::string path = Model(name);
    SKIP_IF_ABSENT(path);
    const Infiller inf = Infiller::Load(path);
    InfillerNet torch_net = ToTorchNet(inf);
    const TorchInfillerBackend torch_backend(*torch_net);
    const InfillerBackend& eigen = inf.impl().net;
    const InfillerConfig& c = inf.config();
    const int W = c.window(), N = 3;

    // One window of three different inputs.
    const MatF p6 = AxisAngleRowsTo6D(pose.topRows(3 * W)).cast<float>();
    MatF x(N * W, kPose6D);
    std::vector<char> v(N * W);
    for (int n = 0; n < N; ++n) {
      x.middleRows(n * W, W) = p6.middleRows(n * W, W);
      for (int t = 0; t < W; ++t) v[n * W + t] = !(t >= 5 + 3 * n && t < 30 + n);
    }
    const InfillerMemory me = eigen.EncodeContext(x, v, N), mt = torch_backend.EncodeContext(x, v, N);
    EXPECT_EQ(me.ignored, mt.ignored);
    EXPECT_LT(MaxDiff(me.memory, mt.memory), 1e-5f) << path;
    MatF mu_e, lv_e, mu_t, lv_t;
    eigen.Prior(me, &mu_e, &lv_e);
    torch_backend.Prior(mt, &mu_t, &lv_t);
    EXPECT_LT(MaxDiff(mu_e, mu_t), 1e-5f) << path;
    EXPECT_LT(MaxDiff(lv_e, lv_t), 1e-5f) << path;
    // Decode mode 0's mean (rows n * M of a multi-mode prior).
    const int M = c.prior_modes;
    MatF z0(N, c.latent);
    for (int n = 0; n < N; ++n) z0.row(n) = mu_t.row(n * M);
    const MatF de = eigen.Decode(z0, mt), dt = torch_backend.Decode(z0, mt);
    EXPECT_LT(MaxDiff(de, dt), 1e-5f) << path;

    // The whole inference: samples, both passes, best-match blend, boundary correction.
    InfillOptions o;
    o.num_samples = 3;
    o.seed = 11;
    const InfillResult re = Infill(inf, pose, vis, o), rt = InfillWith(torch_backend, pose, vis, o);
    ASSERT_EQ(re.samples.size(), 3u);
    EXPECT_EQ(re.windows_run, rt.windows_run);
    double worst = 0;
    for (int i = 0; i < 3; ++i) worst = std::max(worst, MaxDiff(re.samples[i], rt.samples[i]));
    EXPECT_LT(worst, 1e-4) << path;
    o.prior_mean = true;
    o.bidirectional = false;
    EXPECT_LT(MaxDiff(Infill(inf, pose, vis, o).samples[0], InfillWith(torch_backend, pose, vis, o).samples[0]), 1e-4) << path;
    std::printf("%s: Infill torch-free vs torch max |diff| %.3g rad\n", name, worst);
  }
}

TEST(TorchFree, TrajPredForwardAndPredictMatchTorch) {
  torch::set_num_threads(1);
  const Eigen::MatrixXd pose = Walk(150);
  std::vector<bool> vis(pose.rows(), true);
  for (int t = 40; t < 90; ++t) vis[t] = false;
  const Eigen::MatrixXd features = TrajInputFeatures(pose);
  for (const char* name : kPredictors) {
    const std::string path = Model(name);
    SKIP_IF_ABSENT(path);
    const TrajPredictor p = TrajPredictor::Load(path);
    TrajPredNet torch_net = ToTorchNet(p);
    const TorchTrajPredBackend torch_backend(*torch_net);
    const TrajPredBackend& eigen = p.impl().net;
    Eigen::MatrixXd f(features.rows(), p.config().input_dim());
    f.leftCols(69) = features;
    if (p.config().visibility_input)
      for (Eigen::Index t = 0; t < f.rows(); ++t) f(t, 69) = vis[t] ? 1 : 0;
    const MatF ce = eigen.Context(f.cast<float>()), ct = torch_backend.Context(f.cast<float>());
    EXPECT_LT(MaxDiff(ce, ct), 1e-5f) << path;
    MatF mu_e, lv_e, mu_t, lv_t;
    eigen.Prior(ct, &mu_e, &lv_e);
    torch_backend.Prior(ct, &mu_t, &lv_t);
    EXPECT_LT(MaxDiff(mu_e, mu_t), 1e-5f) << path;
    EXPECT_LT(MaxDiff(lv_e, lv_t), 1e-5f) << path;
    const MatF z = MatF::Constant(2, p.config().latent, 0.3f);
    EXPECT_LT(MaxDiff(eigen.Decode(z, ct), torch_backend.Decode(z, ct)), 1e-5f) << path;

    TrajPredictOptions o;
    o.num_samples = 4;
    o.seed = 5;
    o.visible = vis;
    o.start_x = 1;
    o.start_heading = 0.5;
    const std::vector<TrajSample> se = PredictTrajectory(p, pose, o), st = PredictWith(torch_backend, features, o);
    ASSERT_EQ(se.size(), st.size());
    double worst = 0;
    for (size_t i = 0; i < se.size(); ++i) {
      worst = std::max(worst, MaxDiff(se[i].trans, st[i].trans));
      worst = std::max(worst, MaxDiff(se[i].root_orient, st[i].root_orient));
      worst = std::max(worst, MaxDiff(se[i].ego, st[i].ego));
    }
    EXPECT_LT(worst, 1e-4) << path;
    std::printf("%s: PredictTrajectory torch-free vs torch max |diff| %.3g\n", name, worst);
  }
}

// A fresh (seeded) network saved by torch reads back torch-free with the same outputs.
TEST(TorchFree, SavedFreshNetworksReadBack) {
  const std::string dir = test::TempDir("torch_free");
  InfillerConfig ic;
  ic.d_model = 32, ic.heads = 2, ic.feedforward = 48, ic.latent = 8, ic.mlp_hidden1 = 40, ic.mlp_hidden2 = 24;
  const Infiller a(ic, 4);
  a.Save(dir + "/i.pt", "meta");
  const Infiller b = Infiller::Load(dir + "/i.pt");
  EXPECT_EQ(b.metadata(), "meta");
  EXPECT_EQ(a.num_parameters(), b.num_parameters());
  const Eigen::MatrixXd pose = Walk(90);
  std::vector<bool> vis(pose.rows(), true);
  for (int t = 30; t < 60; ++t) vis[t] = false;
  InfillOptions o;
  o.num_samples = 2;
  EXPECT_EQ(MaxDiff(Infill(a, pose, vis, o).samples[1], Infill(b, pose, vis, o).samples[1]), 0.0);

  TrajPredConfig tc;
  tc.visibility_input = true;
  tc.lstm_hidden = 16;
  const TrajPredictor pa(tc, 2);
  pa.Save(dir + "/t.pt");
  const TrajPredictor pb = TrajPredictor::Load(dir + "/t.pt");
  EXPECT_TRUE(pb.config().visibility_input);
  EXPECT_EQ(MaxDiff(PredictTrajectory(pa, pose).at(0).trans, PredictTrajectory(pb, pose).at(0).trans), 0.0);
  EXPECT_THROW(PredictTrajectory(TrajPredictor::None(), pose), Error);
  std::filesystem::remove_all(dir);
}

// A prior of three modes: Eigen and torch agree mode by mode, each mode's tokens attend the
// context on their own (mode 0 of a three-mode net is the one-mode net with mode 0's tokens),
// sample i is drawn from mode i mod 3, the prior mean is mode 0's, and the configuration
// round-trips (a file without the field has one mode).
TEST(TorchFree, PriorModesMatchTorchAndGiveOneSampleEach) {
  torch::set_num_threads(1);
  const std::string dir = test::TempDir("torch_free_modes");
  InfillerConfig ic;
  ic.d_model = 32, ic.heads = 2, ic.feedforward = 48, ic.latent = 8, ic.mlp_hidden1 = 40, ic.mlp_hidden2 = 24;
  ic.prior_modes = 3;
  const Infiller a(ic, 4);
  a.Save(dir + "/m.pt");
  const Infiller b = Infiller::Load(dir + "/m.pt");
  EXPECT_EQ(b.config().prior_modes, 3);
  EXPECT_NE(InfillerConfigToJson(b.config()).find("\"prior_modes\":3"), std::string::npos);
  InfillerConfig one = ic;
  one.prior_modes = 1;
  EXPECT_EQ(InfillerConfigToJson(one).find("prior_modes"), std::string::npos);
  EXPECT_EQ(InfillerConfigFromJson(InfillerConfigToJson(one), "x").prior_modes, 1);
  InfillerConfig zero = ic;
  zero.prior_modes = 0;
  EXPECT_THROW(CheckInfillerConfig(zero), Error);

  InfillerNet torch_net = ToTorchNet(b);
  const TorchInfillerBackend torch_backend(*torch_net);
  const InfillerBackend& eigen = b.impl().net;
  const int W = ic.window(), N = 2, M = 3;
  const Eigen::MatrixXd pose = Walk(120);
  const MatF p6 = AxisAngleRowsTo6D(pose.topRows(2 * W)).cast<float>();
  std::vector<char> v(N * W);
  for (int n = 0; n < N; ++n)
    for (int t = 0; t < W; ++t) v[n * W + t] = !(t >= 10 + 4 * n && t < 35);
  const InfillerMemory me = eigen.EncodeContext(p6, v, N), mt = torch_backend.EncodeContext(p6, v, N);
  MatF mu_e, lv_e, mu_t, lv_t;
  eigen.Prior(me, &mu_e, &lv_e);
  torch_backend.Prior(mt, &mu_t, &lv_t);
  ASSERT_EQ(mu_e.rows(), N * M);
  EXPECT_LT(MaxDiff(mu_e, mu_t), 1e-5f);
  EXPECT_LT(MaxDiff(lv_e, lv_t), 1e-5f);
  EXPECT_GT((mu_e.row(0) - mu_e.row(1)).cwiseAbs().maxCoeff(), 1e-3f);  // the modes differ
  // One wanted mode per window (what inference runs): the Eigen net computes only that mode,
  // the torch backend picks the rows of all modes; both equal those rows.
  {
    const std::vector<int> wanted = {2, 1};
    MatF mu_p, lv_p, mu_q, lv_q;
    eigen.PriorOfModes(me, wanted, &mu_p, &lv_p);
    torch_backend.PriorOfModes(mt, wanted, &mu_q, &lv_q);
    ASSERT_EQ(mu_p.rows(), N);
    for (int n = 0; n < N; ++n) {
      EXPECT_LT((mu_p.row(n) - mu_e.row(n * M + wanted[n])).cwiseAbs().maxCoeff(), 1e-5f);
      EXPECT_LT((lv_p.row(n) - lv_e.row(n * M + wanted[n])).cwiseAbs().maxCoeff(), 1e-5f);
    }
    EXPECT_LT(MaxDiff(mu_p, mu_q), 1e-5f);
    EXPECT_LT(MaxDiff(lv_p, lv_q), 1e-5f);
    EXPECT_THROW(eigen.PriorOfModes(me, {0, 3}, &mu_p, &lv_p), Error);
    EXPECT_THROW(eigen.PriorOfModes(me, {0}, &mu_p, &lv_p), Error);
  }
  // Mode 0 alone: a one-mode net holding mode 0's tokens gives the same Gaussian.
  {
    InfillerNet single = NewInfillerNet(one, 4);
    torch::NoGradGuard g;
    for (auto& p : single->named_parameters()) {
      const torch::Tensor src = torch_net->named_parameters()[p.key()];
      p.value().copy_(p.key() == "prior_tokens" ? src.slice(1, 0, 1) : src);
    }
    const TorchInfillerBackend sb(*single);
    MatF mu1, lv1;
    sb.Prior(sb.EncodeContext(p6, v, N), &mu1, &lv1);
    ASSERT_EQ(mu1.rows(), N);
    for (int n = 0; n < N; ++n) EXPECT_LT((mu1.row(n) - mu_e.row(n * M)).cwiseAbs().maxCoeff(), 1e-5f);
  }
  // Samples at temperature 0 are their modes' means: 0, 1, 2, then mode 0 again.
  std::vector<bool> vis(pose.rows(), true);
  for (int t = 30; t < 80; ++t) vis[t] = false;
  InfillOptions o;
  o.num_samples = 4;
  o.temperature = 0;
  const InfillResult r = Infill(b, pose, vis, o);
  EXPECT_EQ(MaxDiff(r.samples[0], r.samples[3]), 0.0);
  EXPECT_GT(MaxDiff(r.samples[0], r.samples[1]), 1e-4);
  EXPECT_GT(MaxDiff(r.samples[1], r.samples[2]), 1e-4);
  InfillOptions pm = o;
  pm.prior_mean = true;
  pm.num_samples = 1;
  // Equal up to float rounding: one sample's prior runs as a smaller product than four.
  EXPECT_LT(MaxDiff(Infill(b, pose, vis, pm).samples[0], r.samples[0]), 1e-5);
  o.temperature = 1;
  EXPECT_LT(MaxDiff(Infill(b, pose, vis, o).samples[2], InfillWith(torch_backend, pose, vis, o).samples[2]), 1e-4);
  std::filesystem::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// Damaged files.

const std::string& ZipDir() {
  static const std::string dir = test::TempDir("torch_free_zip");
  return dir;
}

std::string Zipped(const std::vector<std::pair<std::string, std::string>>& entries) {
  const std::string path = ZipDir() + "/x.zip";
  std::filesystem::remove(path);
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
  EXPECT_NE(z, nullptr);
  for (const auto& [name, data] : entries) {
    zip_source_t* s = zip_source_buffer(z, data.data(), data.size(), 0);
    zip_file_add(z, name.c_str(), s, ZIP_FL_OVERWRITE);
  }
  EXPECT_EQ(zip_close(z), 0);
  return ReadFileText(path);
}

std::vector<std::pair<std::string, std::string>> Entries(const std::string& path) {
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_RDONLY, &err);
  std::vector<std::pair<std::string, std::string>> out;
  for (zip_int64_t i = 0; i < zip_get_num_entries(z, 0); ++i) {
    zip_stat_t st;
    zip_stat_index(z, i, 0, &st);
    std::string data(st.size, '\0');
    zip_file_t* f = zip_fopen_index(z, i, 0);
    zip_fread(f, data.data(), data.size());
    zip_fclose(f);
    out.emplace_back(st.name, data);
  }
  zip_discard(z);
  return out;
}

// Parses bytes; returns "" on success, else the glamr::Error's message. Any other exception or
// a crash fails the test.
std::string ParseError(const std::string& bytes) {
  try {
    const WeightsFileContents f = ParseWeightsFile(bytes.data(), bytes.size(), "damaged.pt");
    VerifyWeightsFileChecksum(f, "damaged.pt");
    return "";
  } catch (const Error& e) {
    return e.what();
  }
}

TEST(TorchFree, DamagedFilesGiveClearErrors) {
  const std::string path = Model("trajpred.pt");
  SKIP_IF_ABSENT(path);
  const std::string bytes = ReadFileText(path);
  ASSERT_EQ(ParseError(bytes), "");
  // Not a zip, truncated anywhere.
  EXPECT_NE(ParseError("hello").find("damaged.pt: not a readable weights file"), std::string::npos);
  for (size_t n = 0; n < bytes.size(); n += 4099) {
    const std::string e = ParseError(bytes.substr(0, n));
    EXPECT_EQ(e.rfind("damaged.pt: ", 0), 0u) << n << ": " << e;
  }
  // A flipped byte in a stored tensor: the zip entry's CRC (or ours) notices.
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x40;
  EXPECT_NE(ParseError(flipped), "");
  // A flipped byte in a tensor whose zip entry is rewritten consistently: our checksum notices.
  auto entries = Entries(path);
  for (auto& [name, data] : entries)
    if (name.find("/data/3") != std::string::npos) data[5] ^= 0x01;
  EXPECT_NE(ParseError(Zipped(entries)).find("weights checksum mismatch"), std::string::npos);

  // The pickle truncated or mutated anywhere (a consistent zip around it): an error naming the
  // file or a clean parse, never a crash or another exception. On a small network's file, whose
  // pickle has the same structure (every opcode of the committed files).
  TrajPredConfig small;
  small.mlp_hidden1 = small.mlp_hidden2 = small.posterior_hidden = small.dec_hidden1 = small.dec_hidden2 = 8;
  small.lstm_hidden = 4, small.latent = 2;
  const std::string small_path = test::TempDir("torch_free_small") + "/small.pt";
  TrajPredictor(small, 1).Save(small_path, "small");
  entries = Entries(small_path);
  size_t pkl = 0;
  for (size_t i = 0; i < entries.size(); ++i)
    if (entries[i].first.find("data.pkl") != std::string::npos) pkl = i;
  ASSERT_EQ(ParseError(Zipped(entries)), "");
  const std::string original = entries[pkl].second;
  for (size_t n = 0; n < original.size(); n += 5) {
    entries[pkl].second = original.substr(0, n);
    const std::string e = ParseError(Zipped(entries));
    EXPECT_EQ(e.rfind("damaged.pt: ", 0), 0u) << n << ": " << e;
  }
  std::mt19937 rng(3);
  int clean = 0;
  for (int k = 0; k < 400; ++k) {
    std::string m = original;
    for (int j = 0; j < 3; ++j) m[rng() % m.size()] = static_cast<char>(rng());
    entries[pkl].second = m;
    const std::string e = ParseError(Zipped(entries));
    if (e.empty()) ++clean;
    else EXPECT_EQ(e.rfind("damaged.pt: ", 0), 0u) << e;
  }
  EXPECT_LT(clean, 400);
  // Another dtype, a foreign call, a missing field.
  entries[pkl].second = original;
  std::string d = original;
  const size_t fs = d.find("FloatStorage");
  ASSERT_NE(fs, std::string::npos);
  d.replace(fs, 12, "DoubleStorag");  // the same length
  entries[pkl].second = d;
  EXPECT_NE(ParseError(Zipped(entries)).find("only float32"), std::string::npos) << ParseError(Zipped(entries));
  d = original;
  d.replace(d.find("_rebuild_tensor_v2"), 18, "_rebuild_tensor_v3");
  entries[pkl].second = d;
  EXPECT_NE(ParseError(Zipped(entries)).find("is not supported"), std::string::npos);
  d = original;
  d.replace(d.find("metadata"), 8, "metadatx");
  entries[pkl].second = d;
  EXPECT_NE(ParseError(Zipped(entries)).find("unknown string field 'metadatx'"), std::string::npos);
  // The loaders name the file and the tensor.
  const std::string dir = test::TempDir("torch_free_bad");
  AtomicWriteFile(dir + "/t.pt", bytes.substr(0, bytes.size() / 2));
  EXPECT_NE(test::ErrorOf([&] { TrajPredictor::Load(dir + "/t.pt"); }).find(dir + "/t.pt: "), std::string::npos);
  EXPECT_NE(test::ErrorOf([&] { Infiller::Load(path); }).find("not an infiller checkpoint"), std::string::npos);
  for (const std::string& d : {dir, ZipDir(), std::filesystem::path(small_path).parent_path().string()}) std::filesystem::remove_all(d);
}

}  // namespace
}  // namespace glamr::nn

// `glamr render result` end to end: a tiny synthetic sequence, a result.npz written from its
// ground truth, the overlay video and PNGs, and the errors for missing or mismatched input.
#include <gtest/gtest.h>

#include <filesystem>

#include "src/core/fs.h"
#include "src/core/npy.h"
#include "tests/test_util.h"

namespace glamr {
namespace {
namespace fs = std::filesystem;

constexpr const char* kTinySpec = R"YAML(
frames: 10
fps: 30
seed: 5
sequences: 1
people:
  - motion: procedural
    start: [0, 0]
    heading_deg: 90
camera:
  type: static
  width: 200
  height: 200
  focal_px: 230
  position: [5.5, 0, 1.6]
  look_at: [0, 0, 0.9]
crop:
  width: 80
  height: 160
  magnitude_px: 10
  period_frames: 10
ground: checker
)YAML";

std::string Glamr(const std::string& args, int* rc) {
  std::string out;
  *rc = test::RunCommand(test::GlamrBinary() + " " + args, &out);
  return out;
}

// Width and height from a PNG's IHDR chunk (0 x 0 when the file is not a PNG).
std::pair<int, int> PngSize(const std::string& path) {
  const std::vector<uint8_t> b = ReadFileBytes(path);
  if (b.size() < 24 || b[1] != 'P' || b[2] != 'N' || b[3] != 'G') return {0, 0};
  auto be32 = [&](size_t o) { return (b[o] << 24) | (b[o + 1] << 16) | (b[o + 2] << 8) | b[o + 3]; };
  return {be32(16), be32(20)};
}

// result.npz as `glamr run` writes it, from the sequence's ground truth (cameras and people
// exact, visibility from obs.npz); `frames` < T cuts it short.
void WriteResultFromGroundTruth(const std::string& seq, const std::string& res_dir, int frames = -1,
                                const std::string& drop = "") {
  const NpzMap gt = ReadNpz(seq + "/gt.npz");
  const NpzMap obs = ReadNpz(seq + "/obs.npz");
  const int64_t P = gt.at("trans").shape[0], T0 = gt.at("trans").shape[1];
  const int64_t T = frames > 0 ? frames : T0;
  auto per_frame = [&](const NdArray& a) {  // (P, T0, ...) -> (P, T, ...)
    NdArray o = a;
    o.shape[1] = T;
    const size_t row = a.bytes.size() / static_cast<size_t>(P * T0);
    o.bytes.clear();
    for (int64_t p = 0; p < P; ++p)
      o.bytes.insert(o.bytes.end(), a.bytes.begin() + p * T0 * row, a.bytes.begin() + (p * T0 + T) * row);
    return o;
  };
  NpzMap r;
  r["fps"] = gt.at("fps");
  for (const char* k : {"trans", "root_orient", "pose_body"}) r[k] = per_frame(gt.at(k));
  const std::vector<double> b = gt.at("betas").As<double>();
  std::vector<double> bpf;
  for (int64_t p = 0; p < P; ++p)
    for (int64_t t = 0; t < T; ++t) bpf.insert(bpf.end(), b.begin() + p * 10, b.begin() + (p + 1) * 10);
  r["betas_per_frame"] = NdArray::From<double>({P, T, 10}, bpf);
  NdArray cams = gt.at("cam_from_world");
  cams.shape[0] = T;
  cams.bytes.resize(static_cast<size_t>(T) * 16 * sizeof(double));
  r["cam_from_world"] = cams;
  r["visible_used"] = per_frame(obs.at("visible"));
  std::vector<bool> inf;
  for (uint8_t v : r["visible_used"].As<uint8_t>()) inf.push_back(v == 0);
  r["infilled"] = NdArray::From<bool>({P, T}, inf);
  if (!drop.empty()) r.erase(drop);
  WriteNpz(res_dir + "/result.npz", r);
}

class CliRenderResult : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(test::TempDir("cli-render-result"));
    AtomicWriteFile(*dir_ + "/tiny.yaml", std::string(kTinySpec));
    int rc = 0;
    const std::string out = Glamr("synth " + *dir_ + "/tiny.yaml --out " + *dir_ + "/bench --quiet", &rc);
    ASSERT_EQ(rc, 0) << out;
    WriteResultFromGroundTruth(seq(), *dir_ + "/res");
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string seq() { return *dir_ + "/bench/seq_0000"; }
  static std::string* dir_;
};
std::string* CliRenderResult::dir_ = nullptr;

TEST_F(CliRenderResult, WritesTheOverlayVideoPngsAndPoster) {
  ASSERT_TRUE(fs::exists(seq() + "/frames/000009.jpg"));
  const std::string out_dir = *dir_ + "/overlay";
  int rc = 0;
  std::string out = Glamr("render result " + *dir_ + "/res --seq " + seq() + " --out " + out_dir + " --world-size 160x120", &rc);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("10 frames, 293x160"), std::string::npos) << out;
  EXPECT_NE(out.find("ms/frame"), std::string::npos) << out;
  // Frame size: the 80 x 160 crop beside the 160 x 120 world view scaled to 160 rows (213).
  for (const char* name : {"overlay_0002.png", "overlay_0004.png", "overlay_0006.png", "poster.png"})
    EXPECT_EQ(PngSize(out_dir + "/" + name), std::make_pair(293, 160)) << name;
  EXPECT_EQ(ReadFileBytes(out_dir + "/poster.png"), ReadFileBytes(out_dir + "/overlay_0004.png"));
  EXPECT_FALSE(fs::exists(out_dir + "/overlay_0000.png"));
  ASSERT_TRUE(fs::exists(out_dir + "/overlay.mp4"));
  for (const auto& e : fs::directory_iterator(out_dir))  // nothing temporary left behind
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  if (test::RunCommand("ffprobe -version", nullptr) == 0) {
    std::string probe;
    ASSERT_EQ(test::RunCommand("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                               "stream=codec_name,width,height,nb_read_frames -of csv=p=0 " + out_dir + "/overlay.mp4",
                               &probe), 0) << probe;
    EXPECT_EQ(probe, "h264,294,160,10\n");  // the writer pads odd widths to even
  }
}

TEST_F(CliRenderResult, PngEveryMaxFramesAndFramesFromTheVideo) {
  // A copy of the sequence without frames/: the frames come from video.mp4.
  const std::string seq2 = *dir_ + "/seq_video";
  fs::create_directories(seq2);
  for (const char* f : {"gt.npz", "obs.npz", "video.mp4"}) fs::copy_file(seq() + "/" + f, seq2 + "/" + f);
  const std::string out_dir = *dir_ + "/overlay2";
  int rc = 0;
  std::string out = Glamr("render result " + *dir_ + "/res --seq " + seq2 + " --out " + out_dir +
                              " --png-every 5 --max-frames 8 --person-alpha-infilled 0.3 --no-labels",
                          &rc);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("video.mp4"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(out_dir + "/overlay_0000.png"));
  EXPECT_TRUE(fs::exists(out_dir + "/overlay_0005.png"));
  EXPECT_FALSE(fs::exists(out_dir + "/overlay_0004.png"));
  EXPECT_EQ(PngSize(out_dir + "/poster.png"), std::make_pair(80 + 213, 160));  // 640x480 scaled to 160 rows
}

TEST_F(CliRenderResult, MissingOrMismatchedInputIsAClearError) {
  int rc = 0;
  const std::string none = *dir_ + "/no-result";
  fs::create_directories(none);
  std::string out = Glamr("render result " + none + " --seq " + seq() + " --out " + *dir_ + "/bad1", &rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find(none + "/result.npz: file not found"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(*dir_ + "/bad1/overlay.mp4"));

  const std::string shorter = *dir_ + "/res-short";
  WriteResultFromGroundTruth(seq(), shorter, 7);
  out = Glamr("render result " + shorter + " --seq " + seq() + " --out " + *dir_ + "/bad2", &rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("has 7 frames"), std::string::npos) << out;
  EXPECT_NE(out.find("gt.npz has 10"), std::string::npos) << out;

  const std::string missing = *dir_ + "/res-missing";
  WriteResultFromGroundTruth(seq(), missing, -1, "visible_used");
  out = Glamr("render result " + missing + " --seq " + seq() + " --out " + *dir_ + "/bad3", &rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("result.npz: array 'visible_used' is missing"), std::string::npos) << out;

  out = Glamr("render result " + *dir_ + "/res --seq " + seq() + " --out " + *dir_ + "/bad4 --world-size 640", &rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("--world-size '640'"), std::string::npos) << out;
}

// A result whose cameras are not rigid transforms (a zero rotation, a scaled one) was drawn
// blank or distorted with exit code 0; the file, array and frame are named.
TEST_F(CliRenderResult, CamerasThatAreNotRigidTransformsAreNamed) {
  const std::string bad = *dir_ + "/res-cams";
  WriteResultFromGroundTruth(seq(), bad);
  NpzMap r = ReadNpz(bad + "/result.npz");
  std::vector<double> cams = r.at("cam_from_world").As<double>();
  for (const double scale : {0.0, 2.0}) {
    std::vector<double> c = cams;
    for (int k : {0, 1, 2, 4, 5, 6, 8, 9, 10}) c[3 * 16 + k] *= scale;  // frame 3's rotation
    r["cam_from_world"] = NdArray::From<double>(r.at("cam_from_world").shape, c);
    WriteNpz(bad + "/result.npz", r);
    int rc = 0;
    const std::string out = Glamr("render result " + bad + " --seq " + seq() + " --out " + *dir_ + "/bad-cams", &rc);
    EXPECT_EQ(rc, 1) << out;
    EXPECT_NE(out.find(bad + "/result.npz: array 'cam_from_world' frame 3: the upper-left 3 x 3 is not a rotation"), std::string::npos)
        << out;
    EXPECT_FALSE(fs::exists(*dir_ + "/bad-cams/overlay.mp4"));
  }
}

// stage4_focal_scale (stage4.optimize_focal): the result's cameras see through K scaled by it,
// so a scale of 1 draws what no scale does, another draws other pixels, and a bad one is named.
TEST_F(CliRenderResult, FocalScaleOfTheResultIsDrawnThrough) {
  auto render = [&](const std::string& name, double scale, int* rc) {
    const std::string res = *dir_ + "/res-focal-" + name;
    WriteResultFromGroundTruth(seq(), res);
    if (scale != 0) {
      NpzMap r = ReadNpz(res + "/result.npz");
      r["stage4_focal_scale"] = NdArray::From<double>({}, {scale});
      WriteNpz(res + "/result.npz", r);
    }
    const std::string out_dir = *dir_ + "/overlay-focal-" + name;
    const std::string out = Glamr("render result " + res + " --seq " + seq() + " --out " + out_dir + " --world-size 160x120", rc);
    return std::make_pair(out, out_dir + "/overlay_0004.png");
  };
  int rc = 0;
  const auto [out_none, png_none] = render("none", 0, &rc);
  ASSERT_EQ(rc, 0) << out_none;
  const auto [out_one, png_one] = render("one", 1.0, &rc);
  ASSERT_EQ(rc, 0) << out_one;
  const auto [out_big, png_big] = render("big", 1.5, &rc);
  ASSERT_EQ(rc, 0) << out_big;
  EXPECT_EQ(ReadFileBytes(png_one), ReadFileBytes(png_none));
  EXPECT_NE(ReadFileBytes(png_big), ReadFileBytes(png_none));
  const auto [out_bad, png_bad] = render("bad", -2.0, &rc);
  EXPECT_EQ(rc, 1) << out_bad;
  EXPECT_NE(out_bad.find("res-focal-bad/result.npz: stage4_focal_scale -2 must be positive"), std::string::npos) << out_bad;
}

}  // namespace
}  // namespace glamr

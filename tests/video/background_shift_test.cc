#include "src/video/background_shift.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <random>

#include "src/core/error.h"
#include "src/core/npy.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

// A textured "scene" (smoothed noise at two scales, 8 and 40 px, with a few hard-edged tiles),
// larger than the crops.
cv::Mat Scene(int rows, int cols, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  cv::Mat big(rows, cols, CV_32F, cv::Scalar(128));
  for (const int cell : {8, 40}) {
    cv::Mat noise(rows / cell + 2, cols / cell + 2, CV_32F), up;
    for (int y = 0; y < noise.rows; ++y)
      for (int x = 0; x < noise.cols; ++x) noise.at<float>(y, x) = 40 * (u(rng) - 0.5f);
    cv::resize(noise, up, cv::Size(noise.cols * cell, noise.rows * cell), 0, 0, cv::INTER_CUBIC);
    big += up(cv::Rect(0, 0, cols, rows));
  }
  for (int k = 0; k < 40; ++k) {
    const int x = static_cast<int>(u(rng) * (cols - 40)), y = static_cast<int>(u(rng) * (rows - 40));
    big(cv::Rect(x, y, 30, 30)).setTo(88 + 80 * u(rng));
  }
  cv::GaussianBlur(big, big, cv::Size(0, 0), 1.5);  // a lens's blur: no edge sharper than a rendered one
  cv::Mat out;
  big.convertTo(out, CV_8U);
  return out;
}

// The crop of `scene` whose top-left corner is at (x, y) (sub-pixel: bilinear), rows x cols.
GreyImage Crop(const cv::Mat& scene, double x, double y, int rows, int cols) {
  const cv::Mat w = (cv::Mat_<double>(2, 3) << 1, 0, -x, 0, 1, -y);
  cv::Mat c;
  cv::warpAffine(scene, c, w, cv::Size(cols, rows), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  GreyImage g;
  g.rows = rows, g.cols = cols;
  g.pixels.assign(c.datastart, c.dataend);
  return g;
}

// A crop window that swings over a static scene by whole pixels (Dynamic Human3.6M's fake
// camera), with a "person" (a bright moving block) in every frame.
struct SwingingCrop {
  cv::Mat scene = Scene(400, 700, 7);
  int T = 90, rows = 200, cols = 150;
  int unboxed_from = 0, unboxed_to = 0;  // frames whose person has no box (partly out of view, say)
  double window_x(int t) const { return std::round(250 + 120 * std::sin(2 * M_PI * t / 60.0) + 0.37 * t); }
  double window_y(int t) const { return std::round(100 + 15 * std::sin(2 * M_PI * t / 45.0)); }
  Eigen::Vector4d person(int t) const {  // in crop pixels: it walks across the crop
    const double x = 20 + 1.2 * t;
    return {x, 50, x + 40, 170};
  }
  GreyImage frame(int t) const {
    GreyImage g = Crop(scene, window_x(t), window_y(t), rows, cols);
    const Eigen::Vector4d b = person(t);
    for (int y = static_cast<int>(b[1]); y < static_cast<int>(b[3]); ++y)
      for (int x = static_cast<int>(b[0]); x < static_cast<int>(b[2]); ++x)
        if (x >= 0 && x < cols) g.pixels[static_cast<size_t>(y) * cols + x] = static_cast<unsigned char>(200 + (x + y + t) % 50);
    return g;
  }
  std::vector<std::vector<Eigen::Vector4d>> boxes() const {
    std::vector<std::vector<Eigen::Vector4d>> b(static_cast<size_t>(T));
    for (int t = 0; t < T; ++t)
      if (t < unboxed_from || t >= unboxed_to) b[t].push_back(person(t));
    return b;
  }
};

double WorstShiftError(const SwingingCrop& c, const BackgroundShift& r) {
  double worst = 0;
  for (int t = 0; t < c.T; ++t) {
    // The content moves opposite to the window.
    const double ex = r.shift_px(t, 0) + (c.window_x(t) - c.window_x(0)), ey = r.shift_px(t, 1) + (c.window_y(t) - c.window_y(0));
    worst = std::max(worst, std::hypot(ex, ey));
  }
  return worst;
}

TEST(BackgroundShift, FollowsACropWindowOverAStaticScene) {
  const SwingingCrop c;
  const BackgroundShift r = TrackBackgroundShift(c.T, c.boxes(), [&](int t) { return c.frame(t); }, BackgroundShiftOptions{});
  ASSERT_TRUE(r.ok) << r.reason;
  ASSERT_EQ(r.shift_px.rows(), c.T);
  EXPECT_EQ(r.shift_px.row(0).norm(), 0.0);
  const double worst = WorstShiftError(c, r);
  std::printf("crop window swinging 240 px: worst shift error %.3f px, %d key hand-overs, %.3f s\n", worst, r.handovers, r.seconds);
  EXPECT_LT(worst, 0.5);
  // The same bytes again (deterministic).
  const BackgroundShift again = TrackBackgroundShift(c.T, c.boxes(), [&](int t) { return c.frame(t); }, BackgroundShiftOptions{});
  EXPECT_EQ(again.shift_px, r.shift_px);
}

TEST(BackgroundShift, APersonWithoutABoxDoesNotPullTheShift) {
  SwingingCrop c;
  c.unboxed_from = 40, c.unboxed_to = 52;
  const BackgroundShift r = TrackBackgroundShift(c.T, c.boxes(), [&](int t) { return c.frame(t); }, BackgroundShiftOptions{});
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_LT(WorstShiftError(c, r), 1.0);
}

TEST(BackgroundShift, FailsWhereTheBackgroundDoesNotMoveAsOneShift) {
  const SwingingCrop c;
  // A zoom: the crop grows about its centre, resampled to the same size.
  auto zoom = [&](int t) {
    const double s = 1.0 + 0.004 * t;
    const int w = static_cast<int>(std::lround(c.cols * s)), h = static_cast<int>(std::lround(c.rows * s));
    const GreyImage big = Crop(c.scene, 300 - w / 2.0, 200 - h / 2.0, h, w);
    cv::Mat m(big.rows, big.cols, CV_8U, const_cast<unsigned char*>(big.pixels.data())), out;
    cv::resize(m, out, cv::Size(c.cols, c.rows), 0, 0, cv::INTER_AREA);
    GreyImage g;
    g.rows = c.rows, g.cols = c.cols;
    g.pixels.assign(out.datastart, out.dataend);
    return g;
  };
  const BackgroundShift z = TrackBackgroundShift(c.T, std::vector<std::vector<Eigen::Vector4d>>(c.T), zoom, BackgroundShiftOptions{});
  EXPECT_FALSE(z.ok);
  EXPECT_NE(z.reason.find("does not move as one shift"), std::string::npos) << z.reason;
  // A plain background: nothing to follow.
  auto plain = [&](int) {
    GreyImage g;
    g.rows = c.rows, g.cols = c.cols;
    g.pixels.assign(static_cast<size_t>(c.rows * c.cols), 128);
    return g;
  };
  const BackgroundShift p = TrackBackgroundShift(c.T, std::vector<std::vector<Eigen::Vector4d>>(c.T), plain, BackgroundShiftOptions{});
  EXPECT_FALSE(p.ok);
  EXPECT_NE(p.reason.find("too little texture"), std::string::npos) << p.reason;
  EXPECT_NE(p.reason.find("frames 0-1"), std::string::npos) << p.reason;
  // A person's box over the whole frame: no background left.
  std::vector<std::vector<Eigen::Vector4d>> all(static_cast<size_t>(c.T), {Eigen::Vector4d(0, 0, c.cols, c.rows)});
  const BackgroundShift b = TrackBackgroundShift(c.T, all, [&](int t) { return c.frame(t); }, BackgroundShiftOptions{});
  EXPECT_FALSE(b.ok);
  EXPECT_NE(b.reason.find("background pixels"), std::string::npos) << b.reason;
}

TEST(BackgroundShift, BadInputIsNamed) {
  const SwingingCrop c;
  auto sized = [&](int t) {
    GreyImage g = c.frame(0);
    if (t == 3) g.rows = 10, g.pixels.resize(static_cast<size_t>(10 * g.cols));
    return g;
  };
  try {
    TrackBackgroundShift(c.T, c.boxes(), sized, BackgroundShiftOptions{});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(TrackBackgroundShift(c.T, {}, [&](int t) { return c.frame(t); }, BackgroundShiftOptions{}), Error);
}

// A sequence folder as glamr synth writes it: frames/NNNNNN.png and obs.npz's bbox; or a
// video.mp4 alone.
TEST(BackgroundShift, ReadsASequenceFolder) {
  const SwingingCrop c;
  const std::string dir = test::TempDir("background-shift-seq");
  std::filesystem::create_directories(dir + "/frames");
  std::vector<double> bbox;
  for (int t = 0; t < c.T; ++t) {
    const GreyImage g = c.frame(t);
    char name[32];
    std::snprintf(name, sizeof(name), "/frames/%06d.png", t);
    cv::imwrite(dir + name, cv::Mat(g.rows, g.cols, CV_8U, const_cast<unsigned char*>(g.pixels.data())));
    const Eigen::Vector4d b = c.person(t);
    for (int k = 0; k < 4; ++k) bbox.push_back(b[k]);
  }
  NpzMap m;
  m["bbox"] = NdArray::From<double>({1, c.T, 4}, bbox);
  WriteNpz(dir + "/obs.npz", m);
  const BackgroundShift r = TrackSequenceBackground(dir, c.T, BackgroundShiftOptions{});
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_LT(WorstShiftError(c, r), 0.5);
  // Another number of frames than the observations': not ok, the folder named.
  std::filesystem::rename(dir + "/frames/000089.png", dir + "/frames.png");
  const BackgroundShift n = TrackSequenceBackground(dir, c.T, BackgroundShiftOptions{});
  EXPECT_FALSE(n.ok);
  EXPECT_NE(n.reason.find("holds 89 images for 90 frames"), std::string::npos) << n.reason;
  std::filesystem::rename(dir + "/frames.png", dir + "/frames/000089.png");
  // bbox of the wrong shape: an error naming the file and the field.
  m["bbox"] = NdArray::From<double>({1, c.T - 1, 4}, std::vector<double>(bbox.begin(), bbox.end() - 4));
  WriteNpz(dir + "/obs.npz", m);
  try {
    TrackSequenceBackground(dir, c.T, BackgroundShiftOptions{});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'bbox'"), std::string::npos) << e.what();
  }
  // video.mp4 alone (read through ffmpeg at obs.npz's image_size).
  {
    const std::string vdir = test::TempDir("background-shift-video");
    cv::VideoWriter vw(vdir + "/video.mp4", cv::VideoWriter::fourcc('m', 'p', '4', 'v'), 30, cv::Size(c.cols, c.rows), false);
    ASSERT_TRUE(vw.isOpened());
    for (int t = 0; t < c.T; ++t) {
      const GreyImage g = c.frame(t);
      vw.write(cv::Mat(g.rows, g.cols, CV_8U, const_cast<unsigned char*>(g.pixels.data())));
    }
    vw.release();
    NpzMap v;
    v["bbox"] = NdArray::From<double>({1, c.T, 4}, bbox);
    v["image_size"] = NdArray::From<int64_t>({2}, std::vector<int64_t>{c.cols, c.rows});
    WriteNpz(vdir + "/obs.npz", v);
    const BackgroundShift rv = TrackSequenceBackground(vdir, c.T, BackgroundShiftOptions{});
    ASSERT_TRUE(rv.ok) << rv.reason;
    EXPECT_LT(WorstShiftError(c, rv), 1.0);  // lossy video
  }
  // No frames at all.
  const std::string empty = test::TempDir("background-shift-empty");
  const BackgroundShift e = TrackSequenceBackground(empty, c.T, BackgroundShiftOptions{});
  EXPECT_FALSE(e.ok);
  EXPECT_NE(e.reason.find("no frames/ folder"), std::string::npos) << e.reason;
}

}  // namespace
}  // namespace glamr

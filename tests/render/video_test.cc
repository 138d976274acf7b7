#include "render/video.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "src/core/error.h"
#include "src/core/fs.h"
#include "tests/test_util.h"

namespace glamr::render {
namespace {

cv::Mat Frame(int w, int h, int t) {
  cv::Mat m(h, w, CV_8UC3, cv::Scalar(40, 80, 120));
  cv::circle(m, cv::Point(5 + 2 * t, h / 2), 6, cv::Scalar(255, 255, 255), -1);
  return m;
}

// "codec,width,height,frames" of the first video stream, from ffprobe.
std::string Probe(const std::string& path) {
  std::string out;
  const int rc = test::RunCommand("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                                  "stream=codec_name,width,height,nb_read_frames -of csv=p=0 '" + path + "'", &out);
  EXPECT_EQ(rc, 0) << out;
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

bool HaveFfprobe() { return test::RunCommand("ffprobe -version", nullptr) == 0; }

TEST(Video, Mp4IsH264WithEveryFrame) {
  if (!HaveFfprobe()) GTEST_SKIP() << "ffprobe (Debian package ffmpeg) is not installed";
  const std::string dir = test::TempDir("video");
  const std::string path = dir + "/sub/a.mp4";
  {
    Mp4Writer w(path, 30.0);
    for (int t = 0; t < 12; ++t) w.Write(Frame(63, 47, t));  // odd sizes are padded
    EXPECT_FALSE(std::filesystem::exists(path));           // only the temporary file so far
    w.Close();
    EXPECT_EQ(w.frames(), 12);
  }
  EXPECT_EQ(Probe(path), "h264,64,48,12");
  // Same frames, same bytes.
  const std::string again = dir + "/b.mp4";
  {
    Mp4Writer w2(again, 30.0);
    for (int t = 0; t < 12; ++t) w2.Write(Frame(63, 47, t));
    w2.Close();
  }
  EXPECT_EQ(ReadFileBytes(path), ReadFileBytes(again));
  // Nothing but the two videos is left behind.
  int files = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 2);
}

TEST(Video, Mp4Errors) {
  const std::string dir = test::TempDir("video-err");
  Mp4Writer w(dir + "/x.mp4", 25.0);
  w.Write(Frame(32, 32, 0));
  EXPECT_THROW(w.Write(Frame(30, 32, 1)), Error);  // size changed
  EXPECT_THROW(Mp4Writer(dir + "/y.mp4", 0.0), Error);
  Mp4Writer empty(dir + "/z.mp4", 25.0);
  EXPECT_THROW(empty.Close(), Error);
  // An abandoned writer leaves no file.
  { Mp4Writer abandoned(dir + "/gone.mp4", 25.0); abandoned.Write(Frame(32, 32, 0)); }
  EXPECT_FALSE(std::filesystem::exists(dir + "/gone.mp4"));
  Mp4Options bad;
  bad.ffmpeg = "/nonexistent/ffmpeg";
  Mp4Writer broken(dir + "/w.mp4", 25.0, bad);
  try {
    for (int t = 0; t < 50; ++t) broken.Write(Frame(320, 240, t));
    broken.Close();
    FAIL() << "a missing ffmpeg gave no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("w.mp4"), std::string::npos) << e.what();
  }
}

TEST(Video, PngSequence) {
  const std::string dir = test::TempDir("png");
  PngSequenceWriter w(dir + "/frames");
  for (int t = 0; t < 3; ++t) w.Write(Frame(20, 10, t));
  EXPECT_EQ(w.frames(), 3);
  const cv::Mat back = cv::imread(dir + "/frames/frame_00002.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(back.empty());
  cv::Mat diff;
  cv::absdiff(back, Frame(20, 10, 2), diff);
  EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0);
}

TEST(Video, LayoutsAndCaptions) {
  const cv::Mat a(100, 80, CV_8UC3, cv::Scalar(0, 0, 200)), b(50, 60, CV_8UC3, cv::Scalar(0, 200, 0));
  const cv::Mat row = SideBySide({a, b}, {"estimate", "truth"});
  EXPECT_EQ(row.rows, 100);
  EXPECT_EQ(row.cols, 80 + 120);  // b scaled to height 100
  // The caption darkens its band and writes white text.
  const cv::Vec3b corner = row.at<cv::Vec3b>(1, 1);
  EXPECT_LT(corner[2], 100);
  EXPECT_EQ(row.at<cv::Vec3b>(99, 79), cv::Vec3b(0, 0, 200));
  const cv::Mat g = Grid({a, b, a}, 2, {"1", "2", "3"});
  EXPECT_EQ(g.rows, 200);
  EXPECT_EQ(g.cols, 160);
  EXPECT_EQ(g.at<cv::Vec3b>(150, 120), cv::Vec3b(0, 0, 0));  // the empty fourth cell
  EXPECT_EQ(g.at<cv::Vec3b>(60, 120), cv::Vec3b(0, 200, 0));
  EXPECT_THROW(Grid({}, 2), Error);
  EXPECT_THROW(Grid({a}, 0), Error);
}

// Columns of `image` holding near-white (text) pixels in rows [0, rows).
std::pair<int, int> TextColumns(const cv::Mat& image, int rows) {
  int lo = image.cols, hi = -1;
  for (int y = 0; y < std::min(rows, image.rows); ++y)
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
      if (p[0] > 200 && p[1] > 200 && p[2] > 200) lo = std::min(lo, x), hi = std::max(hi, x);
    }
  return {lo, hi};
}

TEST(Video, CaptionsFitEveryWidth) {
  const std::string text = "frame 149 / 300  result camera";
  for (int rows : {240, 480, 600, 1080})
    for (int cols = 60; cols <= 1920; cols += 20) {
      const CaptionLayout L = LayoutCaption(text, cols, rows);
      ASSERT_FALSE(L.lines.empty());
      EXPECT_GE(L.scale, kMinCaptionScale);
      std::string joined;
      for (const std::string& l : L.lines) {
        int baseline = 0;
        const int w = cv::getTextSize(l, cv::FONT_HERSHEY_SIMPLEX, L.scale, L.thickness, &baseline).width;
        const bool one_word = l.find(' ') == std::string::npos;
        if (!one_word) EXPECT_LE(w + 2 * L.pad, cols) << "'" << l << "' at " << cols << "x" << rows;
        joined += (joined.empty() ? "" : " ") + l;
      }
      EXPECT_EQ(joined, L.lines.size() == 1 ? text : "frame 149 / 300 result camera") << cols << "x" << rows;
      EXPECT_LE(L.width, cols);
      if (cols >= 600) EXPECT_EQ(L.lines.size(), 1u) << cols;  // wide images: one line at full size
    }
  // Drawn: nothing white at the right edge of a narrow image (the text is not cut there), and
  // the band grows with the lines.
  for (int cols : {120, 200, 300}) {
    cv::Mat img(600, cols, CV_8UC3, cv::Scalar(128, 128, 128));
    const int band = DrawCaption(&img, text);
    const CaptionLayout L = LayoutCaption(text, cols, 600);
    EXPECT_EQ(band, L.height);
    const auto [lo, hi] = TextColumns(img, band);
    EXPECT_GE(lo, 0) << "no text drawn at width " << cols;
    EXPECT_LT(hi, cols - 2) << "text reaches the right edge at width " << cols;
    EXPECT_EQ(TextColumns(img, img.rows).second, hi) << "text below the band";
    EXPECT_EQ(img.at<cv::Vec3b>(band + 1, cols / 2), cv::Vec3b(128, 128, 128));
  }
  // A wide image keeps the old single band.
  cv::Mat wide(480, 640, CV_8UC3, cv::Scalar(128, 128, 128));
  EXPECT_EQ(DrawCaption(&wide, text), LayoutCaption(text, 640, 480).height);
  EXPECT_EQ(LayoutCaption(text, 640, 480).lines.size(), 1u);
  EXPECT_EQ(DrawCaption(&wide, ""), 0);
}

}  // namespace
}  // namespace glamr::render

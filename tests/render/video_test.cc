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

}  // namespace
}  // namespace glamr::render

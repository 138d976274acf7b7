// Writing rendered frames: H.264 MP4 through the ffmpeg program, numbered PNG files, and
// side-by-side / grid layouts with captions.
#pragma once

#include <cstdio>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace glamr::render {

struct Mp4Options {
  int crf = 20;                       // x264 quality (lower = better, 18-23 typical)
  std::string preset = "veryfast";    // x264 speed preset
  std::string ffmpeg = "ffmpeg";      // the ffmpeg binary ($GLAMR_FFMPEG overrides)
};

// Streams BGR frames (all the same size; odd sizes are padded to even) to ffmpeg/libx264,
// yuv420p, written to a temporary file renamed to `path` by Close(): a reader never sees a
// half-written video. Without Close() (e.g. an exception) the temporary file is removed.
class Mp4Writer {
 public:
  Mp4Writer(const std::string& path, double fps, const Mp4Options& options = {});
  ~Mp4Writer();
  Mp4Writer(const Mp4Writer&) = delete;
  Mp4Writer& operator=(const Mp4Writer&) = delete;
  // Throws when the frame's size differs from the first frame's or ffmpeg has failed.
  void Write(const cv::Mat& bgr);
  // Finishes the file; throws with ffmpeg's message when encoding failed.
  void Close();
  int frames() const { return frames_; }

 private:
  void Start(int width, int height);
  std::string path_, tmp_, log_;
  double fps_;
  Mp4Options options_;
  FILE* pipe_ = nullptr;
  int width_ = 0, height_ = 0, frames_ = 0;
  bool closed_ = false;
};

// Writes DIR/<prefix>00000.png, 00001, ... (each atomically).
class PngSequenceWriter {
 public:
  explicit PngSequenceWriter(std::string dir, std::string prefix = "frame_");
  void Write(const cv::Mat& bgr);
  int frames() const { return frames_; }

 private:
  std::string dir_, prefix_;
  int frames_ = 0;
};

// Writes one image as PNG (atomically); throws naming the file on failure.
void WritePng(const std::string& path, const cv::Mat& image);

// How a caption fits an image: the text at the size the image's height asks for, shrunk to
// the image's width when it is too wide, and broken at spaces into more lines when even the
// smallest readable size (kMinCaptionScale) is too wide. Every line fits `image_cols` unless
// a single word is wider than the image.
constexpr double kMinCaptionScale = 0.35;  // Hershey simplex: about 8 px capitals
struct CaptionLayout {
  std::vector<std::string> lines;
  double scale = 0;
  int thickness = 1;
  int pad = 0;     // margin around the text, pixels
  int line_h = 0;  // baseline to baseline, pixels
  int width = 0, height = 0;  // the dark band
};
CaptionLayout LayoutCaption(const std::string& text, int image_cols, int image_rows);
// Draws `text` in a dark band at the top-left of `image` (BGR), laid out by LayoutCaption.
// Returns the band's height (0 for empty text).
int DrawCaption(cv::Mat* image, const std::string& text);
// Panels scaled to the first one's height and put in a row, each with its caption (empty
// captions are skipped; `captions` may be shorter than `panels`).
cv::Mat SideBySide(const std::vector<cv::Mat>& panels, const std::vector<std::string>& captions = {});
// Panels scaled to the first one's size in a grid of `columns` columns (row-major; missing
// cells are black).
cv::Mat Grid(const std::vector<cv::Mat>& panels, int columns, const std::vector<std::string>& captions = {});

}  // namespace glamr::render

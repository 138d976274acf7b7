#include "render/video.h"

#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "src/core/error.h"
#include "src/core/fs.h"

namespace glamr::render {
namespace {

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

std::string ReadLog(const std::string& path) {
  try {
    std::string t = ReadFileText(path);
    while (!t.empty() && (t.back() == '\n' || t.back() == '\r')) t.pop_back();
    return t.empty() ? "(no message)" : t;
  } catch (const std::exception&) {
    return "(no message)";
  }
}

}  // namespace

Mp4Writer::Mp4Writer(const std::string& path, double fps, const Mp4Options& options)
    : path_(path), fps_(fps), options_(options) {
  if (!(fps > 0)) throw MakeError(path, ": video fps ", fps, " must be > 0");
  if (const char* env = std::getenv("GLAMR_FFMPEG"); env && *env) options_.ffmpeg = env;
  tmp_ = path + ".tmp-" + std::to_string(::getpid());
  log_ = tmp_ + ".log";
}

Mp4Writer::~Mp4Writer() {
  if (pipe_) ::pclose(pipe_);
  if (!closed_) {
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
  }
  std::error_code ec;
  std::filesystem::remove(log_, ec);
}

void Mp4Writer::Start(int width, int height) {
  width_ = width;
  height_ = height;
  const std::filesystem::path parent = std::filesystem::path(path_).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  // The shell's redirection and ffmpeg would fail with messages of their own (or none) in a
  // folder we may not write: find out first.
  if (FILE* probe = std::fopen(log_.c_str(), "w")) {
    std::fclose(probe);
  } else {
    throw MakeError(path_, ": cannot write into the folder '", parent.empty() ? std::string(".") : parent.string(), "': ",
                    std::strerror(errno));
  }
  // A dying ffmpeg must surface as an error from Write/Close, not kill us through SIGPIPE.
  std::signal(SIGPIPE, SIG_IGN);
  const int w = width + (width & 1), h = height + (height & 1);  // yuv420p needs even sizes
  std::ostringstream cmd;
  cmd << ShellQuote(options_.ffmpeg) << " -nostdin -y -loglevel error -f rawvideo -pix_fmt bgr24 -s " << w << "x" << h
      << " -r " << fps_ << " -i - -an -c:v libx264 -preset " << ShellQuote(options_.preset) << " -crf " << options_.crf
      << " -pix_fmt yuv420p -threads 2 -movflags +faststart -map_metadata -1 -fflags +bitexact -flags:v +bitexact"
      << " -f mp4 " << ShellQuote(tmp_) << " 2> " << ShellQuote(log_);
  pipe_ = ::popen(cmd.str().c_str(), "w");
  if (!pipe_) throw MakeError(path_, ": cannot start ffmpeg ('", options_.ffmpeg, "')");
}

void Mp4Writer::Write(const cv::Mat& bgr) {
  if (closed_) throw MakeError(path_, ": Write after Close");
  if (bgr.empty() || bgr.type() != CV_8UC3) throw MakeError(path_, ": frame ", frames_, " must be a non-empty CV_8UC3 image");
  if (!pipe_) Start(bgr.cols, bgr.rows);
  if (bgr.cols != width_ || bgr.rows != height_)
    throw MakeError(path_, ": frame ", frames_, " is ", bgr.cols, "x", bgr.rows, ", the first frame was ", width_, "x", height_);
  cv::Mat frame = bgr;
  if ((width_ & 1) || (height_ & 1))
    cv::copyMakeBorder(bgr, frame, 0, height_ & 1, 0, width_ & 1, cv::BORDER_REPLICATE);
  if (!frame.isContinuous()) frame = frame.clone();
  const size_t bytes = frame.total() * frame.elemSize();
  if (std::fwrite(frame.data, 1, bytes, pipe_) != bytes) {
    ::pclose(pipe_);
    pipe_ = nullptr;
    throw MakeError(path_, ": ffmpeg stopped reading frames: ", ReadLog(log_));
  }
  ++frames_;
}

void Mp4Writer::Close() {
  if (closed_) return;
  if (!pipe_) throw MakeError(path_, ": no frames were written");
  const int status = ::pclose(pipe_);
  pipe_ = nullptr;
  if (status != 0) throw MakeError(path_, ": ffmpeg failed (status ", status, "): ", ReadLog(log_));
  std::filesystem::rename(tmp_, path_);
  std::error_code ec;
  std::filesystem::remove(log_, ec);  // now, not in the destructor: the folder may have moved
  closed_ = true;
}

PngSequenceWriter::PngSequenceWriter(std::string dir, std::string prefix) : dir_(std::move(dir)), prefix_(std::move(prefix)) {
  std::filesystem::create_directories(dir_);
}

void PngSequenceWriter::Write(const cv::Mat& bgr) {
  char name[32];
  std::snprintf(name, sizeof(name), "%05d.png", frames_);
  WritePng((std::filesystem::path(dir_) / (prefix_ + name)).string(), bgr);
  ++frames_;
}

void WritePng(const std::string& path, const cv::Mat& image) {
  std::vector<uint8_t> bytes;
  if (image.empty() || !cv::imencode(".png", image, bytes)) throw MakeError(path, ": cannot encode the image as PNG");
  AtomicWriteFile(path, bytes.data(), bytes.size());
}

CaptionLayout LayoutCaption(const std::string& text, int image_cols, int image_rows) {
  CaptionLayout L;
  if (text.empty() || image_cols <= 0 || image_rows <= 0) return L;
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  auto thickness_for = [](double scale) { return std::max(1, static_cast<int>(std::lround(scale * 1.5))); };
  auto text_w = [&](const std::string& t, double scale) {
    int baseline = 0;
    return cv::getTextSize(t, font, scale, thickness_for(scale), &baseline).width;
  };
  const double wanted = std::max(0.4, image_rows / 720.0 * 0.8);
  L.scale = wanted;
  L.lines = {text};
  // The pad depends on the scale; two rounds settle it.
  for (int round = 0; round < 2; ++round) {
    int baseline = 0;
    const int h = cv::getTextSize("Ag", font, L.scale, thickness_for(L.scale), &baseline).height;
    const int room = image_cols - 2 * std::max(3, h / 3);
    const int w = text_w(text, L.scale);
    if (w > room) L.scale = std::max(kMinCaptionScale, std::min(wanted, L.scale * room / std::max(1, w)));
  }
  L.thickness = thickness_for(L.scale);
  int baseline = 0;
  const int text_h = cv::getTextSize("Ag", font, L.scale, L.thickness, &baseline).height;
  L.pad = std::max(3, text_h / 3);
  L.line_h = text_h + baseline + L.pad / 2;
  const int room = image_cols - 2 * L.pad;
  if (text_w(text, L.scale) > room) {
    // Greedy line breaks at spaces (runs of spaces separate words).
    L.lines.clear();
    std::vector<std::string> words;
    for (size_t p = 0; p < text.size();) {
      const size_t q = text.find(' ', p);
      if (q != p) words.push_back(text.substr(p, q == std::string::npos ? std::string::npos : q - p));
      if (q == std::string::npos) break;
      p = q + 1;
    }
    std::string line;
    for (const std::string& w : words) {
      const std::string joined = line.empty() ? w : line + " " + w;
      if (!line.empty() && text_w(joined, L.scale) > room) {
        L.lines.push_back(line);
        line = w;
      } else {
        line = joined;
      }
    }
    if (!line.empty()) L.lines.push_back(line);
  }
  int widest = 0;
  for (const std::string& l : L.lines) widest = std::max(widest, text_w(l, L.scale));
  L.width = std::min(image_cols, widest + 2 * L.pad);
  L.height = std::min(image_rows, static_cast<int>(L.lines.size()) * L.line_h - L.pad / 2 + 2 * L.pad);
  return L;
}

int DrawCaption(cv::Mat* image, const std::string& text) {
  if (text.empty() || image->empty()) return 0;
  const CaptionLayout L = LayoutCaption(text, image->cols, image->rows);
  cv::Mat roi = (*image)(cv::Rect(0, 0, L.width, L.height));
  roi.convertTo(roi, -1, 0.35, 0);  // darken rather than cover what is underneath
  int baseline = 0;
  const int text_h = cv::getTextSize("Ag", cv::FONT_HERSHEY_SIMPLEX, L.scale, L.thickness, &baseline).height;
  for (size_t i = 0; i < L.lines.size(); ++i)
    cv::putText(*image, L.lines[i], cv::Point(L.pad, L.pad + text_h + static_cast<int>(i) * L.line_h), cv::FONT_HERSHEY_SIMPLEX,
                L.scale, cv::Scalar(255, 255, 255), L.thickness, cv::LINE_AA);
  return L.height;
}

namespace {
cv::Mat AsBgr(const cv::Mat& m) {
  if (m.type() == CV_8UC3) return m;
  cv::Mat out;
  if (m.type() == CV_8UC1) cv::cvtColor(m, out, cv::COLOR_GRAY2BGR);
  else if (m.type() == CV_8UC4) cv::cvtColor(m, out, cv::COLOR_BGRA2BGR);
  else throw MakeError("layout: panel type ", m.type(), " is not an 8-bit image");
  return out;
}
}  // namespace

cv::Mat SideBySide(const std::vector<cv::Mat>& panels, const std::vector<std::string>& captions) {
  if (panels.empty()) throw Error("SideBySide: no panels");
  const int h = panels[0].rows;
  std::vector<cv::Mat> row;
  for (size_t i = 0; i < panels.size(); ++i) {
    if (panels[i].empty()) throw MakeError("SideBySide: panel ", i, " is empty");
    cv::Mat p = AsBgr(panels[i]);
    if (p.rows != h) {
      const int w = std::max(1, static_cast<int>(std::lround(double(p.cols) * h / p.rows)));
      cv::resize(p, p, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    } else {
      p = p.clone();
    }
    if (i < captions.size()) DrawCaption(&p, captions[i]);
    row.push_back(p);
  }
  cv::Mat out;
  cv::hconcat(row, out);
  return out;
}

cv::Mat Grid(const std::vector<cv::Mat>& panels, int columns, const std::vector<std::string>& captions) {
  if (panels.empty()) throw Error("Grid: no panels");
  if (columns <= 0) throw MakeError("Grid: columns ", columns, " must be > 0");
  const cv::Size cell = panels[0].size();
  const int cols = std::min<int>(columns, static_cast<int>(panels.size()));
  const int rows = (static_cast<int>(panels.size()) + cols - 1) / cols;
  cv::Mat out(rows * cell.height, cols * cell.width, CV_8UC3, cv::Scalar(0, 0, 0));
  for (size_t i = 0; i < panels.size(); ++i) {
    if (panels[i].empty()) throw MakeError("Grid: panel ", i, " is empty");
    cv::Mat p = AsBgr(panels[i]);
    if (p.size() != cell) cv::resize(p, p, cell, 0, 0, cv::INTER_AREA);
    else p = p.clone();
    if (i < captions.size()) DrawCaption(&p, captions[i]);
    const int r = static_cast<int>(i) / cols, c = static_cast<int>(i) % cols;
    p.copyTo(out(cv::Rect(c * cell.width, r * cell.height, cell.width, cell.height)));
  }
  return out;
}

}  // namespace glamr::render

#include "src/video/background_shift.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stb_image.h>

#include "src/core/error.h"
#include "src/core/npy.h"

namespace glamr {
namespace {

namespace fs = std::filesystem;

bool ValidBox(const Eigen::Vector4d& b) { return b.allFinite() && b[2] > b[0] && b[3] > b[1]; }

cv::Mat AsMat(const GreyImage& g) {
  return cv::Mat(g.rows, g.cols, CV_8UC1, const_cast<unsigned char*>(g.pixels.data()));
}

// The background's pixels in a frame: inside the border band, outside the grown boxes
// (at a pyramid level of `scale` times the frame's size).
cv::Mat CornerMask(int rows, int cols, const std::vector<Eigen::Vector4d>& a, const std::vector<Eigen::Vector4d>& b,
                   const BackgroundShiftOptions& o, double scale) {
  cv::Mat m(rows, cols, CV_8UC1, cv::Scalar(0));
  const int bd = static_cast<int>(std::ceil(std::max(0, o.border_px) * scale));
  if (rows > 2 * bd && cols > 2 * bd) m(cv::Rect(bd, bd, cols - 2 * bd, rows - 2 * bd)).setTo(255);
  for (const auto* boxes : {&a, &b})
    for (const Eigen::Vector4d& bx : *boxes) {
      if (!ValidBox(bx)) continue;
      const int x0 = std::clamp(static_cast<int>(std::floor((bx[0] - o.person_margin_px) * scale)), 0, cols);
      const int y0 = std::clamp(static_cast<int>(std::floor((bx[1] - o.person_margin_px) * scale)), 0, rows);
      const int x1 = std::clamp(static_cast<int>(std::ceil((bx[2] + o.person_margin_px) * scale)), 0, cols);
      const int y1 = std::clamp(static_cast<int>(std::ceil((bx[3] + o.person_margin_px) * scale)), 0, rows);
      if (x1 > x0 && y1 > y0) m(cv::Rect(x0, y0, x1 - x0, y1 - y0)).setTo(0);
    }
  return m;
}


}  // namespace

namespace {

// One frame's image pyramid (float grey) with the gradients of every level.
struct Pyramid {
  std::vector<cv::Mat> img, gx, gy;
};

Pyramid BuildPyramid(const GreyImage& g, int levels, int finest) {
  Pyramid p;
  cv::Mat f;
  AsMat(g).convertTo(f, CV_32F);
  p.img.push_back(f);
  for (int l = 1; l < levels; ++l) {
    cv::Mat x;
    cv::pyrDown(p.img.back(), x);
    p.img.push_back(x);
  }
  p.gx.resize(p.img.size()), p.gy.resize(p.img.size());
  for (size_t l = static_cast<size_t>(finest); l < p.img.size(); ++l) {  // the levels below finest are not tracked on
    cv::Sobel(p.img[l], p.gx[l], CV_32F, 1, 0, 3, 1.0 / 8);
    cv::Sobel(p.img[l], p.gy[l], CV_32F, 0, 1, 3, 1.0 / 8);
  }
  return p;
}

// A person's box on every frame: where it has none (hidden, or partly out of the view, and
// still on the image), the nearest frame's within hold_frames, grown by hold_growth_px a frame.
std::vector<Eigen::Vector4d> HeldBoxes(const std::vector<Eigen::Vector4d>& b, const BackgroundShiftOptions& o) {
  const int T = static_cast<int>(b.size());
  std::vector<Eigen::Vector4d> out(b);
  for (int t = 0; t < T; ++t) {
    if (ValidBox(b[t])) continue;
    for (int k = 1; k <= o.hold_frames; ++k) {
      const int src = t - k >= 0 && ValidBox(b[t - k]) ? t - k : t + k < T && ValidBox(b[t + k]) ? t + k : -1;
      if (src < 0) continue;
      const double g = o.hold_growth_px * k;
      out[t] = b[src] + Eigen::Vector4d(-g, -g, g, g);
      break;
    }
  }
  return out;
}

}  // namespace

BackgroundShift TrackBackgroundShift(int T, const std::vector<std::vector<Eigen::Vector4d>>& boxes,
                                     const std::function<GreyImage(int)>& frame, const BackgroundShiftOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  if (T < 1) throw MakeError("TrackBackgroundShift: ", T, " frames");
  if (static_cast<int>(boxes.size()) != T) throw MakeError("TrackBackgroundShift: boxes for ", boxes.size(), " of ", T, " frames");
  if (o.pyramid_levels < 1 || o.finest_level < 0 || o.finest_level >= o.pyramid_levels)
    throw MakeError("TrackBackgroundShift: pyramid levels ", o.pyramid_levels, ", finest level ", o.finest_level,
                    " (need 0 <= finest < levels)");
  BackgroundShift r;
  r.shift_px = Eigen::MatrixXd::Zero(T, 2);
  auto check = [](const GreyImage& g, int t, const GreyImage* first) {
    if (g.rows <= 0 || g.cols <= 0 || g.pixels.size() != static_cast<size_t>(g.rows) * g.cols)
      throw MakeError("TrackBackgroundShift: frame ", t, " is empty or not rows x cols bytes");
    if (first && (g.rows != first->rows || g.cols != first->cols))
      throw MakeError("TrackBackgroundShift: frame ", t, " is ", g.cols, " x ", g.rows, ", frame 0 ", first->cols, " x ", first->rows);
  };
  const GreyImage first = frame(0);
  check(first, 0, nullptr);
  const int levels = o.pyramid_levels;
  auto fail = [&](const std::string& why) {
    r.reason = why;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    return r;
  };
  struct Fit {
    Eigen::Vector2d d = Eigen::Vector2d::Zero();
    double rms = 0, inlier_fraction = 0, texture = 0;
    int pixels = 0;  // background pixels (full resolution, about)
  };
  // Lucas-Kanade for one translation of the whole background of A into B (inverse
  // compositional: A's gradients serve every iteration), coarse to fine from d0, Huber weights
  // on the coarse levels (they converge from afar) and Tukey's at the finest (what moves
  // otherwise, a person without a box, has no say).
  auto align = [&](const Pyramid& A, const Pyramid& B, int ka, int kb, const Eigen::Vector2d& d0) {
    Fit f;
    // B's boxes where they fall in A (B's pixel q shows A's q - d), at the starting guess.
    std::vector<Eigen::Vector4d> moved = boxes[kb];
    for (Eigen::Vector4d& b : moved) b -= Eigen::Vector4d(d0.x(), d0.y(), d0.x(), d0.y());
    std::vector<cv::Mat> pm(static_cast<size_t>(levels));
    for (int l = o.finest_level; l < levels; ++l) pm[l] = CornerMask(A.img[l].rows, A.img[l].cols, boxes[ka], moved, o, 1.0 / (1 << l));
    {  // enough texture in both directions at the finest level (no aperture problem)
      const int l = o.finest_level;
      double sxx = 0, syy = 0, sxy = 0;
      int n = 0;
      for (int y = 0; y < pm[l].rows; ++y) {
        const unsigned char* m = pm[l].ptr<unsigned char>(y);
        const float *px = A.gx[l].ptr<float>(y), *py = A.gy[l].ptr<float>(y);
        for (int x = 0; x < pm[l].cols; ++x)
          if (m[x]) sxx += px[x] * px[x], syy += py[x] * py[x], sxy += px[x] * py[x], ++n;
      }
      sxx /= std::max(n, 1), syy /= std::max(n, 1), sxy /= std::max(n, 1);
      const double tr = sxx + syy, det = sxx * syy - sxy * sxy;
      f.texture = 0.5 * (tr - std::sqrt(std::max(0.0, tr * tr - 4 * det)));
      f.pixels = n << (2 * l);
      if (f.pixels < o.min_background_pixels || f.texture < o.min_texture) return f;
    }
    Eigen::Vector2d d = d0;
    {  // A search of whole pixels about the guess at the coarsest level, on a truncated cost
       // (what moves otherwise costs the same wherever it lands): a start that a fast pan or
       // a person without a box cannot throw.
      const int l = levels - 1;
      const double sc = 1.0 / (1 << l);
      const cv::Mat &I = A.img[l], &J = B.img[l], &M = pm[l];
      const int R = static_cast<int>(std::ceil(o.search_px * sc));
      const int cx = static_cast<int>(std::lround(d.x() * sc)), cy = static_cast<int>(std::lround(d.y() * sc));
      const double c2 = o.tukey_grey * o.tukey_grey;
      double best = std::numeric_limits<double>::infinity();
      for (int oy = cy - R; oy <= cy + R; ++oy)
        for (int ox = cx - R; ox <= cx + R; ++ox) {
          double cost = 0;
          int n = 0;
          for (int y = std::max(0, -oy); y < std::min(I.rows, J.rows - oy); ++y) {
            const unsigned char* m = M.ptr<unsigned char>(y);
            const float *a = I.ptr<float>(y), *b = J.ptr<float>(y + oy);
            for (int x = std::max(0, -ox); x < std::min(I.cols, J.cols - ox); ++x)
              if (m[x]) {
                const double e = b[x + ox] - a[x];
                cost += std::min(e * e, c2), ++n;
              }
          }
          if (n < 16) continue;
          // Ties (and a near-empty overlap's luck) go to the guess: a small pull toward it.
          cost = cost / n + 1e-3 * c2 * (std::abs(ox - cx) + std::abs(oy - cy)) / std::max(R, 1);
          if (cost < best) best = cost, d = Eigen::Vector2d(ox, oy) / sc;
        }
    }
    for (int l = levels - 1; l >= o.finest_level; --l) {
      const double sc = 1.0 / (1 << l);
      const cv::Mat &I = A.img[l], &J = B.img[l], &M = pm[l];
      const int bd = static_cast<int>(std::ceil(std::max(0, o.border_px) * sc));
      Eigen::Vector2d dl = d * sc;
      for (int it = 0; it < o.max_iterations; ++it) {
        // B sampled at x + dl: one bilinear weighting for every pixel (a shift), only where it
        // lands inside B's border band.
        const double fxd = std::floor(dl.x()), fyd = std::floor(dl.y());
        const int ix = static_cast<int>(fxd), iy = static_cast<int>(fyd);
        const float ax = static_cast<float>(dl.x() - fxd), ay = static_cast<float>(dl.y() - fyd);
        const float w00 = (1 - ax) * (1 - ay), w01 = ax * (1 - ay), w10 = (1 - ax) * ay, w11 = ax * ay;
        const int ya = std::max(0, bd - iy), yb = std::min(I.rows, J.rows - 1 - bd - iy);
        const int xa = std::max(0, bd - ix), xb = std::min(I.cols, J.cols - 1 - bd - ix);
        double h00 = 0, h01 = 0, h11 = 0, g0 = 0, g1 = 0, se = 0, sw = 0;
        int n = 0, n_in = 0;
        for (int y = ya; y < yb; ++y) {
          const unsigned char* m = M.ptr<unsigned char>(y);
          const float *ta = I.ptr<float>(y), *px = A.gx[l].ptr<float>(y), *py = A.gy[l].ptr<float>(y);
          const float *b0 = J.ptr<float>(y + iy), *b1 = J.ptr<float>(y + iy + 1);
          for (int x = xa; x < xb; ++x) {
            if (!m[x]) continue;
            const int x0 = x + ix, x1 = x + ix + 1;
            const double e = w00 * b0[x0] + w01 * b0[x1] + w10 * b1[x0] + w11 * b1[x1] - ta[x], ae = std::abs(e);
            double wt;
            if (l > o.finest_level) {
              wt = ae <= o.huber_grey ? 1.0 : o.huber_grey / ae;
            } else {
              const double q = ae / o.tukey_grey;
              wt = q < 1 ? (1 - q * q) * (1 - q * q) : 0.0;
            }
            const double u = px[x], v = py[x];
            h00 += wt * u * u, h01 += wt * u * v, h11 += wt * v * v;
            g0 += wt * u * e, g1 += wt * v * e;
            se += wt * e * e, sw += wt, ++n, n_in += ae <= o.huber_grey;
          }
        }
        const double det = h00 * h11 - h01 * h01;
        if (n < 16 || !(det > 1e-12)) {
          if (l > o.finest_level) break;  // too little overlap at a coarse level: go on from finer ones
          f.inlier_fraction = 0;          // none at the finest: no fit
          return f;
        }
        const Eigen::Vector2d step((h11 * g0 - h01 * g1) / det, (-h01 * g0 + h00 * g1) / det);
        dl -= step;
        f.rms = std::sqrt(se / std::max(sw, 1e-12));
        f.inlier_fraction = static_cast<double>(n_in) / n;
        if (step.norm() < o.min_step_px) break;
      }
      d = dl / sc;
    }
    f.d = d;
    return f;
  };
  // Each frame is aligned with a key frame, so that errors add up only from key to key, and a
  // background that moves as one shift only from frame to frame (the parallax of a camera that
  // travels grows with the baseline) fails. A frame becomes the key when it is key_frames on or
  // shifted by key_shift_fraction of the image; a frame the key no longer fits well is aligned
  // with the frame before it instead, which becomes the key when it fits better.
  Pyramid pkey = BuildPyramid(first, levels, o.finest_level), pprev = pkey;
  int key = 0;
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();
  for (int t = 1; t < T; ++t) {
    const GreyImage cur = frame(t);
    check(cur, t, &first);
    Pyramid pcur = BuildPyramid(cur, levels, o.finest_level);
    Fit f = align(pkey, pcur, key, t, (r.shift_px.row(t - 1) - r.shift_px.row(key)).transpose() + velocity);
    r.key_inlier_fraction.push_back(f.inlier_fraction);
    if (key < t - 1 && f.inlier_fraction < o.rekey_inlier_fraction) {
      // The frame before as the key, if it fits better (it shares more of the view, but a
      // person without a box in both frames may fool it).
      ++r.handovers;
      const Fit g = align(pprev, pcur, t - 1, t, velocity);
      if (g.inlier_fraction > f.inlier_fraction) {  // the shift below is then relative to t - 1
        f = g;
        key = t - 1;
        pkey = pprev;
      }
    }
    const std::string pair = "frames " + std::to_string(key) + "-" + std::to_string(t);
    r.texture.push_back(f.texture);
    if (f.pixels < o.min_background_pixels)
      return fail(pair + ": about " + std::to_string(f.pixels) + " background pixels outside the people's boxes (at least " +
                  std::to_string(o.min_background_pixels) + ")");
    if (f.texture < o.min_texture)
      return fail(pair + ": the background has too little texture to follow (structure " + std::to_string(f.texture) +
                  ", at least " + std::to_string(o.min_texture) + ")");
    r.residual_grey.push_back(f.rms);
    r.inlier_fraction.push_back(f.inlier_fraction);
    if (f.inlier_fraction < o.min_inlier_fraction || f.rms > o.max_residual_grey) {
      std::ostringstream why;
      why << pair << ": the background does not move as one shift (" << 100 * f.inlier_fraction << " % of its pixels within "
          << o.huber_grey << " grey levels, at least " << 100 * o.min_inlier_fraction << " %; weighted RMS " << f.rms
          << ", at most " << o.max_residual_grey << "; a camera that travels, zooms or rolls?)";
      return fail(why.str());
    }
    r.shift_px.row(t) = r.shift_px.row(key) + f.d.transpose();
    velocity = (r.shift_px.row(t) - r.shift_px.row(t - 1)).transpose();
    pprev = std::move(pcur);
    if (f.d.norm() > o.key_shift_fraction * std::min(first.rows, first.cols) || t - key >= o.key_frames) {
      key = t;
      pkey = pprev;
    }
  }
  // A frame the key no longer fits is rare when the background moves as one shift (a person
  // without a box); with the parallax of a camera that travels, every key soon stops fitting.
  if (r.handovers > o.max_handover_fraction * (T - 1)) {
    std::ostringstream why;
    why << "the background does not move as one shift: on " << r.handovers << " of " << T - 1 << " frames the key frame fitted under "
        << 100 * o.rekey_inlier_fraction << " % of its pixels (at most " << 100 * o.max_handover_fraction
        << " % of the frames may; a camera that travels, zooms or rolls?)";
    return fail(why.str());
  }
  r.ok = true;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return r;
}

BackgroundShift TrackSequenceBackground(const std::string& seq_dir, int T, const BackgroundShiftOptions& o) {
  BackgroundShift none;
  const fs::path dir(seq_dir), obs_path = dir / "obs.npz";
  // The people's boxes.
  std::vector<std::vector<Eigen::Vector4d>> boxes(static_cast<size_t>(std::max(T, 0)));
  if (fs::exists(obs_path)) {
    NpzReader rd(obs_path.string());
    if (rd.Has("bbox")) {
      const NdArray a = rd.Get("bbox");
      if (a.shape.size() != 3 || a.shape[1] != T || a.shape[2] != 4)
        throw MakeError(obs_path.string(), ": field 'bbox' is ", a.ShapeString(), ", expected (P, ", T, ", 4)");
      const std::vector<double> v = a.As<double>();
      for (int64_t p = 0; p < a.shape[0]; ++p) {
        std::vector<Eigen::Vector4d> b(static_cast<size_t>(T));
        for (int t = 0; t < T; ++t) {
          const size_t k = (static_cast<size_t>(p) * T + t) * 4;
          b[t] = Eigen::Vector4d(v[k], v[k + 1], v[k + 2], v[k + 3]);
        }
        const std::vector<Eigen::Vector4d> held = HeldBoxes(b, o);
        for (int t = 0; t < T; ++t) boxes[t].push_back(held[t]);
      }
    }
  }
  // The frames: frames/ (sorted file names), else video.mp4. Decoded with stb_image and, for
  // the video, the ffmpeg program, so that glamr run loads no image or video library of its
  // own (OpenCV's imgcodecs and videoio cost a process 0.14 s of loading).
  std::vector<std::string> files;
  if (fs::is_directory(dir / "frames")) {
    for (const auto& e : fs::directory_iterator(dir / "frames")) {
      std::string ext = e.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
      if (e.is_regular_file() && (ext == ".jpg" || ext == ".png" || ext == ".jpeg")) files.push_back(e.path().string());
    }
    std::sort(files.begin(), files.end());
    if (static_cast<int>(files.size()) != T) {
      none.reason = (dir / "frames").string() + " holds " + std::to_string(files.size()) + " images for " + std::to_string(T) + " frames";
      return none;
    }
    auto read = [&](int t) {
      const std::string& f = files[static_cast<size_t>(t)];
      int w = 0, h = 0, n = 0;
      unsigned char* px = stbi_load(f.c_str(), &w, &h, &n, 1);
      if (!px) throw MakeError(f, ": cannot be read as an image (", stbi_failure_reason(), ")");
      GreyImage g;
      g.rows = h, g.cols = w;
      g.pixels.assign(px, px + static_cast<size_t>(w) * h);
      stbi_image_free(px);
      return g;
    };
    return TrackBackgroundShift(T, boxes, read, o);
  }
  const fs::path video = dir / "video.mp4";
  if (!fs::exists(video)) {
    none.reason = seq_dir + " has no frames/ folder and no video.mp4";
    return none;
  }
  // The video through ffmpeg as raw grey frames of obs.npz's image_size.
  int W = 0, H = 0;
  if (fs::exists(obs_path)) {
    NpzReader rd(obs_path.string());
    if (rd.Has("image_size")) {
      const std::vector<int64_t> sz = rd.Get("image_size").As<int64_t>();
      if (sz.size() == 2) W = static_cast<int>(sz[0]), H = static_cast<int>(sz[1]);
    }
  }
  if (W <= 0 || H <= 0 || W > 100000 || H > 100000) {
    none.reason = video.string() + ": obs.npz gives no image_size to read it with";
    return none;
  }
  std::string quoted;
  for (char c : video.string()) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  const std::string cmd = "ffmpeg -nostdin -v error -i '" + quoted + "' -f rawvideo -pix_fmt gray - 2>/dev/null";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) throw MakeError(video.string(), ": cannot start ffmpeg to read it");
  int next = 0;
  auto read = [&](int t) {
    GreyImage g;
    g.rows = H, g.cols = W;
    g.pixels.resize(static_cast<size_t>(W) * H);
    if (t != next || std::fread(g.pixels.data(), 1, g.pixels.size(), pipe) != g.pixels.size())
      throw MakeError(video.string(), ": frame ", t, " could not be decoded (ffmpeg missing, or fewer frames than obs.npz's ", T, ")");
    ++next;
    return g;
  };
  BackgroundShift r;
  try {
    r = TrackBackgroundShift(T, boxes, read, o);
  } catch (...) {
    pclose(pipe);
    throw;
  }
  pclose(pipe);
  return r;
}

}  // namespace glamr

#include "synth/geometry.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "render/camera.h"
#include "src/core/error.h"
#include "src/core/rotation.h"
#include "synth/random.h"

namespace glamr::synth {

Eigen::Matrix3d FullIntrinsics(const CameraSpec& s) {
  const double f = s.fov_deg > 0 ? render::FocalFromVerticalFov(s.fov_deg, s.height) : s.focal_px;
  return render::CenteredIntrinsics(f, s.width, s.height);
}

namespace {

// A smooth random signal in [-1, 1]-ish: a sum of three sinusoids near `hz` with random phases.
struct Shake {
  double freq[3], phase[3], amp[3];
  explicit Shake(Rng& r, double hz) {
    for (int i = 0; i < 3; ++i) {
      freq[i] = hz * r.Uniform(0.5, 1.6);
      phase[i] = r.Uniform(0, 2 * M_PI);
      amp[i] = r.Uniform(0.4, 1.0);
    }
    const double norm = std::sqrt((amp[0] * amp[0] + amp[1] * amp[1] + amp[2] * amp[2]) / 2.0);
    for (double& a : amp) a /= norm;  // unit standard deviation
  }
  double At(double t) const {
    double v = 0;
    for (int i = 0; i < 3; ++i) v += amp[i] * std::sin(2 * M_PI * freq[i] * t + phase[i]);
    return v;
  }
};

}  // namespace

std::vector<Mat34> CameraPath(const CameraSpec& s, int frames, double fps, const std::vector<Eigen::Vector3d>& track,
                              uint64_t seed) {
  std::vector<Mat34> out(static_cast<size_t>(frames));
  if (s.type == "static") {
    const Mat34 m = render::LookAt(s.position, s.look_at);
    std::fill(out.begin(), out.end(), m);
  } else if (s.type == "orbit") {
    const Eigen::Vector3d d = s.position - s.look_at;
    const double r = s.radius_m > 0 ? s.radius_m : std::hypot(d.x(), d.y());
    const double a0 = std::atan2(d.y(), d.x());
    for (int t = 0; t < frames; ++t) {
      const double a = a0 + s.orbit_deg_s * M_PI / 180.0 * t / fps;
      const Eigen::Vector3d eye(s.look_at.x() + r * std::cos(a), s.look_at.y() + r * std::sin(a), s.position.z());
      out[t] = render::LookAt(eye, s.look_at);
    }
  } else if (s.type == "handheld") {
    Rng rng(seed);
    std::vector<Shake> sh;
    for (int i = 0; i < 6; ++i) sh.emplace_back(rng, s.shake_hz);
    const Mat34 base = render::LookAt(s.position, s.look_at);
    for (int t = 0; t < frames; ++t) {
      const double time = t / fps;
      const Vec3 aa(sh[0].At(time), sh[1].At(time), sh[2].At(time));
      const Eigen::Matrix3d dR = rot::AxisAngleToMatrix<double>(aa * (s.shake_deg * M_PI / 180.0));
      const Eigen::Vector3d dc(sh[3].At(time), sh[4].At(time), sh[5].At(time));
      // Perturb in the camera frame: rotate the view, move the centre.
      const Eigen::Matrix3d R = dR * base.leftCols<3>();
      const Eigen::Vector3d c = -base.leftCols<3>().transpose() * base.col(3) + s.shake_m * dc;
      out[t].leftCols<3>() = R;
      out[t].col(3) = -R * c;
    }
  } else if (s.type == "pan") {
    if (static_cast<int>(track.size()) < frames) throw Error("pan camera: no track for every frame");
    Eigen::Vector3d aim = track[0];
    const double a = s.track_lag_s > 0 ? 1.0 - std::exp(-1.0 / (fps * s.track_lag_s)) : 1.0;
    for (int t = 0; t < frames; ++t) {
      aim += a * (track[t] - aim);
      out[t] = render::LookAt(s.position, aim);
    }
  } else {
    throw MakeError("camera type '", s.type, "' is unknown");
  }
  return out;
}

CropWindow OscillatingCrop(const CropSpec& s, int t, const Eigen::Vector2d& c, int W, int H) {
  if (!s.enabled) return {0, 0, W, H};
  const double swing = s.magnitude_px * std::sin(2 * M_PI * t / s.period_frames + s.phase_rad);
  double cx = c.x(), cy = c.y();
  (s.axis == "y" ? cy : cx) += swing;
  CropWindow w;
  w.width = s.width;
  w.height = s.height;
  // Round the centre, then the window's origin; clamp it inside the image.
  const long icx = std::lround(std::isfinite(cx) ? cx : W / 2.0), icy = std::lround(std::isfinite(cy) ? cy : H / 2.0);
  w.x0 = static_cast<int>(std::clamp<long>(icx - s.width / 2, 0, W - s.width));
  w.y0 = static_cast<int>(std::clamp<long>(icy - s.height / 2, 0, H - s.height));
  return w;
}

Eigen::Matrix3d CropIntrinsics(const Eigen::Matrix3d& K, const CropWindow& c) {
  Eigen::Matrix3d k = K;
  k(0, 2) -= c.x0;
  k(1, 2) -= c.y0;
  return k;
}

Eigen::Matrix3d ApproximateCropIntrinsics(const CropWindow& c) {
  return render::CenteredIntrinsics(std::max(c.width, c.height), c.width, c.height);
}

Eigen::Matrix3d VirtualCropRotation(const Eigen::Matrix3d& K_crop, const Eigen::Matrix3d& K_assumed) {
  const Eigen::Vector3d z = (K_crop.inverse() * Eigen::Vector3d(K_assumed(0, 2), K_assumed(1, 2), 1.0)).normalized();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z).normalized();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

double BoxFractionInside(const Eigen::Vector4d& b, const CropWindow& c) {
  const double area = std::max(0.0, b[2] - b[0]) * std::max(0.0, b[3] - b[1]);
  if (!(area > 0)) return 0.0;
  const double ix = std::max(0.0, std::min(b[2], c.x0 + c.width - 0.5) - std::max(b[0], c.x0 - 0.5));
  const double iy = std::max(0.0, std::min(b[3], c.y0 + c.height - 0.5) - std::max(b[1], c.y0 - 0.5));
  return ix * iy / area;
}

}  // namespace glamr::synth

#include "render/camera.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "src/core/error.h"

namespace glamr::render {

Eigen::Vector2d ProjectToPixel(const Camera& camera, const Eigen::Vector3d& x_world) {
  const Eigen::Vector3d x = camera.R() * x_world + camera.t();
  if (x.z() <= 0) return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  const Eigen::Vector3d p = camera.K * (x / x.z());
  return p.head<2>();
}

Eigen::Matrix3d CenteredIntrinsics(double f_px, int width, int height) {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  K(0, 0) = K(1, 1) = f_px;
  K(0, 2) = 0.5 * (width - 1);
  K(1, 2) = 0.5 * (height - 1);
  return K;
}

double FocalFromVerticalFov(double fov_deg, int height) {
  if (!(fov_deg > 0 && fov_deg < 180)) throw MakeError("vertical field of view ", fov_deg, " deg is outside (0, 180)");
  return 0.5 * height / std::tan(0.5 * fov_deg * M_PI / 180.0);
}

Eigen::Matrix<double, 3, 4> LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up_world) {
  const Eigen::Vector3d fwd = target - eye;
  if (fwd.norm() < 1e-12) throw Error("LookAt: eye and target coincide");
  const Eigen::Vector3d z = fwd.normalized();
  const Eigen::Vector3d xr = z.cross(up_world);
  if (xr.norm() < 1e-9 * up_world.norm()) throw Error("LookAt: the view direction is parallel to the up vector");
  const Eigen::Vector3d x = xr.normalized();
  const Eigen::Vector3d y = z.cross(x);  // image down
  Eigen::Matrix<double, 3, 4> cam_from_world;
  cam_from_world.row(0) << x.transpose(), -x.dot(eye);
  cam_from_world.row(1) << y.transpose(), -y.dot(eye);
  cam_from_world.row(2) << z.transpose(), -z.dot(eye);
  return cam_from_world;
}

std::vector<Camera> FollowCameraPath(const std::vector<Eigen::Vector3d>& targets, const Eigen::Matrix3d& K, int width,
                                     int height, const FollowCameraOptions& o) {
  if (!(o.fps > 0)) throw MakeError("FollowCameraPath: fps ", o.fps, " must be > 0");
  const int n = static_cast<int>(targets.size());
  const int half = std::max(0, static_cast<int>(std::lround(0.5 * o.smoothing_s * o.fps)));
  const double az = o.azimuth_deg * M_PI / 180.0;
  const Eigen::Vector3d offset(o.distance_m * std::cos(az), o.distance_m * std::sin(az), o.height_m);
  std::vector<Camera> cams(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    // Centred moving average, the window shrunk symmetrically at the ends so it stays centred.
    const int h = std::min({half, i, n - 1 - i});
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    for (int j = i - h; j <= i + h; ++j) s += targets[static_cast<size_t>(j)];
    s /= (2 * h + 1);
    Camera& c = cams[static_cast<size_t>(i)];
    c.K = K;
    c.width = width;
    c.height = height;
    c.cam_from_world = LookAt(s + offset, s);
  }
  return cams;
}

}  // namespace glamr::render

// Pinhole cameras in OpenCV's convention for the renderer: intrinsics K, world-to-camera
// extrinsics [R|t] (x_cam = R x_world + t; camera x right, y down, z forward), image size.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "src/body/body_model.h"

namespace glamr::render {

using glamr::RowMatX3d;
using glamr::RowMatX3i;

struct Camera {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 3, 4> cam_from_world = Eigen::Matrix<double, 3, 4>::Identity();
  int width = 0, height = 0;
  // Clip planes in metres along camera z; 0 = chosen from the scene's extent.
  double near_m = 0.0, far_m = 0.0;

  Eigen::Matrix3d R() const { return cam_from_world.leftCols<3>(); }
  Eigen::Vector3d t() const { return cam_from_world.col(3); }
  Eigen::Vector3d center_world() const { return -R().transpose() * t(); }
};

// Pixel (u, v) of a world point (OpenCV: u = fx x/z + s y/z + cx); z <= 0 gives NaN.
Eigen::Vector2d ProjectToPixel(const Camera& camera, const Eigen::Vector3d& x_world);

// K with focal length f (pixels) and the principal point at the image centre
// ((w - 1) / 2, (h - 1) / 2 in OpenCV's pixel-centre convention).
Eigen::Matrix3d CenteredIntrinsics(double f_px, int width, int height);
// Focal length giving a vertical field of view of `fov_deg` over `height` pixels.
double FocalFromVerticalFov(double fov_deg, int height);

// cam_from_world of a camera at `eye` looking at `target`, with `up_world` pointing up in the
// image (default world z). Throws when eye == target or the view is parallel to up.
Eigen::Matrix<double, 3, 4> LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                                   const Eigen::Vector3d& up_world = Eigen::Vector3d::UnitZ());

// A camera that follows a moving point (e.g. a pelvis) at a fixed offset in the world, so the
// ground moves under it and the motion's direction stays readable.
struct FollowCameraOptions {
  double distance_m = 4.5;      // horizontal distance to the target
  double height_m = 1.0;        // camera height above the smoothed target
  double azimuth_deg = -60.0;   // direction from the target to the camera, about world z (0 = +x)
  double smoothing_s = 0.5;     // centred moving average of the target (removes bounce)
  double fps = 30.0;
};
// One camera per target position, all with intrinsics K and the given size.
std::vector<Camera> FollowCameraPath(const std::vector<Eigen::Vector3d>& targets_world, const Eigen::Matrix3d& K,
                                     int width, int height, const FollowCameraOptions& options = {});

}  // namespace glamr::render

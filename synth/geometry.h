// Cameras and crop windows of a benchmark sequence: the moving full-frame camera per frame and
// the oscillating crop window that fakes a moving camera (Dynamic Human3.6M's recipe).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "synth/spec.h"

namespace glamr::synth {

using Mat34 = Eigen::Matrix<double, 3, 4>;

// Intrinsics of the full image: focal from focal_px (or fov_deg), principal point at the
// image centre in OpenCV's pixel-centre convention.
Eigen::Matrix3d FullIntrinsics(const CameraSpec& spec);

// cam_from_world per frame. `track_world` gives, per frame, the point a "pan" camera follows
// (ignored by the other types); `seed` drives the hand-held shake.
std::vector<Mat34> CameraPath(const CameraSpec& spec, int frames, double fps,
                              const std::vector<Eigen::Vector3d>& track_world, uint64_t seed);

// A crop window in full-image pixels: columns x0 .. x0 + width - 1, rows y0 .. y0 + height - 1.
struct CropWindow {
  int x0 = 0, y0 = 0, width = 0, height = 0;
};

// The window of frame t: its centre is the target's box centre plus
// magnitude * sin(2 pi t / period + phase) along the axis, rounded, then the window is
// clamped inside the image. A disabled crop is the whole image.
CropWindow OscillatingCrop(const CropSpec& spec, int t, const Eigen::Vector2d& box_center_px, int image_width,
                           int image_height);

// Intrinsics of the crop camera: K_full with the principal point moved by the crop's origin.
Eigen::Matrix3d CropIntrinsics(const Eigen::Matrix3d& K_full, const CropWindow& crop);
// What Dynamic Human3.6M stores instead: f = the larger crop side, principal point at the
// crop's centre.
Eigen::Matrix3d ApproximateCropIntrinsics(const CropWindow& crop);
// Orientation (columns = its axes in the true camera frame) of the virtual camera an estimator
// implies when it is given a crop with K_assumed: optical axis through the crop pixel at
// K_assumed's principal point, x axis kept horizontal in the true camera (no roll).
Eigen::Matrix3d VirtualCropRotation(const Eigen::Matrix3d& K_crop, const Eigen::Matrix3d& K_assumed);

// Fraction of the box (x0, y0, x1, y1) inside the crop window's pixel area.
double BoxFractionInside(const Eigen::Vector4d& box, const CropWindow& crop);

}  // namespace glamr::synth

// Overlays of a recovered result (GLAMR's result.npz, or any per-person SMPL parameters and
// per-frame cameras) for videos: the estimated meshes drawn over the benchmark frames with the
// method's camera, and a world view of ground truth and estimate with both camera paths.
//
// Plain data in, BGR images out: reading result.npz / gt.npz is the caller's job (the CLI's
// `glamr render result`, docs/rendering.md "Result overlays").
#pragma once

#include <Eigen/Core>
#include <cstdio>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "render/camera.h"
#include "render/renderer.h"
#include "src/body/body_model.h"

namespace glamr::render {

using Mat34 = Eigen::Matrix<double, 3, 4>;

// One person's motion in SMPL's parameters, in the world frame (z up).
struct BodyMotion {
  Eigen::MatrixXd trans;        // T x 3, SMPL translation (what BodyPoser::Pose takes)
  Eigen::MatrixXd root_orient;  // T x 3, world root orientation, axis-angle
  Eigen::MatrixXd pose_body;    // T x 69, joints 1..23, axis-angle
  // T x B (one shape per frame) or 1 x B (one for all frames); B may be 0 (mean shape) and
  // is zero-padded up to the model's number of shape directions.
  Eigen::MatrixXd betas;

  int num_frames() const { return static_cast<int>(trans.rows()); }
};

// Poses a BodyMotion frame by frame, rebuilding the shaped body only when the frame's betas
// differ from the previous frame's.
class MotionPoser {
 public:
  MotionPoser(const BodyModel& model, const BodyMotion& motion);
  void Pose(int t, RowMatX3d* vertices);

 private:
  const BodyModel& model_;
  const BodyMotion& motion_;
  std::unique_ptr<BodyPoser> poser_;
  Eigen::VectorXd betas_;
};

// Everything one overlay video shows. P people, T frames.
struct ResultViewData {
  std::vector<BodyMotion> estimate;             // P: the recovered people
  std::vector<BodyMotion> ground_truth;         // P, or empty (no grey meshes)
  std::vector<Mat34> est_cam_from_world;        // T: the method's cameras
  std::vector<Mat34> gt_cam_from_world;         // T, or empty (no ground-truth camera path)
  std::vector<Eigen::Matrix3d> K;               // T: intrinsics the method assumed (overlay camera)
  int image_width = 0, image_height = 0;        // frame (crop) size
  // P x T: drawn opaque where visible, with `infilled_alpha` where infilled (and not visible),
  // not drawn on the frame otherwise. The world view draws every frame.
  std::vector<std::vector<bool>> visible, infilled;
};

struct ResultViewOptions {
  const BodyModel* model = nullptr;       // nullptr: DefaultBodyModel()
  double infilled_alpha = 0.45;
  int world_width = 640, world_height = 480;
  double world_fov_deg = 45.0;            // vertical field of view of the world view
  double world_azimuth_deg = -60.0;       // from the scene to the world camera, about z (0 = +x)
  double world_elevation_deg = 35.0;      // looking down by this much
  double world_margin = 0.08;             // fraction of the image kept free at each border
  Eigen::Vector3d gt_color_rgb{0.62, 0.62, 0.64};
  cv::Scalar est_camera_bgr{200, 40, 190};  // result camera path and marker (magenta)
  cv::Scalar gt_camera_bgr{40, 40, 40};     // ground-truth camera path and marker (near black)
  bool labels = true;                     // frame index, visible/infilled per person, legend
};

// The fixed world-view camera: looks at the points from (azimuth, elevation) and is as close
// as possible while every point projects inside the image less `margin` at each border.
// Throws on an empty point set or sizes <= 0.
Camera FramingCamera(const std::vector<Eigen::Vector3d>& points_world, int width, int height, double fov_deg,
                     double azimuth_deg, double elevation_deg, double margin = 0.08);

// The part of the segment a-b in front of the camera (camera z >= near_m) in pixels; false
// when none of it is. The pixels may lie outside the image (cv::line clips them).
bool ProjectSegment(const Camera& camera, const Eigen::Vector3d& a_world, const Eigen::Vector3d& b_world,
                    Eigen::Vector2d* a_px, Eigen::Vector2d* b_px, double near_m = 0.05);
// A 3D polyline drawn with cv::line (anti-aliased), clipped at the camera's near plane.
void DrawPolyline3d(cv::Mat* image, const Camera& camera, const std::vector<Eigen::Vector3d>& points_world,
                    const cv::Scalar& bgr, int thickness = 2);
// A camera drawn as a small frustum: centre to the four image corners at distance `size_m`
// along its optical axis, plus the image rectangle and a tick marking its top edge.
void DrawCameraFrustum(cv::Mat* image, const Camera& view, const Mat34& cam_from_world, const Eigen::Matrix3d& K,
                       int width, int height, double size_m, const cv::Scalar& bgr, int thickness = 2);

// Renders the frames of a ResultViewData. Checks every size in the constructor (glamr::Error
// naming the field). The world camera is computed once, from all people (estimate and ground
// truth) and both camera paths over the whole sequence.
class ResultViewRenderer {
 public:
  ResultViewRenderer(Renderer* renderer, const ResultViewData& data, const ResultViewOptions& options = {});

  int num_people() const { return static_cast<int>(data_.estimate.size()); }
  int num_frames() const { return static_cast<int>(data_.est_cam_from_world.size()); }
  const Camera& world_camera() const { return world_camera_; }
  // The method's camera at frame t (K, cam_from_world, frame size).
  Camera OverlayCamera(int t) const;

  // Estimated meshes over `frame_bgr` (resized to the frame size when it differs; empty = grey).
  cv::Mat OverlayPanel(int t, const cv::Mat& frame_bgr);
  // Ground grid, grey ground-truth and coloured estimated meshes, camera paths and markers.
  cv::Mat WorldPanel(int t);
  // OverlayPanel | WorldPanel (the world panel scaled to the frame's height).
  cv::Mat ComposeFrame(int t, const cv::Mat& frame_bgr);

 private:
  void PoseAll(int t);

  Renderer* renderer_;
  const ResultViewData& data_;
  ResultViewOptions options_;
  const BodyModel* model_;
  std::vector<std::unique_ptr<MotionPoser>> est_posers_, gt_posers_;
  std::vector<RowMatX3d> est_vertices_, gt_vertices_;
  int posed_frame_ = -1;
  Camera world_camera_;
  std::vector<Eigen::Vector3d> est_centres_, gt_centres_;
  double frustum_size_m_ = 0.3;
  Scene overlay_scene_, world_scene_;
  FrameBuffers overlay_fb_, world_fb_;  // kept between frames (no reallocation)
};

// Frames of a benchmark sequence: SEQ/frames/NNNNNN.{jpg,png} when the folder exists,
// otherwise SEQ/video.mp4 decoded by the ffmpeg program ($GLAMR_FFMPEG overrides), in order.
class SequenceFrameReader {
 public:
  // width/height: the frame size (gt.npz/obs.npz image_size), checked against every frame.
  SequenceFrameReader(const std::string& seq_dir, int width, int height);
  ~SequenceFrameReader();
  SequenceFrameReader(const SequenceFrameReader&) = delete;
  SequenceFrameReader& operator=(const SequenceFrameReader&) = delete;
  // Frame t (calls must go 0, 1, 2, ...); throws naming the file when it is missing or unreadable.
  cv::Mat Read(int t);
  const std::string& source() const { return source_; }  // the folder or the video

 private:
  std::string dir_, source_;
  int width_, height_, next_ = 0;
  FILE* pipe_ = nullptr;
};

}  // namespace glamr::render

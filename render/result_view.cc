#include "render/result_view.h"

#include <signal.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "render/video.h"
#include "src/body/default_body.h"
#include "src/core/error.h"

namespace glamr::render {
namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// MotionPoser

MotionPoser::MotionPoser(const BodyModel& model, const BodyMotion& motion) : model_(model), motion_(motion) {}

void MotionPoser::Pose(int t, RowMatX3d* vertices) {
  const int B = model_.num_betas();
  Eigen::VectorXd b = Eigen::VectorXd::Zero(B);
  if (motion_.betas.rows() > 0) {
    const int row = motion_.betas.rows() == 1 ? 0 : t;
    const int n = std::min<int>(B, static_cast<int>(motion_.betas.cols()));
    b.head(n) = motion_.betas.row(row).head(n).transpose();
  }
  if (!poser_ || b != betas_) {
    poser_ = std::make_unique<BodyPoser>(model_, b);
    betas_ = b;
  }
  JointMat pose;
  pose.row(0) = motion_.root_orient.row(t);
  for (int j = 1; j < kNumJoints; ++j) pose.row(j) = motion_.pose_body.block<1, 3>(t, 3 * (j - 1));
  poser_->Pose(pose, motion_.trans.row(t).transpose(), vertices);
}

// ---------------------------------------------------------------------------------------------
// Cameras and 3D lines

Camera FramingCamera(const std::vector<Eigen::Vector3d>& points, int width, int height, double fov_deg,
                     double azimuth_deg, double elevation_deg, double margin) {
  if (points.empty()) throw Error("FramingCamera: no points to frame");
  if (width <= 0 || height <= 0) throw MakeError("FramingCamera: image size ", width, "x", height, " must be > 0");
  if (!(margin >= 0 && margin < 0.45)) throw MakeError("FramingCamera: margin ", margin, " must be in [0, 0.45)");
  if (!(elevation_deg > -89.5 && elevation_deg < 89.5))
    throw MakeError("FramingCamera: elevation ", elevation_deg, " deg must be within (-89.5, 89.5)");
  Camera cam;
  cam.width = width;
  cam.height = height;
  cam.K = CenteredIntrinsics(FocalFromVerticalFov(fov_deg, height), width, height);
  const double az = azimuth_deg * M_PI / 180.0, el = elevation_deg * M_PI / 180.0;
  const Eigen::Vector3d to_eye(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  Eigen::Vector3d lo = points[0], hi = points[0];
  for (const Eigen::Vector3d& p : points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  Eigen::Vector3d target = 0.5 * (lo + hi);
  const Eigen::Matrix3d R = LookAt(target + to_eye, target).leftCols<3>();  // orientation only
  const double fx = cam.K(0, 0), fy = cam.K(1, 1);
  const double half_w = 0.5 * width * (1.0 - 2.0 * margin), half_h = 0.5 * height * (1.0 - 2.0 * margin);
  const double min_depth = 0.3;
  double d = 1.0;
  // Distance along the axis so that every point fits, then recentre the projected box; the
  // last pass only refits the distance.
  for (int pass = 0; pass < 4; ++pass) {
    d = 0.0;
    for (const Eigen::Vector3d& p : points) {
      const Eigen::Vector3d q = R * (p - target);  // camera axes, origin at the target
      d = std::max({d, fx * std::abs(q.x()) / half_w - q.z(), fy * std::abs(q.y()) / half_h - q.z(), min_depth - q.z()});
    }
    if (pass == 3) break;
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    for (const Eigen::Vector3d& p : points) {
      const Eigen::Vector3d q = R * (p - target);
      const double z = q.z() + d;
      umin = std::min(umin, q.x() / z), umax = std::max(umax, q.x() / z);
      vmin = std::min(vmin, q.y() / z), vmax = std::max(vmax, q.y() / z);
    }
    // Move the target across the view by the box centre's offset at the target's depth.
    const Eigen::Vector3d shift = R.transpose() * Eigen::Vector3d(0.5 * (umin + umax) * d, 0.5 * (vmin + vmax) * d, 0.0);
    target += shift;
  }
  const Eigen::Vector3d eye = target - d * R.row(2).transpose();
  cam.cam_from_world = LookAt(eye, target);
  return cam;
}

bool ProjectSegment(const Camera& camera, const Eigen::Vector3d& a_world, const Eigen::Vector3d& b_world,
                    Eigen::Vector2d* a_px, Eigen::Vector2d* b_px, double near_m) {
  Eigen::Vector3d a = camera.R() * a_world + camera.t(), b = camera.R() * b_world + camera.t();
  if (a.z() < near_m && b.z() < near_m) return false;
  if (a.z() < near_m) a = b + (a - b) * ((b.z() - near_m) / (b.z() - a.z()));
  else if (b.z() < near_m) b = a + (b - a) * ((a.z() - near_m) / (a.z() - b.z()));
  const Eigen::Vector3d pa = camera.K * (a / a.z()), pb = camera.K * (b / b.z());
  *a_px = pa.head<2>();
  *b_px = pb.head<2>();
  return a_px->allFinite() && b_px->allFinite();
}

namespace {

// cv::line with sub-pixel endpoints (4 fractional bits), kept within a range cv::Point holds.
void Line(cv::Mat* image, const Eigen::Vector2d& a, const Eigen::Vector2d& b, const cv::Scalar& bgr, int thickness) {
  constexpr int kShift = 4;
  const double lim = 1e6;
  auto pt = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>(std::lround(std::clamp(p.x(), -lim, lim) * (1 << kShift))),
                     static_cast<int>(std::lround(std::clamp(p.y(), -lim, lim) * (1 << kShift))));
  };
  cv::line(*image, pt(a), pt(b), bgr, thickness, cv::LINE_AA, kShift);
}

void Segment3d(cv::Mat* image, const Camera& view, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const cv::Scalar& bgr,
               int thickness) {
  Eigen::Vector2d pa, pb;
  if (ProjectSegment(view, a, b, &pa, &pb)) Line(image, pa, pb, bgr, thickness);
}

}  // namespace

void DrawPolyline3d(cv::Mat* image, const Camera& camera, const std::vector<Eigen::Vector3d>& points, const cv::Scalar& bgr,
                    int thickness) {
  for (size_t i = 1; i < points.size(); ++i) Segment3d(image, camera, points[i - 1], points[i], bgr, thickness);
}

void DrawCameraFrustum(cv::Mat* image, const Camera& view, const Mat34& cam_from_world, const Eigen::Matrix3d& K, int width,
                       int height, double size_m, const cv::Scalar& bgr, int thickness) {
  const Eigen::Matrix3d R = cam_from_world.leftCols<3>();
  const Eigen::Vector3d t = cam_from_world.col(3);
  const Eigen::Vector3d c = -R.transpose() * t;
  const Eigen::Matrix3d Kinv = K.inverse();
  // A point of the image plane at depth size_m, in the world.
  auto at = [&](double u, double v) {
    const Eigen::Vector3d ray = Kinv * Eigen::Vector3d(u, v, 1.0);
    return Eigen::Vector3d(R.transpose() * (size_m * ray / ray.z() - t));
  };
  const double u0 = -0.5, v0 = -0.5, u1 = width - 0.5, v1 = height - 0.5;
  const Eigen::Vector3d corners[4] = {at(u0, v0), at(u1, v0), at(u1, v1), at(u0, v1)};
  for (int i = 0; i < 4; ++i) {
    Segment3d(image, view, c, corners[i], bgr, thickness);
    Segment3d(image, view, corners[i], corners[(i + 1) % 4], bgr, thickness);
  }
  // A tick above the top edge: which way is up in the camera's image.
  const double um = 0.5 * (u0 + u1), tick = 0.25 * (v1 - v0);
  Segment3d(image, view, at(um - tick, v0), at(um, v0 - tick), bgr, thickness);
  Segment3d(image, view, at(um, v0 - tick), at(um + tick, v0), bgr, thickness);
}

// ---------------------------------------------------------------------------------------------
// ResultViewRenderer

namespace {

cv::Scalar Bgr(const Eigen::Vector3d& rgb) { return cv::Scalar(255 * rgb.z(), 255 * rgb.y(), 255 * rgb.x()); }

double TextScale(int rows) { return std::max(0.4, rows / 720.0 * 0.8); }

// Legend entries: a colour swatch and white text on a darkened box, laid out in rows and
// columns (column-major) from (x, y), or right-aligned to the image's edge.
struct LegendItem {
  std::string text;
  cv::Scalar swatch;
};
struct LegendStyle {
  double scale;
  int thickness, text_h, line_h, pad;
  // `shrink` < 1 makes everything smaller (to fit a narrow image).
  explicit LegendStyle(int image_rows, double shrink = 1.0) {
    scale = TextScale(image_rows) * 0.85;
    if (shrink < 1.0) scale = std::max(std::min(scale, kMinCaptionScale), scale * shrink);
    thickness = std::max(1, static_cast<int>(std::lround(scale * 1.5)));
    int baseline = 0;
    text_h = cv::getTextSize("Ag", cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &baseline).height;
    line_h = text_h + baseline + std::max(4, text_h / 2);
    pad = std::max(3, text_h / 3);
  }
  int ItemWidth(const LegendItem& item) const {
    int baseline = 0;
    const int w = cv::getTextSize(item.text, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &baseline).width;
    return 3 * pad + (text_h + 4) + w;
  }
};

void DrawLegendItem(cv::Mat* image, const LegendStyle& st, int x, int y, int width, const LegendItem& item) {
  const cv::Rect box = cv::Rect(x, y, width, st.line_h) & cv::Rect(0, 0, image->cols, image->rows);
  if (box.area() > 0) {
    cv::Mat roi = (*image)(box);
    roi.convertTo(roi, -1, 0.35, 0);  // darken rather than cover what is underneath
  }
  const int base_y = y + (st.line_h + st.text_h) / 2 - 1;
  const cv::Rect sw(x + st.pad, base_y - st.text_h, st.text_h + 4, st.text_h + 2);
  cv::rectangle(*image, sw, item.swatch, cv::FILLED);
  cv::rectangle(*image, sw, cv::Scalar(255, 255, 255), 1);
  cv::putText(*image, item.text, cv::Point(x + 2 * st.pad + sw.width, base_y), cv::FONT_HERSHEY_SIMPLEX, st.scale,
              cv::Scalar(255, 255, 255), st.thickness, cv::LINE_AA);
}

// Column widths of a legend with `rows` items per column.
std::vector<int> LegendColumnWidths(const LegendStyle& st, const std::vector<LegendItem>& items, int rows) {
  std::vector<int> widths;
  for (size_t i = 0; i < items.size(); ++i) {
    const size_t c = i / static_cast<size_t>(rows);
    if (c >= widths.size()) widths.push_back(0);
    widths[c] = std::max(widths[c], st.ItemWidth(items[i]));
  }
  return widths;
}

// The legend's style for an image of `cols` x `rows`: smaller when it would be wider than
// `max_width` (never below the smallest readable size).
LegendStyle FitLegend(const std::vector<LegendItem>& items, int per_column, int image_rows, int max_width) {
  LegendStyle st(image_rows);
  for (int round = 0; round < 3; ++round) {
    int total = 0;
    for (int w : LegendColumnWidths(st, items, per_column)) total += w;
    if (total <= max_width || st.scale <= kMinCaptionScale) break;
    st = LegendStyle(image_rows, st.scale / (TextScale(image_rows) * 0.85) * max_width / total);
  }
  return st;
}

int LegendWidth(const LegendStyle& st, const std::vector<LegendItem>& items, int rows) {
  int total = 0;
  for (int w : LegendColumnWidths(st, items, rows)) total += w;
  return total;
}

// `rows` items per column; right_aligned puts the last column at the image's right edge.
void DrawLegend(cv::Mat* image, const LegendStyle& st, const std::vector<LegendItem>& items, int rows, int x, int y,
                bool right_aligned) {
  const std::vector<int> widths = LegendColumnWidths(st, items, rows);
  if (right_aligned) x = std::max(0, image->cols - LegendWidth(st, items, rows));
  int cx = x;
  for (size_t c = 0; c < widths.size(); ++c) {
    for (int r = 0; r < rows; ++r) {
      const size_t i = c * static_cast<size_t>(rows) + static_cast<size_t>(r);
      if (i < items.size()) DrawLegendItem(image, st, cx, y + r * st.line_h, widths[c], items[i]);
    }
    cx += widths[c];
  }
}

// The world view's labels: the caption at the top left, the two-row legend at the top right,
// or below the caption when the two do not fit side by side. `band` is the top band they take,
// kept free of the framed content.
struct WorldLabels {
  LegendStyle legend;
  int legend_y = 0, band = 0;
};
WorldLabels LayoutWorldLabels(const std::string& caption, const std::vector<LegendItem>& items, int cols, int rows) {
  const CaptionLayout cap = LayoutCaption(caption, cols, rows);
  WorldLabels w{FitLegend(items, 2, rows, cols)};
  const int legend_h = 2 * w.legend.line_h;
  if (cap.width + LegendWidth(w.legend, items, 2) <= cols) {
    w.band = std::max(cap.height, legend_h);
  } else {
    w.legend_y = cap.height;
    w.band = cap.height + legend_h;
  }
  return w;
}

std::vector<LegendItem> WorldLegendItems(const ResultViewOptions& o, bool has_gt, int num_people, bool has_gt_camera) {
  std::vector<LegendItem> items;
  if (has_gt) items.push_back({"ground truth", Bgr(o.gt_color_rgb)});
  items.push_back({num_people > 1 ? "estimates" : "estimate", Bgr(PersonColor(0))});
  items.push_back({"result camera", o.est_camera_bgr});
  if (has_gt_camera) items.push_back({"ground-truth camera", o.gt_camera_bgr});
  return items;
}

std::string WorldCaption(int t) { return "world  frame " + std::to_string(t); }

void CheckMotion(const BodyMotion& m, int T, int B, const std::string& what) {
  if (m.trans.rows() != T || m.trans.cols() != 3) throw MakeError(what, ".trans is ", m.trans.rows(), " x ", m.trans.cols(), ", expected ", T, " x 3");
  if (m.root_orient.rows() != T || m.root_orient.cols() != 3)
    throw MakeError(what, ".root_orient is ", m.root_orient.rows(), " x ", m.root_orient.cols(), ", expected ", T, " x 3");
  if (m.pose_body.rows() != T || m.pose_body.cols() != 3 * (kNumJoints - 1))
    throw MakeError(what, ".pose_body is ", m.pose_body.rows(), " x ", m.pose_body.cols(), ", expected ", T, " x 69");
  if (m.betas.rows() != 0 && m.betas.rows() != 1 && m.betas.rows() != T)
    throw MakeError(what, ".betas has ", m.betas.rows(), " rows, expected 1 or ", T);
  if (m.betas.cols() > B && m.betas.rows() > 0 && !m.betas.rightCols(m.betas.cols() - B).isZero())
    throw MakeError(what, ".betas has ", m.betas.cols(), " shape coefficients, the body model ", B);
  if (!m.trans.allFinite() || !m.root_orient.allFinite() || !m.pose_body.allFinite() || !m.betas.allFinite())
    throw MakeError(what, ": non-finite values");
}

void CheckFlags(const std::vector<std::vector<bool>>& f, int P, int T, const std::string& what, bool may_be_empty) {
  if (f.empty() && may_be_empty) return;
  if (static_cast<int>(f.size()) != P) throw MakeError("result view: ", what, " has ", f.size(), " people, expected ", P);
  for (int p = 0; p < P; ++p)
    if (static_cast<int>(f[p].size()) != T)
      throw MakeError("result view: ", what, " of person ", p, " has ", f[p].size(), " frames, expected ", T);
}

}  // namespace

ResultViewRenderer::ResultViewRenderer(Renderer* renderer, const ResultViewData& data, const ResultViewOptions& options)
    : renderer_(renderer), data_(data), options_(options), model_(options.model ? options.model : &DefaultBodyModel()) {
  if (!renderer_) throw Error("result view: no renderer");
  const int T = num_frames(), P = num_people(), B = model_->num_betas();
  if (T == 0) throw Error("result view: no frames (est_cam_from_world is empty)");
  if (static_cast<int>(data.K.size()) != T) throw MakeError("result view: K has ", data.K.size(), " frames, the cameras ", T);
  if (!data.gt_cam_from_world.empty() && static_cast<int>(data.gt_cam_from_world.size()) != T)
    throw MakeError("result view: gt_cam_from_world has ", data.gt_cam_from_world.size(), " frames, expected ", T);
  if (data.image_width <= 0 || data.image_height <= 0)
    throw MakeError("result view: image size ", data.image_width, "x", data.image_height, " must be > 0");
  if (options.world_width <= 0 || options.world_height <= 0)
    throw MakeError("result view: world view size ", options.world_width, "x", options.world_height, " must be > 0");
  if (!(options.infilled_alpha >= 0 && options.infilled_alpha <= 1))
    throw MakeError("result view: infilled alpha ", options.infilled_alpha, " must be in [0, 1]");
  if (!data.ground_truth.empty() && static_cast<int>(data.ground_truth.size()) != P)
    throw MakeError("result view: ", data.ground_truth.size(), " ground-truth people, ", P, " estimated");
  for (int p = 0; p < P; ++p) CheckMotion(data.estimate[p], T, B, "estimate[" + std::to_string(p) + "]");
  for (size_t p = 0; p < data.ground_truth.size(); ++p)
    CheckMotion(data.ground_truth[p], T, B, "ground_truth[" + std::to_string(p) + "]");
  CheckFlags(data.visible, P, T, "visible", false);
  CheckFlags(data.infilled, P, T, "infilled", true);

  for (int p = 0; p < P; ++p) est_posers_.push_back(std::make_unique<MotionPoser>(*model_, data.estimate[p]));
  for (const BodyMotion& m : data.ground_truth) gt_posers_.push_back(std::make_unique<MotionPoser>(*model_, m));
  est_vertices_.resize(est_posers_.size());
  gt_vertices_.resize(gt_posers_.size());

  // Camera centres and the points the world view must frame: a box around every pelvis (world
  // pelvis = SMPL translation + rest pelvis of the shape), both camera paths.
  std::vector<Eigen::Vector3d> pts;
  for (int t = 0; t < T; ++t) {
    est_centres_.push_back(-data.est_cam_from_world[t].leftCols<3>().transpose() * data.est_cam_from_world[t].col(3));
    pts.push_back(est_centres_.back());
    if (!data.gt_cam_from_world.empty()) {
      gt_centres_.push_back(-data.gt_cam_from_world[t].leftCols<3>().transpose() * data.gt_cam_from_world[t].col(3));
      pts.push_back(gt_centres_.back());
    }
  }
  auto add_person = [&](const BodyMotion& m) {
    Eigen::VectorXd b = Eigen::VectorXd::Zero(B);
    if (m.betas.rows() > 0) b.head(std::min<int>(B, m.betas.cols())) = m.betas.row(0).head(std::min<int>(B, m.betas.cols())).transpose();
    const Eigen::Vector3d rest_pelvis = RestJoints(*model_, b).row(0).transpose();
    for (int t = 0; t < T; ++t) {
      const Eigen::Vector3d c = m.trans.row(t).transpose() + rest_pelvis;
      for (const Eigen::Vector3d& o : {Eigen::Vector3d(0.35, 0, 0), Eigen::Vector3d(-0.35, 0, 0), Eigen::Vector3d(0, 0.35, 0),
                                       Eigen::Vector3d(0, -0.35, 0), Eigen::Vector3d(0, 0, 0.85), Eigen::Vector3d(0, 0, -0.95)})
        pts.push_back(c + o);
    }
  };
  for (const BodyMotion& m : data.estimate) add_person(m);
  for (const BodyMotion& m : data.ground_truth) add_person(m);
  // Framed into the image below the top band that the caption and the legend take.
  const int band = options.labels ? std::min(options.world_height / 3,
                                             LayoutWorldLabels(WorldCaption(std::max(0, T - 1)),
                                                               WorldLegendItems(options, !data.ground_truth.empty(), P, !gt_centres_.empty()),
                                                               options.world_width, options.world_height)
                                                 .band)
                                  : 0;
  world_camera_ = FramingCamera(pts, options.world_width, options.world_height - band, options.world_fov_deg,
                                options.world_azimuth_deg, options.world_elevation_deg, options.world_margin);
  world_camera_.height = options.world_height;
  world_camera_.K(1, 2) += band;
  Eigen::Vector3d lo = pts[0], hi = pts[0];
  for (const Eigen::Vector3d& p : pts) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const double extent = (hi - lo).norm();
  frustum_size_m_ = std::clamp(0.05 * extent, 0.15, 0.6);

  overlay_scene_.ground.pattern = GroundPattern::kNone;
  world_scene_.ground.pattern = GroundPattern::kGrid;
  world_scene_.ground.cell_m = 1.0;
  world_scene_.ground.line_width_m = 0.025;
  world_scene_.ground.center_xy = Eigen::Vector2d(std::round(0.5 * (lo.x() + hi.x())), std::round(0.5 * (lo.y() + hi.y())));
  world_scene_.ground.half_extent_m = std::ceil(std::max(10.0, 1.5 * extent + 4.0));
  world_scene_.background_rgb = Eigen::Vector3d(0.93, 0.94, 0.96);
}

Camera ResultViewRenderer::OverlayCamera(int t) const {
  if (t < 0 || t >= num_frames()) throw MakeError("result view: frame ", t, " is outside [0, ", num_frames(), ")");
  Camera cam;
  cam.K = data_.K[t];
  cam.cam_from_world = data_.est_cam_from_world[t];
  cam.width = data_.image_width;
  cam.height = data_.image_height;
  return cam;
}

void ResultViewRenderer::PoseAll(int t) {
  if (t == posed_frame_) return;
  for (size_t p = 0; p < est_posers_.size(); ++p) est_posers_[p]->Pose(t, &est_vertices_[p]);
  for (size_t p = 0; p < gt_posers_.size(); ++p) gt_posers_[p]->Pose(t, &gt_vertices_[p]);
  posed_frame_ = t;
}

cv::Mat ResultViewRenderer::OverlayPanel(int t, const cv::Mat& frame_bgr) {
  const Camera cam = OverlayCamera(t);
  PoseAll(t);
  const int P = num_people();
  std::vector<Mesh>& meshes = overlay_scene_.meshes;
  meshes.resize(static_cast<size_t>(P));
  std::vector<std::string> state(static_cast<size_t>(P));
  int drawn = 0;
  for (int p = 0; p < P; ++p) {
    const bool vis = data_.visible[p][t];
    const bool inf = data_.infilled.empty() ? !vis : static_cast<bool>(data_.infilled[p][t]);
    state[p] = vis ? "visible" : inf ? "infilled" : "not estimated";
    if (!vis && !inf) continue;
    Mesh& m = meshes[static_cast<size_t>(drawn++)];
    m.vertices_world.swap(est_vertices_[p]);  // swapped back below: no copy per frame
    if (m.faces.rows() != model_->faces.rows()) m.faces = model_->faces;
    m.color_rgb = PersonColor(p);
    m.alpha = vis ? 1.0 : options_.infilled_alpha;
    m.instance_id = p;
  }
  meshes.resize(static_cast<size_t>(drawn));
  if (frame_bgr.empty()) {
    overlay_scene_.background_bgr.release();
    overlay_scene_.background_rgb = Eigen::Vector3d(0.5, 0.5, 0.5);
  } else {
    overlay_scene_.background_bgr = frame_bgr;
  }
  renderer_->RenderFrameInto(overlay_scene_, cam, &overlay_fb_, ReadbackMask{true, false, false});
  drawn = 0;
  for (int p = 0; p < P; ++p) {
    const bool vis = data_.visible[p][t];
    const bool inf = data_.infilled.empty() ? !vis : static_cast<bool>(data_.infilled[p][t]);
    if (vis || inf) meshes[static_cast<size_t>(drawn++)].vertices_world.swap(est_vertices_[p]);
  }
  cv::Mat out = overlay_fb_.bgr.clone();
  if (options_.labels) {
    const int caption_h = DrawCaption(&out, "frame " + std::to_string(t) + " / " + std::to_string(num_frames()) + "  result camera");
    std::vector<LegendItem> items;
    for (int p = 0; p < P; ++p) items.push_back({"person " + std::to_string(p) + ": " + state[p], Bgr(PersonColor(p))});
    const int per_column = std::max(1, P);
    DrawLegend(&out, FitLegend(items, per_column, out.rows, out.cols), items, per_column, 0, caption_h, false);
  }
  return out;
}

cv::Mat ResultViewRenderer::WorldPanel(int t) {
  if (t < 0 || t >= num_frames()) throw MakeError("result view: frame ", t, " is outside [0, ", num_frames(), ")");
  PoseAll(t);
  const int P = num_people();
  const size_t G = gt_vertices_.size();
  std::vector<Mesh>& meshes = world_scene_.meshes;
  meshes.resize(G + static_cast<size_t>(P));
  for (size_t g = 0; g < G; ++g) {
    meshes[g].vertices_world.swap(gt_vertices_[g]);
    if (meshes[g].faces.rows() != model_->faces.rows()) meshes[g].faces = model_->faces;
    meshes[g].color_rgb = options_.gt_color_rgb;
    meshes[g].instance_id = 1000 + static_cast<int>(g);
  }
  for (int p = 0; p < P; ++p) {
    Mesh& m = meshes[G + static_cast<size_t>(p)];
    m.vertices_world.swap(est_vertices_[p]);
    if (m.faces.rows() != model_->faces.rows()) m.faces = model_->faces;
    m.color_rgb = PersonColor(p);
    m.instance_id = p;
  }
  renderer_->RenderFrameInto(world_scene_, world_camera_, &world_fb_, ReadbackMask{true, false, false});
  for (size_t g = 0; g < G; ++g) meshes[g].vertices_world.swap(gt_vertices_[g]);
  for (int p = 0; p < P; ++p) meshes[G + static_cast<size_t>(p)].vertices_world.swap(est_vertices_[p]);
  cv::Mat out = world_fb_.bgr.clone();

  // Camera paths: the whole path thin, the part travelled so far thick, a frustum at frame t.
  const int thin = 1, thick = std::max(2, static_cast<int>(std::lround(out.rows / 240.0)));
  auto draw_path = [&](const std::vector<Eigen::Vector3d>& centres, const std::vector<Mat34>& cams, const cv::Scalar& bgr) {
    if (centres.empty()) return;
    DrawPolyline3d(&out, world_camera_, centres, bgr, thin);
    DrawPolyline3d(&out, world_camera_, std::vector<Eigen::Vector3d>(centres.begin(), centres.begin() + t + 1), bgr, thick);
    DrawCameraFrustum(&out, world_camera_, cams[t], data_.K[t], data_.image_width, data_.image_height, frustum_size_m_, bgr,
                      thick);
  };
  draw_path(gt_centres_, data_.gt_cam_from_world, options_.gt_camera_bgr);
  draw_path(est_centres_, data_.est_cam_from_world, options_.est_camera_bgr);

  if (options_.labels) {
    const std::vector<LegendItem> items = WorldLegendItems(options_, G > 0, P, !gt_centres_.empty());
    const WorldLabels layout = LayoutWorldLabels(WorldCaption(num_frames() - 1), items, out.cols, out.rows);
    DrawCaption(&out, WorldCaption(t));
    DrawLegend(&out, layout.legend, items, 2, 0, layout.legend_y, true);
  }
  return out;
}

cv::Mat ResultViewRenderer::ComposeFrame(int t, const cv::Mat& frame_bgr) {
  const cv::Mat left = OverlayPanel(t, frame_bgr);
  const cv::Mat right = WorldPanel(t);
  return SideBySide({left, right});
}

// ---------------------------------------------------------------------------------------------
// SequenceFrameReader

namespace {
std::string ShellQuote(const std::string& s) {
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}
}  // namespace

SequenceFrameReader::SequenceFrameReader(const std::string& seq_dir, int width, int height)
    : dir_(seq_dir), width_(width), height_(height) {
  if (width <= 0 || height <= 0) throw MakeError(seq_dir, ": frame size ", width, "x", height, " must be > 0");
  const fs::path frames = fs::path(seq_dir) / "frames";
  const fs::path video = fs::path(seq_dir) / "video.mp4";
  if (fs::is_directory(frames)) {
    source_ = frames.string();
    return;
  }
  if (!fs::is_regular_file(video)) throw MakeError(seq_dir, ": neither frames/ nor video.mp4 exists");
  source_ = video.string();
  std::string ffmpeg = "ffmpeg";
  if (const char* env = std::getenv("GLAMR_FFMPEG"); env && *env) ffmpeg = env;
  // The writer pads odd sizes to even (render/video.h): crop back to the frame size.
  std::ostringstream cmd;
  cmd << ShellQuote(ffmpeg) << " -nostdin -loglevel error -i " << ShellQuote(source_) << " -vf format=bgr24,crop=" << width << ":" << height
      << ":0:0 -f rawvideo -pix_fmt bgr24 -";
  ::signal(SIGPIPE, SIG_IGN);  // closing the pipe early must not kill us
  pipe_ = ::popen(cmd.str().c_str(), "r");
  if (!pipe_) throw MakeError(source_, ": cannot start ffmpeg ('", ffmpeg, "')");
}

SequenceFrameReader::~SequenceFrameReader() {
  if (pipe_) ::pclose(pipe_);
}

cv::Mat SequenceFrameReader::Read(int t) {
  if (t != next_) throw MakeError(source_, ": frames must be read in order (asked for ", t, ", next is ", next_, ")");
  ++next_;
  cv::Mat img;
  if (!pipe_) {
    char name[32];
    for (const char* ext : {"jpg", "png"}) {
      std::snprintf(name, sizeof(name), "%06d.%s", t, ext);
      const fs::path p = fs::path(source_) / name;
      if (!fs::exists(p)) continue;
      img = cv::imread(p.string(), cv::IMREAD_COLOR);
      if (img.empty()) throw MakeError(p.string(), ": cannot decode the image");
      if (img.cols != width_ || img.rows != height_)
        throw MakeError(p.string(), ": ", img.cols, "x", img.rows, " pixels, image_size says ", width_, "x", height_);
      return img;
    }
    std::snprintf(name, sizeof(name), "%06d.jpg", t);
    throw MakeError((fs::path(source_) / name).string(), ": frame ", t, " is missing (nor .png)");
  }
  img.create(height_, width_, CV_8UC3);
  const size_t n = img.total() * img.elemSize();
  if (std::fread(img.data, 1, n, pipe_) != n)
    throw MakeError(source_, ": the video ends before frame ", t, " (", width_, "x", height_, " frames expected)");
  return img;
}

}  // namespace glamr::render

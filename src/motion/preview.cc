#include "src/motion/preview.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "src/core/error.h"
#include "src/core/fs.h"

namespace glamr {

void WritePreviewStrip(const RetargetResult& r, const SourceMotion& source, const std::string& png_path, const PreviewOptions& o) {
  const int T = static_cast<int>(r.smpl_joints.rows());
  if (T == 0) throw MakeError(png_path, ": nothing to preview (the clip has no frames)");
  if (o.frames < 1 || o.panel_px < 64) throw MakeError(png_path, ": preview needs at least 1 frame and 64 px panels");
  const int N = std::min(o.frames, T), W = o.panel_px;
  // View direction: perpendicular to the average heading of the pelvis path (side view).
  Eigen::Vector2d dir = (r.smpl_joints.block<1, 2>(T - 1, 0) - r.smpl_joints.block<1, 2>(0, 0)).transpose();
  if (dir.norm() < 0.2) dir = Eigen::Vector2d(1, 0);
  dir.normalize();
  cv::Mat img(W + 24, 2 * W * N, CV_8UC3, cv::Scalar(255, 255, 255));
  const double px_per_m = W / 2.2;
  // One panel: joints projected onto (dir, z) around the pelvis.
  auto project = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& pelvis, int x0) {
    const double u = (p - pelvis).head<2>().dot(dir), v = p.z();
    return cv::Point(static_cast<int>(std::lround(x0 + W / 2.0 + u * px_per_m)), static_cast<int>(std::lround(W - 12 - v * px_per_m)));
  };
  for (int k = 0; k < N; ++k) {
    const int t = N == 1 ? 0 : static_cast<int>(std::lround(k * (T - 1.0) / (N - 1)));
    const Eigen::Vector3d pelvis = r.smpl_joints.block<1, 3>(t, 0).transpose();
    for (int side = 0; side < 2; ++side) {
      const int x0 = (2 * k + side) * W;
      cv::line(img, cv::Point(x0 + 8, W - 12), cv::Point(x0 + W - 8, W - 12), cv::Scalar(160, 160, 160), 1);
      if (side == 0) {
        for (int j = 0; j < source.num_joints(); ++j) {
          const int p = source.joints[j].parent;
          if (p < 0) continue;
          cv::line(img, project(r.source_world.block<1, 3>(t, 3 * j).transpose(), pelvis, x0),
                   project(r.source_world.block<1, 3>(t, 3 * p).transpose(), pelvis, x0), cv::Scalar(80, 80, 80), 2, cv::LINE_AA);
        }
      } else {
        for (int j = 1; j < kNumJoints; ++j) {
          const int p = kSmplParents[j];
          const std::string n = kSmplJointNames[j];
          const cv::Scalar col = n[0] == 'L' ? cv::Scalar(200, 90, 30) : n[0] == 'R' ? cv::Scalar(40, 40, 210) : cv::Scalar(40, 140, 40);
          cv::line(img, project(r.smpl_joints.block<1, 3>(t, 3 * j).transpose(), pelvis, x0),
                   project(r.smpl_joints.block<1, 3>(t, 3 * p).transpose(), pelvis, x0), col, 2, cv::LINE_AA);
        }
      }
      cv::putText(img, (side == 0 ? "src f" : "smpl f") + std::to_string(t), cv::Point(x0 + 6, W + 16), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                  cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    cv::line(img, cv::Point(2 * k * W, 0), cv::Point(2 * k * W, W + 24), cv::Scalar(200, 200, 200), 1);
  }
  std::vector<uchar> buf;
  if (!cv::imencode(".png", img, buf)) throw MakeError(png_path, ": PNG encoding failed");
  AtomicWriteFile(png_path, buf.data(), buf.size());
}

}  // namespace glamr

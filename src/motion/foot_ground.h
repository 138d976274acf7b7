// Where a body's feet touch the ground: the lowest skinned vertex of the feet per frame, and a
// robust ground level for a whole clip.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "src/body/body_model.h"
#include "src/motion/clip.h"

namespace glamr {

// The vertices skinned mainly (weight >= 0.5) to the ankles and feet, posed by linear blend
// skinning on their own (a few hundred vertices instead of the whole mesh).
class FootGround {
 public:
  explicit FootGround(const BodyModel& model, const Eigen::VectorXd& betas = Eigen::VectorXd());
  // World z of the lowest foot vertex for one frame (24 x 3 axis-angle, joint 0 = root).
  double LowestZ(const JointMat& pose_aa, const Eigen::Vector3d& trans) const;
  // Per frame of a clip (its root_orient, pose_body and trans).
  Eigen::VectorXd LowestZ(const MotionClip& clip) const;
  int num_foot_vertices() const { return static_cast<int>(verts_.size()); }
  const JointMat& rest_joints() const { return rest_joints_; }

 private:
  const BodyModel& model_;
  JointMat rest_joints_;
  std::vector<Eigen::Vector3d> verts_;
  std::vector<std::array<int, 4>> joint_;
  std::vector<std::array<double, 4>> weight_;
};

// The ground level of a clip from its per-frame lowest foot heights: the middle of the
// shortest interval holding half of the frames (where the feet rest most of the time),
// lowered to the 10th percentile when that is more than 5 cm below it (clips spent mostly in
// the air). Returns 0 for an empty input.
double RobustGroundLevel(const Eigen::VectorXd& lowest_z);

// A ground plane z = z0 + slope_x x + slope_y y under a clip: capture floors are often tilted by
// a degree or so relative to the recorded vertical. Fitted by least squares to the frames whose
// lowest foot point is within the lower half of the residuals (the contact frames), starting
// from RobustGroundLevel and iterated; the slope is capped at `max_slope` (so stairs, hops and
// platforms are not mistaken for a tilt). `xy` holds the pelvis xy per frame.
struct GroundPlane {
  double z0 = 0, slope_x = 0, slope_y = 0;
  double At(double x, double y) const { return z0 + slope_x * x + slope_y * y; }
};
GroundPlane FitGroundPlane(const Eigen::VectorXd& lowest_z, const Eigen::MatrixXd& xy, double max_slope = 0.035);

// Median of |z| (the ground check reported by the importer), 0 for an empty input.
double MedianAbs(const Eigen::VectorXd& z);

}  // namespace glamr

// A motion clip on the SMPL 24-joint tree: what importers produce and everything downstream
// (benchmarks, training, rendering) consumes. World z-up, metres, radians.
#pragma once

#include <Eigen/Core>
#include <string>

namespace glamr {

struct MotionClip {
  std::string name;      // clip name, e.g. "cmu/bvh/07/07_01"
  std::string source;    // source file it was imported from ("procedural" for generated)
  std::string licence;   // licence tag, e.g. "CMU", "CC-BY-SA-3.0", "CC-BY-NC-4.0", "CC0"
  std::string skeleton;  // source skeleton, e.g. "cmu-mb-bvh", "cmu-asf", "daz", "bandai", "hdm05"
  double fps = 30.0;
  // Per frame t (rows): root translation tau (world position of the pelvis joint), root
  // orientation gamma (axis-angle, world, SMPL canonical frame to world so it includes the
  // base orientation), body pose theta (axis-angle of joints 1..23, 69 numbers).
  // trans follows SMPL: vertices are R_gamma (x - J0) + J0 + trans, so for the default body
  // (rest pelvis at the origin) it is the world position of the pelvis joint.
  Eigen::MatrixXd trans;        // T x 3
  Eigen::MatrixXd root_orient;  // T x 3
  Eigen::MatrixXd pose_body;    // T x 69
  Eigen::VectorXd betas;        // B (the project's body model, default 10)

  int num_frames() const { return static_cast<int>(trans.rows()); }
  double duration_s() const { return num_frames() / fps; }
};

}  // namespace glamr

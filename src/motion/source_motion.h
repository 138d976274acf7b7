// Motion on a source skeleton as published (BVH, ASF/AMC): joints with rest offsets and per-frame
// local rotations and translations. Readers produce it; the retargeter maps it onto SMPL.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace glamr {

struct SourceJoint {
  std::string name;      // End Sites are named "<parent>_end"
  int parent = -1;       // parents come before children
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // rest position in the parent's frame, source units
  bool end_site = false;
};

struct SourceMotion {
  std::string file;    // the file the frames came from
  std::string format;  // "bvh" or "asf/amc"
  std::vector<SourceJoint> joints;
  double fps = 120.0;
  std::vector<std::string> warnings;  // quirks the reader repaired (also printed to stderr)
  double metres_per_unit = 0;  // length unit when the format says it (ASF), else 0 (unknown)
  // Frame t, joint j: local rotation (quaternion w, x, y, z, parent frame from joint frame) and
  // local translation (position in the parent's frame: the offset unless a channel moves it).
  // Rows are frames; columns 4 j .. 4 j + 3 and 3 j .. 3 j + 2.
  Eigen::MatrixXd local_quat;   // T x 4J
  Eigen::MatrixXd local_trans;  // T x 3J

  int num_frames() const { return static_cast<int>(local_quat.rows()); }
  int num_joints() const { return static_cast<int>(joints.size()); }
  int JointIndex(const std::string& name) const;  // -1 when absent
  std::vector<std::string> JointNames() const;
};

// World positions of every joint per frame (T x 3J, source units and axes), by forward kinematics;
// `world_quat` (T x 4J) receives the world rotations when given.
Eigen::MatrixXd SourceWorldPositions(const SourceMotion& m, Eigen::MatrixXd* world_quat = nullptr);

// Drops frames [0, n) (CMU's added T-pose frame 0).
void DropFirstFrames(SourceMotion* m, int n);

// Removes leading and trailing blank frames (every channel exactly zero: all rotations identity
// and the root at the origin), which some files hold where capture data is missing; returns how
// many were removed. Throws when every frame is blank.
int TrimBlankFrames(SourceMotion* m);

// The motion at another frame rate: slerp of every local rotation, linear local translations.
SourceMotion ResampleSource(const SourceMotion& m, double fps_out);

}  // namespace glamr

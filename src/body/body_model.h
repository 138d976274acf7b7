// The body model in SMPL's layout: template, shape and pose blend shapes, joint regressor,
// skin weights, kinematic tree, faces; forward kinematics and linear blend skinning.
//
// The model lives in its own canonical frame (SMPL's: y up, facing +z, the body's left at +x).
// World placement comes from the root orientation, which for a z-up world includes GLAMR's
// base orientation (see src/core/rotation.h and docs/architecture.md).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace glamr {

constexpr int kNumJoints = 24;
constexpr int kNumPoseBlend = 9 * (kNumJoints - 1);  // 207
extern const std::array<int, kNumJoints> kSmplParents;
extern const std::array<const char*, kNumJoints> kSmplJointNames;
// Index of a joint name ("L_knee", case-insensitive) or -1.
int SmplJointIndex(const std::string& name);

using RowMatX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using RowMatX3i = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
using JointMat = Eigen::Matrix<double, kNumJoints, 3, Eigen::RowMajor>;  // one row per joint

struct BodyModel {
  std::string name;             // "glamr-default" or the file it came from
  RowMatX3d v_template;         // N x 3
  Eigen::MatrixXd shapedirs;    // 3N x B; row 3 i + k is coordinate k of vertex i
  Eigen::MatrixXd posedirs;     // 3N x 207; SMPL's (R_j - I) features of joints 1..23; empty: none (the default body)
  Eigen::MatrixXd j_regressor;  // 24 x N
  Eigen::MatrixXd weights;      // N x 24, rows sum to 1
  std::array<int, kNumJoints> parents = kSmplParents;
  RowMatX3i faces;              // F x 3, counter-clockwise seen from outside
  std::vector<std::string> shape_names;  // meaning of each shape direction, when known

  int num_vertices() const { return static_cast<int>(v_template.rows()); }
  int num_betas() const { return static_cast<int>(shapedirs.cols()); }
  bool has_pose_blend() const;  // false when posedirs is empty or all zero
};

// Problems with a model's arrays (shapes, weights summing to 1, parents, face indices);
// empty when it is consistent.
std::vector<std::string> CheckBodyModel(const BodyModel& model);

// Number of undirected edges not shared by exactly two faces (0 for a closed manifold mesh).
int CountOpenEdges(const RowMatX3i& faces);

// v_template + shapedirs * betas (betas shorter than B are zero-padded, longer is an error).
RowMatX3d ShapedVertices(const BodyModel& model, const Eigen::VectorXd& betas);
// Rest joints J_regressor * shaped vertices.
JointMat RestJoints(const BodyModel& model, const Eigen::VectorXd& betas);

// Rigid transforms of every joint (rest frame to posed frame), 3 x 4 each.
struct JointTransforms {
  std::array<Eigen::Matrix3d, kNumJoints> R;
  std::array<Eigen::Vector3d, kNumJoints> t;
};
// Forward kinematics: local joint rotations (axis-angle rows, joint 0 = root orientation),
// rest joints and root translation give world joint positions and the skinning transforms
// (x_posed = R x_rest + t).
JointMat ForwardKinematics(const JointMat& rest_joints, const std::array<int, kNumJoints>& parents,
                           const JointMat& pose_aa, const Eigen::Vector3d& trans, JointTransforms* skin = nullptr);

// Poses one shaped body many times without reallocating: for a sequence, build one poser
// per person and call Pose per frame.
class BodyPoser {
 public:
  BodyPoser(const BodyModel& model, const Eigen::VectorXd& betas);
  // Posed vertices (N x 3) and joints; `vertices` is resized once and reused.
  void Pose(const JointMat& pose_aa, const Eigen::Vector3d& trans, RowMatX3d* vertices, JointMat* joints = nullptr);
  // Joints only (forward kinematics, no skinning).
  JointMat Joints(const JointMat& pose_aa, const Eigen::Vector3d& trans) const;
  const JointMat& rest_joints() const { return rest_joints_; }
  const RowMatX3d& shaped_vertices() const { return shaped_; }
  const BodyModel& model() const { return model_; }

 private:
  const BodyModel& model_;
  RowMatX3d shaped_;
  JointMat rest_joints_;
  // Compact skinning: up to kMaxInfl (joint, weight) pairs per vertex.
  static constexpr int kMaxInfl = 8;
  std::vector<std::array<int, kMaxInfl>> infl_joint_;
  std::vector<std::array<double, kMaxInfl>> infl_weight_;
  std::vector<int> infl_count_;
  RowMatX3d blended_;  // scratch for pose blend shapes
  bool use_pose_blend_ = false;
};

// Pose of a whole clip as a (T x 72) matrix of axis-angle rows into a JointMat of frame t.
JointMat PoseRow(const Eigen::MatrixXd& poses72, int t);

}  // namespace glamr

#include "src/body/body_model.h"

#include "src/core/validate.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>

#include "src/core/error.h"
#include "src/core/rotation.h"

namespace glamr {

const std::array<int, kNumJoints> kSmplParents = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8,
                                                   9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21};
const std::array<const char*, kNumJoints> kSmplJointNames = {
    "pelvis",   "L_hip",      "R_hip",      "spine1",  "L_knee",  "R_knee",  "spine2",  "L_ankle",
    "R_ankle",  "spine3",     "L_foot",     "R_foot",  "neck",    "L_collar", "R_collar", "head",
    "L_shoulder", "R_shoulder", "L_elbow", "R_elbow", "L_wrist", "R_wrist", "L_hand",  "R_hand"};

int SmplJointIndex(const std::string& name) {
  auto lower = [](std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
  };
  const std::string n = lower(name);
  for (int j = 0; j < kNumJoints; ++j)
    if (lower(kSmplJointNames[j]) == n) return j;
  return -1;
}

bool BodyModel::has_pose_blend() const { return posedirs.size() > 0 && posedirs.cwiseAbs().maxCoeff() > 0.0; }

std::vector<std::string> CheckBodyModel(const BodyModel& m) {
  std::vector<std::string> problems;
  auto add = [&](const std::string& s) { problems.push_back(s); };
  const Eigen::Index n = m.v_template.rows();
  if (n == 0) add("v_template is empty");
  // Every number must be finite: NaN in one array passes every shape test and poses to a mesh
  // of NaN.
  auto finite = [&](const char* name, const Eigen::MatrixXd& a) {
    // One pass over the storage; the row-major copy that names the element only on failure.
    bool ok = true;
    for (Eigen::Index i = 0; i < a.size() && ok; ++i) ok = std::abs(a.data()[i]) <= 1e6;  // false for NaN too
    if (ok) return;
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> r = a;
    const std::string bad = FirstBadElement(r.data(), r.rows(), r.cols(), 1e6);
    if (!bad.empty()) add(std::string(name) + ": " + bad);
  };
  finite("v_template", m.v_template);
  finite("shapedirs", m.shapedirs);
  finite("posedirs", m.posedirs);
  finite("J_regressor", m.j_regressor);
  finite("weights", m.weights);
  if (m.shapedirs.rows() != 3 * n) add("shapedirs has " + std::to_string(m.shapedirs.rows() / 3) + " vertices, v_template " + std::to_string(n));
  if (m.posedirs.size() && (m.posedirs.rows() != 3 * n || m.posedirs.cols() != kNumPoseBlend))
    add("posedirs is not (N, 3, 207)");
  if (m.j_regressor.rows() != kNumJoints || m.j_regressor.cols() != n) add("J_regressor is not (24, N)");
  if (m.weights.rows() != n || m.weights.cols() != kNumJoints) add("weights is not (N, 24)");
  if (m.weights.rows() == n && m.weights.cols() == kNumJoints) {
    int bad = 0;
    double worst = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double s = m.weights.row(i).sum();
      if (std::abs(s - 1.0) > 1e-4) ++bad;
      worst = std::max(worst, std::abs(s - 1.0));
      if (m.weights.row(i).minCoeff() < -1e-6) ++bad;
    }
    if (bad) add(std::to_string(bad) + " vertices have skin weights that do not sum to 1 or are negative (worst |sum-1| " + std::to_string(worst) + ")");
  }
  if (m.j_regressor.rows() == kNumJoints && m.j_regressor.cols() == n) {
    for (int j = 0; j < kNumJoints; ++j)
      if (std::abs(m.j_regressor.row(j).sum() - 1.0) > 1e-3)
        add(std::string("J_regressor row of ") + kSmplJointNames[j] + " does not sum to 1");
  }
  for (int j = 0; j < kNumJoints; ++j) {
    const int p = m.parents[j];
    if (j == 0 ? p != -1 : (p < 0 || p >= j)) add(std::string("parent of joint ") + std::to_string(j) + " is invalid (" + std::to_string(p) + ")");
  }
  if (m.faces.rows() == 0) add("no faces");
  if (m.faces.size() && (m.faces.minCoeff() < 0 || m.faces.maxCoeff() >= n)) add("face indices out of range");
  return problems;
}

int CountOpenEdges(const RowMatX3i& faces) {
  std::map<std::pair<int, int>, int> edges;
  for (Eigen::Index t = 0; t < faces.rows(); ++t)
    for (int e = 0; e < 3; ++e) {
      int a = faces(t, e), b = faces(t, (e + 1) % 3);
      if (a > b) std::swap(a, b);
      ++edges[{a, b}];
    }
  int open = 0;
  for (const auto& [edge, count] : edges) open += count != 2;
  return open;
}

RowMatX3d ShapedVertices(const BodyModel& m, const Eigen::VectorXd& betas) {
  if (betas.size() > m.num_betas())
    throw MakeError("body model '", m.name, "' has ", m.num_betas(), " shape directions, got ", betas.size(), " betas");
  RowMatX3d v = m.v_template;
  if (betas.size() > 0) {
    const Eigen::VectorXd d = m.shapedirs.leftCols(betas.size()) * betas;
    v += Eigen::Map<const RowMatX3d>(d.data(), m.num_vertices(), 3);
  }
  return v;
}

JointMat RestJoints(const BodyModel& m, const Eigen::VectorXd& betas) {
  return m.j_regressor * ShapedVertices(m, betas);
}

JointMat ForwardKinematics(const JointMat& rest, const std::array<int, kNumJoints>& parents, const JointMat& pose_aa,
                           const Eigen::Vector3d& trans, JointTransforms* skin) {
  std::array<Eigen::Matrix3d, kNumJoints> Rw;
  std::array<Eigen::Vector3d, kNumJoints> pw;
  JointMat out;
  for (int j = 0; j < kNumJoints; ++j) {
    const Eigen::Matrix3d Rl = rot::AxisAngleToMatrix<double>(pose_aa.row(j).transpose());
    const int p = parents[j];
    if (p < 0) {
      Rw[j] = Rl;
      pw[j] = rest.row(j).transpose() + trans;
    } else {
      Rw[j] = Rw[p] * Rl;
      pw[j] = pw[p] + Rw[p] * (rest.row(j) - rest.row(p)).transpose();
    }
    out.row(j) = pw[j].transpose();
    if (skin) {
      skin->R[j] = Rw[j];
      skin->t[j] = pw[j] - Rw[j] * rest.row(j).transpose();
    }
  }
  return out;
}

BodyPoser::BodyPoser(const BodyModel& model, const Eigen::VectorXd& betas) : model_(model) {
  shaped_ = ShapedVertices(model, betas);
  rest_joints_ = model.j_regressor * shaped_;
  use_pose_blend_ = model.has_pose_blend();
  const int n = model.num_vertices();
  infl_joint_.resize(n);
  infl_weight_.resize(n);
  infl_count_.assign(n, 0);
  for (int i = 0; i < n; ++i) {
    // Keep the kMaxInfl largest weights (SMPL has at most ~4 non-negligible ones).
    std::array<std::pair<double, int>, kNumJoints> w;
    for (int j = 0; j < kNumJoints; ++j) w[j] = {model.weights(i, j), j};
    std::partial_sort(w.begin(), w.begin() + kMaxInfl, w.end(), [](auto a, auto b) { return a.first > b.first; });
    int c = 0;
    for (int k = 0; k < kMaxInfl; ++k) {
      if (w[k].first <= 1e-9) break;
      infl_joint_[i][c] = w[k].second;
      infl_weight_[i][c] = w[k].first;
      ++c;
    }
    infl_count_[i] = c;
    double sum = 0;
    for (int k = 0; k < c; ++k) sum += infl_weight_[i][k];
    if (sum > 0)
      for (int k = 0; k < c; ++k) infl_weight_[i][k] /= sum;
  }
}

JointMat BodyPoser::Joints(const JointMat& pose_aa, const Eigen::Vector3d& trans) const {
  return ForwardKinematics(rest_joints_, model_.parents, pose_aa, trans);
}

void BodyPoser::Pose(const JointMat& pose_aa, const Eigen::Vector3d& trans, RowMatX3d* vertices, JointMat* joints) {
  JointTransforms T;
  const JointMat j = ForwardKinematics(rest_joints_, model_.parents, pose_aa, trans, &T);
  if (joints) *joints = j;
  const int n = model_.num_vertices();
  const RowMatX3d* src = &shaped_;
  if (use_pose_blend_) {
    Eigen::Matrix<double, kNumPoseBlend, 1> feat;
    for (int k = 1; k < kNumJoints; ++k) {
      const Eigen::Matrix3d R = rot::AxisAngleToMatrix<double>(pose_aa.row(k).transpose()) - Eigen::Matrix3d::Identity();
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) feat[9 * (k - 1) + 3 * a + b] = R(a, b);
    }
    const Eigen::VectorXd d = model_.posedirs * feat;
    blended_ = shaped_ + Eigen::Map<const RowMatX3d>(d.data(), n, 3);
    src = &blended_;
  }
  if (vertices->rows() != n) vertices->resize(n, 3);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d x = src->row(i).transpose();
    Eigen::Vector3d acc = Eigen::Vector3d::Zero();
    for (int c = 0; c < infl_count_[i]; ++c) {
      const int jj = infl_joint_[i][c];
      acc += infl_weight_[i][c] * (T.R[jj] * x + T.t[jj]);
    }
    vertices->row(i) = acc.transpose();
  }
}

JointMat PoseRow(const Eigen::MatrixXd& poses72, int t) {
  if (poses72.cols() != 3 * kNumJoints) throw MakeError("pose matrix must have 72 columns, has ", poses72.cols());
  JointMat p;
  for (int j = 0; j < kNumJoints; ++j) p.row(j) = poses72.block<1, 3>(t, 3 * j);
  return p;
}

}  // namespace glamr

// MakeHuman hm08 to the SMPL layout: body vertices and faces from base.obj (decimetres to
// metres), SMPL joints at the heads of mapped game_engine bones (means of joint cubes), bone
// weights merged onto the 24 joints and cut to 4 influences, shape directions as differences
// of macro targets, arms turned from the A-pose to a T-pose, the pelvis moved to the origin,
// and a joint regressor fitted on body vertices.
#include "src/body/makehuman.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>
#include <tuple>
#include <sstream>

#include "src/core/config.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/rotation.h"

namespace glamr {
namespace {
namespace fs = std::filesystem;

constexpr double kMetresPerUnit = 0.1;  // MakeHuman's base mesh is in decimetres

// game_engine bone -> SMPL joint whose position is the bone's head (joints 22/23, SMPL's
// hands, sit at the middle finger's first knuckle).
const std::vector<std::pair<const char*, int>> kJointBones = {
    {"pelvis", 0},      {"thigh_l", 1},     {"thigh_r", 2},     {"spine_01", 3},    {"calf_l", 4},      {"calf_r", 5},
    {"spine_02", 6},    {"foot_l", 7},      {"foot_r", 8},      {"spine_03", 9},    {"ball_l", 10},     {"ball_r", 11},
    {"neck_01", 12},    {"clavicle_l", 13}, {"clavicle_r", 14}, {"head", 15},       {"upperarm_l", 16}, {"upperarm_r", 17},
    {"lowerarm_l", 18}, {"lowerarm_r", 19}, {"hand_l", 20},     {"hand_r", 21},     {"middle_01_l", 22}, {"middle_01_r", 23}};

// SMPL joint a bone's weights go to: the mapped joint, every finger bone to its hand (22/23).
int WeightJoint(const std::string& bone) {
  for (const auto& [name, j] : kJointBones)
    if (bone == name) return j;
  for (const char* finger : {"thumb_", "index_", "middle_", "ring_", "pinky_"})
    if (bone.rfind(finger, 0) == 0) {
      if (bone.size() > 2 && bone.compare(bone.size() - 2, 2, "_l") == 0) return 22;
      if (bone.size() > 2 && bone.compare(bone.size() - 2, 2, "_r") == 0) return 23;
    }
  return -1;
}

struct Obj {
  std::vector<Eigen::Vector3d> v;
  std::map<std::string, std::vector<std::vector<int>>> groups;  // faces (0-based vertex indices) per group
};

Obj ReadObj(const std::string& path) {
  if (!fs::is_regular_file(path)) throw MakeError(path, ": file not found (expected MakeHuman's base mesh)");
  std::istringstream in(ReadFileText(path));
  Obj obj;
  std::string line, group = "default";
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.size() < 2) continue;
    if (line[0] == 'v' && line[1] == ' ') {
      std::istringstream ls(line.substr(2));
      Eigen::Vector3d p;
      if (!(ls >> p.x() >> p.y() >> p.z())) throw MakeError(path, ":", lineno, ": bad vertex line");
      obj.v.push_back(p);
    } else if (line[0] == 'g' && line[1] == ' ') {
      group = line.substr(2);
      while (!group.empty() && std::isspace(static_cast<unsigned char>(group.back()))) group.pop_back();
    } else if (line[0] == 'f' && line[1] == ' ') {
      std::istringstream ls(line.substr(2));
      std::vector<int> f;
      std::string tok;
      while (ls >> tok) {
        const long idx = std::strtol(tok.c_str(), nullptr, 10);
        if (idx < 1 || idx > static_cast<long>(obj.v.size())) throw MakeError(path, ":", lineno, ": face index ", tok, " out of range");
        f.push_back(static_cast<int>(idx - 1));
      }
      if (f.size() < 3) throw MakeError(path, ":", lineno, ": face with fewer than 3 vertices");
      obj.groups[group].push_back(std::move(f));
    }
  }
  return obj;
}

// Sparse target: vertex index -> displacement (model units).
using Target = std::vector<std::pair<int, Eigen::Vector3d>>;

Target ReadTarget(const std::string& path, int num_vertices) {
  std::istringstream in(ReadMaybeGzipped(path));
  Target t;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    int i = 0;
    Eigen::Vector3d d;
    if (!(ls >> i >> d.x() >> d.y() >> d.z())) throw MakeError(path, ":", lineno, ": expected 'vertex dx dy dz'");
    if (i < 0 || i >= num_vertices) throw MakeError(path, ":", lineno, ": vertex ", i, " out of range (", num_vertices, " vertices)");
    t.emplace_back(i, d);
  }
  return t;
}

// One shape direction: a weighted sum of targets.
struct DirectionSpec {
  std::string name;
  std::vector<std::pair<double, std::string>> terms;  // weight, file under targets/macrodetails
};

std::vector<DirectionSpec> MacroDirections() {
  auto U = [](const std::string& g, const std::string& m, const std::string& w) {
    return "universal-" + g + "-young-" + m + "muscle-" + w + "weight.target.gz";
  };
  auto H = [](const std::string& g, const std::string& m, const std::string& w, const std::string& h) {
    return "height/" + g + "-young-" + m + "muscle-" + w + "weight-" + h + "height.target.gz";
  };
  auto P = [](const std::string& g, const std::string& pr) {
    return "proportions/" + g + "-young-averagemuscle-averageweight-" + pr + "proportions.target.gz";
  };
  std::vector<DirectionSpec> d;
  d.push_back({"gender (+1 female, -1 male)", {{0.5, U("female", "average", "average")}, {-0.5, U("male", "average", "average")}}});
  d.push_back({"muscle (+1 max, -1 min)", {}});
  d.push_back({"weight (+1 max, -1 min)", {}});
  for (const char* g : {"female", "male"}) {
    d[1].terms.push_back({0.25, U(g, "max", "average")});
    d[1].terms.push_back({-0.25, U(g, "min", "average")});
    d[2].terms.push_back({0.25, U(g, "average", "max")});
    d[2].terms.push_back({-0.25, U(g, "average", "min")});
  }
  d.push_back({"height (+1 max, -1 min)", {}});
  d.push_back({"proportions (+1 ideal, -1 uncommon)", {}});
  for (const char* g : {"female", "male"}) {
    d[3].terms.push_back({0.25, H(g, "average", "average", "max")});
    d[3].terms.push_back({-0.25, H(g, "average", "average", "min")});
    d[4].terms.push_back({0.25, P(g, "ideal")});
    d[4].terms.push_back({-0.25, P(g, "uncommon")});
  }
  d.push_back({"gender x muscle", {{0.25, U("female", "max", "average")}, {-0.25, U("female", "min", "average")},
                                   {-0.25, U("male", "max", "average")}, {0.25, U("male", "min", "average")}}});
  d.push_back({"gender x weight", {{0.25, U("female", "average", "max")}, {-0.25, U("female", "average", "min")},
                                   {-0.25, U("male", "average", "max")}, {0.25, U("male", "average", "min")}}});
  d.push_back({"muscle x weight", {}});
  d.push_back({"gender x height", {{0.25, H("female", "average", "average", "max")}, {-0.25, H("female", "average", "average", "min")},
                                   {-0.25, H("male", "average", "average", "max")}, {0.25, H("male", "average", "average", "min")}}});
  d.push_back({"weight x height", {}});
  for (const char* g : {"female", "male"}) {
    // Second differences over the (max, min) x (max, min) corners.
    const std::array<std::tuple<double, const char*, const char*>, 4> corners = {
        {{0.125, "max", "max"}, {-0.125, "max", "min"}, {-0.125, "min", "max"}, {0.125, "min", "min"}}};
    for (const auto& [w, a, b] : corners) {
      d[7].terms.push_back({w, U(g, a, b)});                  // muscle a, weight b
      d[9].terms.push_back({w, H(g, "average", a, b)});       // weight a, height b
    }
  }
  return d;
}

// Minimal rotation taking unit vector a to unit vector b.
Eigen::Matrix3d RotationBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return Eigen::Quaterniond::FromTwoVectors(a, b).toRotationMatrix();
}

}  // namespace

BodyModel ImportMakeHuman(const std::string& dir, const MakeHumanImportOptions& options, MakeHumanImportReport* report_out) {
  MakeHumanImportReport report;
  const std::string obj_path = (fs::path(dir) / "base.obj").string();
  const std::string rig_path = (fs::path(dir) / "rig.game_engine.json").string();
  const std::string weights_path = (fs::path(dir) / "weights.game_engine.json").string();
  const Obj obj = ReadObj(obj_path);
  const int n_all = static_cast<int>(obj.v.size());
  report.source_vertices = n_all;
  auto body_it = obj.groups.find("body");
  if (body_it == obj.groups.end()) throw MakeError(obj_path, ": no group 'body'");
  int n_body = 0;
  for (const auto& f : body_it->second)
    for (int i : f) n_body = std::max(n_body, i + 1);
  report.body_vertices = n_body;

  // Faces: quads split along their first diagonal.
  std::vector<Eigen::Vector3i> tris;
  for (const auto& f : body_it->second)
    for (size_t k = 1; k + 1 < f.size(); ++k) tris.emplace_back(f[0], f[k], f[k + 1]);
  report.faces = static_cast<int>(tris.size());

  // Joints: the head of each mapped bone, the mean of its joint cube's vertices.
  for (const std::string& f : {rig_path, weights_path})
    if (!fs::is_regular_file(f)) throw MakeError(f, ": file not found");
  const nlohmann::json rig = ReadJsonFile(rig_path);
  report.bones = static_cast<int>(rig.size());
  std::array<std::vector<int>, kNumJoints> joint_vertices;
  for (const auto& [bone, j] : kJointBones) {
    if (!rig.contains(bone)) throw MakeError(rig_path, ": bone '", bone, "' is missing (needed for SMPL joint ", kSmplJointNames[j], ")");
    if (!rig[bone].is_object() || !rig[bone].contains("head") || !rig[bone]["head"].is_object())
      throw MakeError(rig_path, ": bone '", bone, "' has no 'head' object");
    const nlohmann::json& head = rig[bone]["head"];
    const std::string strategy = head.value("strategy", "");
    std::set<int> vs;
    if (strategy == "CUBE") {
      const std::string cube = head.value("cube_name", "");
      auto g = obj.groups.find(cube);
      if (g == obj.groups.end()) throw MakeError(rig_path, ": bone '", bone, "' head cube '", cube, "' is not a group of ", obj_path);
      for (const auto& f : g->second) vs.insert(f.begin(), f.end());
    } else if (strategy == "MEAN" || strategy == "VERTEX") {
      if (!head.contains("vertex_indices") || !head["vertex_indices"].is_array())
        throw MakeError(rig_path, ": bone '", bone, "' head has no 'vertex_indices'");
      for (const auto& i : head["vertex_indices"]) vs.insert(i.get<int>());
    } else {
      throw MakeError(rig_path, ": bone '", bone, "' head strategy '", strategy, "' is not supported (CUBE, MEAN)");
    }
    for (int i : vs)
      if (i < 0 || i >= n_all) throw MakeError(rig_path, ": bone '", bone, "' head vertex ", i, " out of range");
    joint_vertices[j].assign(vs.begin(), vs.end());
  }
  auto rig_joints = [&](const std::vector<Eigen::Vector3d>& v) {
    JointMat J;
    for (int j = 0; j < kNumJoints; ++j) {
      Eigen::Vector3d s = Eigen::Vector3d::Zero();
      for (int i : joint_vertices[j]) s += v[i];
      J.row(j) = (s / static_cast<double>(joint_vertices[j].size())).transpose();
    }
    return J;
  };

  // Skin weights merged onto SMPL joints, then the 4 largest kept and renormalised.
  const nlohmann::json wj = ReadJsonFile(weights_path);
  if (!wj.contains("weights") || !wj["weights"].is_object()) throw MakeError(weights_path, ": field 'weights' is missing");
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(n_body, kNumJoints);
  for (const auto& [bone, list] : wj["weights"].items()) {
    const int j = WeightJoint(bone);
    if (j < 0) {
      if (!list.empty()) throw MakeError(weights_path, ": weights of bone '", bone, "' have no SMPL joint to go to");
      continue;
    }
    for (const auto& e : list) {
      const int i = e.at(0).get<int>();
      if (i < 0 || i >= n_all) throw MakeError(weights_path, ": bone '", bone, "': vertex ", i, " out of range");
      if (i < n_body) W(i, j) += e.at(1).get<double>();
    }
  }
  for (int i = 0; i < n_body; ++i) {
    std::array<std::pair<double, int>, kNumJoints> w;
    int nz = 0;
    for (int j = 0; j < kNumJoints; ++j) w[j] = {W(i, j), j}, nz += W(i, j) > 1e-9;
    report.max_influences_before = std::max(report.max_influences_before, nz);
    const double total = W.row(i).sum();
    if (!(total > 1e-6)) throw MakeError(weights_path, ": body vertex ", i, " has no weight on any bone");
    std::partial_sort(w.begin(), w.begin() + 4, w.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    report.vertices_trimmed += nz > 4;
    W.row(i).setZero();
    const double kept = w[0].first + w[1].first + w[2].first + w[3].first;
    for (int k = 0; k < 4; ++k)
      if (w[k].first > 0) W(i, w[k].second) = w[k].first / kept;
  }

  // Template (MakeHuman's default human: half male, half female macro target) and shape
  // directions, over every vertex so that the joint cubes follow the shape.
  const fs::path tdir = fs::path(dir) / "targets" / "macrodetails";
  std::map<std::string, Target> cache;
  auto target = [&](const std::string& name) -> const Target* {
    auto it = cache.find(name);
    if (it != cache.end()) return &it->second;
    const fs::path p = tdir / name;
    if (!fs::is_regular_file(p)) return nullptr;
    return &cache.emplace(name, ReadTarget(p.string(), n_all)).first->second;
  };
  std::vector<Eigen::Vector3d> base = obj.v;
  for (const char* g : {"female", "male"}) {
    const std::string name = std::string("universal-") + g + "-young-averagemuscle-averageweight.target.gz";
    if (const Target* t = target(name)) {
      for (const auto& [i, d] : *t) base[i] += 0.5 * d;
    } else if (fs::is_directory(tdir)) {
      report.missing_targets.push_back(name);
    }
  }
  std::vector<std::vector<Eigen::Vector3d>> dirs;  // displacement of every vertex per direction
  if (fs::is_directory(tdir)) {
    for (const DirectionSpec& ds : MacroDirections()) {
      std::vector<Eigen::Vector3d> d(n_all, Eigen::Vector3d::Zero());
      bool ok = true;
      for (const auto& [w, name] : ds.terms) {
        const Target* t = target(name);
        if (!t) {
          report.missing_targets.push_back(name);
          ok = false;
          continue;
        }
        for (const auto& [i, dd] : *t) d[i] += w * dd;
      }
      if (!ok) continue;
      dirs.push_back(std::move(d));
      report.shape_names.push_back(ds.name);
    }
  }
  for (auto& p : base) p *= kMetresPerUnit;
  for (auto& d : dirs)
    for (auto& p : d) p *= kMetresPerUnit;

  // A-pose to T-pose: the upper arms and forearms turned to lie along +-x (the model's left
  // is +x), with the same skinning the model uses; exact for every shape because the
  // rotations are fixed (posing is then affine in the shape).
  const JointMat J_base = rig_joints(base);
  JointMat pose = JointMat::Zero();
  if (options.t_pose) {
    for (int side = 0; side < 2; ++side) {
      const int sh = 16 + side, el = 18 + side, wr = 20 + side;
      const Eigen::Vector3d out_dir(side == 0 ? 1.0 : -1.0, 0, 0);
      const Eigen::Vector3d upper = (J_base.row(el) - J_base.row(sh)).transpose().normalized();
      report.arm_angle_deg[side] = std::asin(std::clamp(-upper.y(), -1.0, 1.0)) * 180.0 / M_PI;
      const Eigen::Matrix3d R_sh = RotationBetween(upper, out_dir);
      const Eigen::Vector3d fore = (R_sh * (J_base.row(wr) - J_base.row(el)).transpose()).normalized();
      const Eigen::Matrix3d G_el = RotationBetween(fore, out_dir) * R_sh;
      pose.row(sh) = rot::MatrixToAxisAngle<double>(R_sh).transpose();
      pose.row(el) = rot::MatrixToAxisAngle<double>(Eigen::Matrix3d(R_sh.transpose() * G_el)).transpose();
    }
  }
  // Poses body vertices (and returns posed rig joints) of one shape.
  auto pose_shape = [&](const std::vector<Eigen::Vector3d>& v, RowMatX3d* out) {
    const JointMat J = rig_joints(v);
    JointTransforms skin;
    const JointMat Jp = ForwardKinematics(J, kSmplParents, pose, Eigen::Vector3d::Zero(), &skin);
    out->resize(n_body, 3);
    for (int i = 0; i < n_body; ++i) {
      Eigen::Vector3d x = Eigen::Vector3d::Zero();
      for (int j = 0; j < kNumJoints; ++j)
        if (W(i, j) > 0) x += W(i, j) * (skin.R[j] * v[i] + skin.t[j]);
      out->row(i) = x.transpose();
    }
    return Jp;
  };
  RowMatX3d v0;
  JointMat J0 = pose_shape(base, &v0);
  const Eigen::RowVector3d centre = J0.row(0);
  v0.rowwise() -= centre;
  J0.rowwise() -= centre;
  std::vector<RowMatX3d> shaped_v(dirs.size());
  std::vector<JointMat> shaped_j(dirs.size());
  Eigen::MatrixXd shapedirs(3 * n_body, static_cast<Eigen::Index>(dirs.size()));
  for (size_t k = 0; k < dirs.size(); ++k) {
    std::vector<Eigen::Vector3d> vk = base;
    for (int i = 0; i < n_all; ++i) vk[i] += dirs[k][i];
    shaped_j[k] = pose_shape(vk, &shaped_v[k]);
    shaped_v[k].rowwise() -= centre;
    shaped_j[k].rowwise() -= centre;
    for (int i = 0; i < n_body; ++i)
      for (int c = 0; c < 3; ++c) shapedirs(3 * i + c, static_cast<Eigen::Index>(k)) = shaped_v[k](i, c) - v0(i, c);
  }

  // Joint regressor: for each joint, weights (summing to 1) over its nearest body vertices that
  // reproduce the rig joint on the template and on every shaped template, least squares with a
  // small pull towards equal weights.
  const int k_nn = std::min(options.regressor_vertices, n_body);
  Eigen::MatrixXd jreg = Eigen::MatrixXd::Zero(kNumJoints, n_body);
  for (int j = 0; j < kNumJoints; ++j) {
    std::vector<int> idx(n_body);
    std::iota(idx.begin(), idx.end(), 0);
    const Eigen::RowVector3d c = J0.row(j);
    std::partial_sort(idx.begin(), idx.begin() + k_nn, idx.end(),
                      [&](int a, int b) { return (v0.row(a) - c).squaredNorm() < (v0.row(b) - c).squaredNorm(); });
    idx.resize(k_nn);
    Eigen::MatrixXd A = options.regressor_ridge * Eigen::MatrixXd::Identity(k_nn, k_nn);
    Eigen::VectorXd b = Eigen::VectorXd::Constant(k_nn, options.regressor_ridge / k_nn);
    auto add_sample = [&](const RowMatX3d& v, const JointMat& J) {
      Eigen::MatrixXd V(3, k_nn);
      for (int a = 0; a < k_nn; ++a) V.col(a) = v.row(idx[a]).transpose();
      A += V.transpose() * V;
      b += V.transpose() * J.row(j).transpose();
    };
    add_sample(v0, J0);
    for (size_t s = 0; s < dirs.size(); ++s) add_sample(shaped_v[s], shaped_j[s]);
    Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(k_nn + 1, k_nn + 1);
    kkt.topLeftCorner(k_nn, k_nn) = A;
    kkt.block(0, k_nn, k_nn, 1).setOnes();
    kkt.block(k_nn, 0, 1, k_nn).setOnes();
    Eigen::VectorXd rhs(k_nn + 1);
    rhs << b, 1.0;
    const Eigen::VectorXd w = kkt.fullPivLu().solve(rhs);
    for (int a = 0; a < k_nn; ++a) jreg(j, idx[a]) = w[a];
  }
  auto worst_mm = [&](const RowMatX3d& v, const JointMat& J) {
    return 1000.0 * (jreg * v - J).rowwise().norm().maxCoeff();
  };
  report.regressor_rest_error_mm = worst_mm(v0, J0);
  for (size_t s = 0; s < dirs.size(); ++s)
    report.regressor_shape_error_mm = std::max(report.regressor_shape_error_mm, worst_mm(shaped_v[s], shaped_j[s]));

  BodyModel m;
  m.name = "makehuman-hm08 (" + dir + ")";
  m.v_template = v0;
  m.shapedirs = shapedirs;
  m.posedirs = Eigen::MatrixXd::Zero(3 * n_body, kNumPoseBlend);
  m.j_regressor = jreg;
  m.weights = W;
  m.faces.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t f = 0; f < tris.size(); ++f) m.faces.row(static_cast<Eigen::Index>(f)) = tris[f].transpose();
  m.shape_names = report.shape_names;
  report.height_m = v0.col(1).maxCoeff() - v0.col(1).minCoeff();
  if (report_out) *report_out = report;
  return m;
}

}  // namespace glamr

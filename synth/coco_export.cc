// COCO keypoint export: reads gt.npz, obs.npz and meta.json of each sequence, poses the body
// for the face keypoints and boxes, writes one JSON file.
#include "synth/coco_export.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "src/body/body_io.h"
#include "src/core/config.h"
#include "src/core/error.h"
#include "src/core/npy.h"

namespace glamr::synth {

const std::array<const char*, 17> kCocoKeypointNames = {
    "nose",       "left_eye",  "right_eye",  "left_ear",   "right_ear",   "left_shoulder",
    "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hip",
    "right_hip",  "left_knee", "right_knee", "left_ankle", "right_ankle"};

// Face keypoints take the head joint's visibility; the rest are SMPL joints
// (L_shoulder 16, R_shoulder 17, L_elbow 18, R_elbow 19, L_wrist 20, R_wrist 21, L_hip 1,
// R_hip 2, L_knee 4, R_knee 5, L_ankle 7, R_ankle 8).
const std::array<int, 17> kCocoFromSmplJoint = {15, 15, 15, 15, 15, 16, 17, 18, 19, 20, 21, 1, 2, 4, 5, 7, 8};

namespace {
namespace fs = std::filesystem;

// COCO's keypoint skeleton (1-based keypoint indices), as its person category lists it.
const int kCocoSkeleton[19][2] = {{16, 14}, {14, 12}, {17, 15}, {15, 13}, {12, 13}, {6, 12}, {7, 13},
                                  {6, 7},   {6, 8},   {7, 9},   {8, 10},  {9, 11},  {2, 3},  {1, 2},
                                  {1, 3},   {2, 4},   {3, 5},   {4, 6},   {5, 7}};

const NdArray& Need(const NpzMap& z, const std::string& path, const std::string& name, const std::vector<int64_t>& shape) {
  auto it = z.find(name);
  if (it == z.end()) throw MakeError(path, ": array '", name, "' is missing");
  const NdArray& a = it->second;
  bool ok = a.ndim() == static_cast<int>(shape.size());
  for (size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || shape[i] == a.shape[i];
  if (!ok) throw MakeError(path, ": array '", name, "' has shape ", a.ShapeString(), ", not the benchmark's layout");
  return a;
}

// Pixel of a world point through K [R | t]; false behind the camera.
bool ProjectPoint(const Eigen::Matrix3d& K, const Eigen::Matrix<double, 3, 4>& cw, const Eigen::Vector3d& x,
                  Eigen::Vector2d* u) {
  const Eigen::Vector3d c = cw.leftCols<3>() * x + cw.col(3);
  if (!(c.z() > 1e-6)) return false;
  const Eigen::Vector3d h = K * c;
  *u = h.head<2>() / h.z();
  return u->allFinite();
}

std::vector<std::string> SequenceDirs(const std::string& bench_dir) {
  if (fs::is_regular_file(fs::path(bench_dir) / "gt.npz")) return {bench_dir};
  if (!fs::is_directory(bench_dir)) throw MakeError(bench_dir, ": not a benchmark folder (no such directory)");
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(bench_dir)) {
    const std::string name = e.path().filename().string();
    if (e.is_directory() && name.rfind("seq_", 0) == 0 && fs::exists(e.path() / "COMPLETE")) out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  if (out.empty()) throw MakeError(bench_dir, ": no complete seq_* folders (and no gt.npz): not a benchmark");
  return out;
}

}  // namespace

std::array<int, kCocoFaceKeypoints> CocoFaceVertices(const BodyModel& model) {
  constexpr int kHead = 15;
  const RowMatX3d& v = model.v_template;
  std::vector<int> head;
  for (int i = 0; i < model.num_vertices(); ++i) {
    Eigen::Index j = 0;
    model.weights.row(i).maxCoeff(&j);
    if (j == kHead) head.push_back(i);
  }
  if (head.size() < 8) throw MakeError(model.name, ": fewer than 8 vertices are skinned mostly to the head joint; no face keypoints");
  Eigen::Vector3d lo = v.row(head[0]).transpose(), hi = lo;
  for (int i : head) {
    lo = lo.cwiseMin(v.row(i).transpose());
    hi = hi.cwiseMax(v.row(i).transpose());
  }
  const double width = hi.x() - lo.x();
  // Nose: the front-most head vertex near the midline (the model faces +z).
  int nose = head[0];
  double best = -1e18;
  for (int i : head) {
    const double s = v(i, 2) - 2.0 * std::abs(v(i, 0));
    if (s > best) best = s, nose = i;
  }
  auto nearest = [&](const Eigen::Vector3d& target) {
    int arg = head[0];
    double d_best = 1e18;
    for (int i : head) {
      const double d = (v.row(i).transpose() - target).squaredNorm();
      if (d < d_best) d_best = d, arg = i;
    }
    return arg;
  };
  const Eigen::Vector3d n = v.row(nose).transpose();
  const double eye_y = n.y() + 0.23 * width, mid_z = 0.5 * (lo.z() + hi.z());
  std::array<int, kCocoFaceKeypoints> out{};
  out[0] = nose;
  out[1] = nearest({0.21 * width, eye_y, hi.z()});    // the model's left is +x
  out[2] = nearest({-0.21 * width, eye_y, hi.z()});
  out[3] = nearest({hi.x() + 0.1 * width, eye_y - 0.05 * width, mid_z});
  out[4] = nearest({lo.x() - 0.1 * width, eye_y - 0.05 * width, mid_z});
  return out;
}

CocoExportStats WriteCocoKeypoints(const std::string& bench_dir, const std::string& out_path) {
  CocoExportStats stats;
  nlohmann::json images = nlohmann::json::array(), annotations = nlohmann::json::array();
  int image_id = 0, ann_id = 0;
  for (const std::string& dir : SequenceDirs(bench_dir)) {
    const std::string gt_path = dir + "/gt.npz", obs_path = dir + "/obs.npz", meta_path = dir + "/meta.json";
    for (const std::string& f : {gt_path, obs_path, meta_path})
      if (!fs::is_regular_file(f)) throw MakeError(f, ": file not found");
    const NpzMap gt = ReadNpz(gt_path), obs = ReadNpz(obs_path);
    const nlohmann::json meta = ReadJsonFile(meta_path);
    const NdArray& trans_a = Need(gt, gt_path, "trans", {-1, -1, 3});
    const int P = static_cast<int>(trans_a.shape[0]), T = static_cast<int>(trans_a.shape[1]);
    const std::vector<double> trans = trans_a.As<double>();
    const std::vector<double> root = Need(gt, gt_path, "root_orient", {P, T, 3}).As<double>();
    const std::vector<double> body = Need(gt, gt_path, "pose_body", {P, T, 69}).As<double>();
    const NdArray& betas_a = Need(gt, gt_path, "betas", {P, -1});
    const std::vector<double> betas = betas_a.As<double>();
    const std::vector<double> joints = Need(gt, gt_path, "joints_world", {P, T, kNumJoints, 3}).As<double>();
    const std::vector<double> cams = Need(gt, gt_path, "cam_from_world", {T, 4, 4}).As<double>();
    const std::vector<double> Ks = Need(gt, gt_path, "K", {T, 3, 3}).As<double>();
    const std::vector<int64_t> size = Need(gt, gt_path, "image_size", {2}).As<int64_t>();
    const std::vector<uint8_t> joint_vis = Need(obs, obs_path, "joint_visible", {P, T, kNumJoints}).As<uint8_t>();
    const std::vector<uint8_t> detected = Need(obs, obs_path, "visible", {P, T}).As<uint8_t>();
    const int W = static_cast<int>(size[0]), H = static_cast<int>(size[1]);
    if (!meta.contains("people") || !meta["people"].is_array() || static_cast<int>(meta["people"].size()) != P)
      throw MakeError(meta_path, ": field 'people' must list the ", P, " people of gt.npz");
    const std::string ext = meta.value("image_format", std::string("jpg"));
    const std::string seq_name = fs::path(dir).filename().string();
    const bool single = fs::path(dir) == fs::path(bench_dir) || fs::equivalent(dir, bench_dir);
    if (!fs::is_directory(fs::path(dir) / "frames")) stats.frames_missing = true;

    std::vector<const BodyModel*> models(P);
    std::vector<std::unique_ptr<BodyPoser>> posers(P);
    std::vector<std::array<int, kCocoFaceKeypoints>> face(P);
    const int B = static_cast<int>(betas_a.shape[1]);
    for (int p = 0; p < P; ++p) {
      const nlohmann::json& person = meta["people"][p];
      const std::string body_name = person.value("body", std::string("default"));
      models[p] = &BodyModelByName(body_name);
      Eigen::VectorXd b = Eigen::VectorXd::Zero(std::min(B, models[p]->num_betas()));
      for (Eigen::Index k = 0; k < b.size(); ++k) b[k] = betas[static_cast<size_t>(p) * B + k];
      posers[p] = std::make_unique<BodyPoser>(*models[p], b);
      face[p] = CocoFaceVertices(*models[p]);
    }

    RowMatX3d verts;
    for (int t = 0; t < T; ++t) {
      char name[32];
      std::snprintf(name, sizeof(name), "%06d.%s", t, ext.c_str());
      const std::string file = single ? std::string("frames/") + name : seq_name + "/frames/" + name;
      ++image_id;
      images.push_back({{"id", image_id}, {"file_name", file}, {"width", W}, {"height", H},
                        {"sequence", seq_name}, {"frame_index", t}});
      ++stats.images;
      Eigen::Matrix<double, 3, 4> cw;
      Eigen::Matrix3d K;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 4; ++c) cw(r, c) = cams[static_cast<size_t>(t) * 16 + r * 4 + c];
        for (int c = 0; c < 3; ++c) K(r, c) = Ks[static_cast<size_t>(t) * 9 + r * 3 + c];
      }
      auto inside = [&](const Eigen::Vector2d& u) { return u.x() >= -0.5 && u.y() >= -0.5 && u.x() < W - 0.5 && u.y() < H - 0.5; };
      for (int p = 0; p < P; ++p) {
        const size_t pt = static_cast<size_t>(p) * T + t;
        JointMat pose;
        for (int c = 0; c < 3; ++c) pose(0, c) = root[pt * 3 + c];
        for (int j = 1; j < kNumJoints; ++j)
          for (int c = 0; c < 3; ++c) pose(j, c) = body[pt * 69 + (j - 1) * 3 + c];
        posers[p]->Pose(pose, Eigen::Vector3d(trans[pt * 3], trans[pt * 3 + 1], trans[pt * 3 + 2]), &verts);
        // Box of the projected mesh, clipped to the image as obs.npz's bbox is.
        Eigen::Vector4d box(1e18, 1e18, -1e18, -1e18);
        bool any = false;
        for (Eigen::Index i = 0; i < verts.rows(); ++i) {
          Eigen::Vector2d u;
          if (!ProjectPoint(K, cw, verts.row(i).transpose(), &u)) continue;
          any = true;
          box << std::min(box[0], u.x()), std::min(box[1], u.y()), std::max(box[2], u.x()), std::max(box[3], u.y());
        }
        if (!any) continue;
        box << std::max(box[0], -0.5), std::max(box[1], -0.5), std::min(box[2], W - 0.5), std::min(box[3], H - 0.5);
        if (!(box[2] > box[0] && box[3] > box[1])) continue;  // entirely outside the image
        nlohmann::json kp = nlohmann::json::array();
        int labelled = 0;
        for (int k = 0; k < 17; ++k) {
          Eigen::Vector3d X;
          if (k < kCocoFaceKeypoints) {
            X = verts.row(face[p][k]).transpose();
          } else {
            const int j = kCocoFromSmplJoint[k];
            for (int c = 0; c < 3; ++c) X[c] = joints[(pt * kNumJoints + j) * 3 + c];
          }
          Eigen::Vector2d u;
          int flag = 0;
          if (ProjectPoint(K, cw, X, &u) && inside(u)) flag = joint_vis[pt * kNumJoints + kCocoFromSmplJoint[k]] ? 2 : 1;
          if (flag == 0) u.setZero();
          kp.push_back(u.x());
          kp.push_back(u.y());
          kp.push_back(flag);
          labelled += flag > 0;
          stats.visible_keypoints += flag == 2;
        }
        if (labelled == 0) continue;
        stats.labelled_keypoints += labelled;
        const double bw = box[2] - box[0], bh = box[3] - box[1];
        ++ann_id;
        annotations.push_back({{"id", ann_id}, {"image_id", image_id}, {"category_id", 1}, {"iscrowd", 0},
                               {"keypoints", kp}, {"num_keypoints", labelled},
                               {"bbox", {box[0], box[1], bw, bh}}, {"area", bw * bh},
                               {"track_id", p}, {"detected", detected[pt] != 0}});
        ++stats.annotations;
      }
    }
    ++stats.sequences;
  }
  nlohmann::json skeleton = nlohmann::json::array();
  for (const auto& e : kCocoSkeleton) skeleton.push_back({e[0], e[1]});
  nlohmann::json names = nlohmann::json::array();
  for (const char* n : kCocoKeypointNames) names.push_back(n);
  nlohmann::json out;
  out["info"] = {{"description", "GLAMR-Bench benchmark " + fs::path(bench_dir).filename().string() +
                                     ": ground-truth 2D keypoints (glamr export coco)"},
                 {"version", GLAMR_VERSION}};
  out["licenses"] = nlohmann::json::array();
  out["images"] = std::move(images);
  out["annotations"] = std::move(annotations);
  out["categories"] = nlohmann::json::array(
      {{{"id", 1}, {"name", "person"}, {"supercategory", "person"}, {"keypoints", names}, {"skeleton", skeleton}}});
  WriteJsonFile(out_path, out);
  return stats;
}

}  // namespace glamr::synth

#include "eval/sfm.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sys/resource.h>
#include <sys/wait.h>
#include <sstream>

#include "src/core/config.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/npy.h"
#include "src/core/rotation.h"
#include "src/glamr/global_opt.h"

namespace glamr::eval {
namespace fs = std::filesystem;
namespace {

constexpr int kCacheVersion = 1;

nlohmann::json OptionsJson(const SfmOptions& o) {
  return {{"version", kCacheVersion},
          {"max_frames", o.max_frames},
          {"max_features", o.max_features},
          {"overlap", o.overlap},
          {"init_min_tri_angle_deg", o.init_min_tri_angle_deg},
          {"crop_border_px", o.crop_border_px},
          {"person_dilate_px", o.person_dilate_px},
          {"min_registered_fraction", o.min_registered_fraction},
          {"min_baseline_ratio", o.min_baseline_ratio},
          {"min_baseline_per_turn", o.min_baseline_per_turn},
          {"min_ground_inlier_fraction", o.min_ground_inlier_fraction},
          {"seed", o.seed},
          {"mapper_attempts", o.mapper_attempts}};
}

nlohmann::json RecordJson(const SfmRecord& r) {
  return {{"ok", r.ok},
          {"failure", r.failure},
          {"frames", r.frames},
          {"frames_used", r.frames_used},
          {"registered", r.registered},
          {"registered_fraction", r.registered_fraction},
          {"models", r.models},
          {"mapper_attempts", r.mapper_attempts},
          {"points", r.points},
          {"reprojection_error_px", r.reprojection_error_px},
          {"baseline_ratio", r.baseline_ratio},
          {"turn_deg", r.turn_deg},
          {"ground_inlier_fraction", r.ground_inlier_fraction},
          {"metres_per_unit", r.metres_per_unit},
          {"seconds", r.seconds},
          {"cpu_seconds", r.cpu_seconds},
          {"features_per_image", r.features_per_image}};
}

SfmRecord RecordFromJson(const nlohmann::json& j) {
  SfmRecord r;
  r.ok = j.at("ok").get<bool>();
  r.failure = j.at("failure").get<std::string>();
  r.frames = j.at("frames").get<int>();
  r.frames_used = j.at("frames_used").get<int>();
  r.registered = j.at("registered").get<int>();
  r.registered_fraction = j.at("registered_fraction").get<double>();
  r.models = j.at("models").get<int>();
  r.mapper_attempts = j.value("mapper_attempts", 1);
  r.points = j.at("points").get<int>();
  r.reprojection_error_px = j.at("reprojection_error_px").get<double>();
  r.baseline_ratio = j.at("baseline_ratio").get<double>();
  r.turn_deg = j.value("turn_deg", 0.0);
  r.ground_inlier_fraction = j.at("ground_inlier_fraction").get<double>();
  r.metres_per_unit = j.at("metres_per_unit").get<double>();
  r.seconds = j.at("seconds").get<double>();
  r.cpu_seconds = j.value("cpu_seconds", 0.0);
  r.features_per_image = j.value("features_per_image", 0.0);
  return r;
}

std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Runs one COLMAP command, its output appended to `log`; returns "" or what went wrong.
std::string RunColmap(const SfmOptions& o, const std::string& args, const std::string& log) {
  const std::string cmd = "nice -n " + std::to_string(o.nice) + " " + ShellQuote(o.colmap) + " " + args + " >> " +
                          ShellQuote(log) + " 2>&1";
  const int status = std::system(cmd.c_str());
  if (status == 0) return "";
  // std::system returns a wait status: the exit code, or the signal that ended the shell.
  const std::string rc = WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                         : WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status))
                                               : "wait status " + std::to_string(status);
  std::string last;
  std::ifstream f(log);
  for (std::string line; std::getline(f, line);)
    if (!line.empty()) last = line;
  const std::string verb = args.substr(0, args.find(' '));
  return "colmap " + verb + " failed (" + rc + "): " + last;
}

// The mean of the feature extractor's "Features: N" lines in the log (0 when there are none).
double MeanFeaturesPerImage(const std::string& log) {
  std::ifstream f(log);
  double sum = 0;
  int n = 0;
  for (std::string line; std::getline(f, line);) {
    const size_t k = line.find("Features:");
    if (k == std::string::npos) continue;
    sum += std::atof(line.c_str() + k + 9);
    ++n;
  }
  return n ? sum / n : 0;
}

// User + system time of the waited-for child processes so far (COLMAP under the shell and nice).
double ChildrenCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct ColmapImage {
  Eigen::Matrix3d R;  // cam_from_world, COLMAP's (OpenCV's) convention
  Eigen::Vector3d t;
};

// images.txt of a text model: image name -> pose.
std::map<std::string, ColmapImage> ReadImagesTxt(const std::string& path) {
  std::map<std::string, ColmapImage> out;
  std::ifstream f(path);
  if (!f) throw MakeError(path, ": cannot read");
  // Two lines an image: the pose, then its 2D points (an empty line when it has none).
  std::string line;
  bool pose_line = true;
  while (std::getline(f, line)) {
    if (!line.empty() && line[0] == '#') continue;
    if (pose_line && line.empty()) continue;  // a trailing blank line
    if (pose_line) {
      std::istringstream ss(line);
      int id = 0, cam = 0;
      double qw, qx, qy, qz, tx, ty, tz;
      std::string name;
      if (!(ss >> id >> qw >> qx >> qy >> qz >> tx >> ty >> tz >> cam >> name)) throw MakeError(path, ": bad image line '", line, "'");
      ColmapImage im;
      im.R = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
      im.t = Eigen::Vector3d(tx, ty, tz);
      out[name] = im;
    }
    pose_line = !pose_line;
  }
  return out;
}

// points3D.txt: positions and mean reprojection errors.
void ReadPointsTxt(const std::string& path, std::vector<Eigen::Vector3d>* xyz, std::vector<double>* err) {
  std::ifstream f(path);
  if (!f) throw MakeError(path, ": cannot read");
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    long id;
    double x, y, z, e;
    int r, g, b;
    if (!(ss >> id >> x >> y >> z >> r >> g >> b >> e)) throw MakeError(path, ": bad point line");
    xyz->emplace_back(x, y, z);
    err->push_back(e);
  }
}

// The dominant plane n.x = d (|n| = 1) of the points by RANSAC, refined by least squares on its
// inliers; returns the inlier fraction.
double GroundPlane(const std::vector<Eigen::Vector3d>& pts, double threshold, uint64_t seed, Eigen::Vector3d* n, double* d) {
  if (pts.size() < 3) return 0;
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<size_t> pick(0, pts.size() - 1);
  size_t best = 0;
  for (int it = 0; it < 500; ++it) {
    const Eigen::Vector3d a = pts[pick(rng)], b = pts[pick(rng)], c = pts[pick(rng)];
    Eigen::Vector3d m = (b - a).cross(c - a);
    if (m.norm() < 1e-12) continue;
    m.normalize();
    const double dd = m.dot(a);
    size_t k = 0;
    for (const Eigen::Vector3d& p : pts) k += std::abs(m.dot(p) - dd) < threshold;
    if (k > best) best = k, *n = m, *d = dd;
  }
  if (best < 3) return 0;
  // Least squares on the inliers: the normal is the smallest principal direction.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> in;
  for (const Eigen::Vector3d& p : pts)
    if (std::abs(n->dot(p) - *d) < threshold) in.push_back(p), mean += p;
  mean /= static_cast<double>(in.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : in) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  Eigen::Vector3d m = es.eigenvectors().col(0);
  if (m.dot(*n) < 0) m = -m;
  *n = m;
  *d = m.dot(mean);
  return static_cast<double>(best) / static_cast<double>(pts.size());
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Cameras at the frames `known` hold filled into the others: rotations slerped, centres
// linearly interpolated, held before the first and after the last known frame.
std::vector<Eigen::Matrix4d> InterpolateCameras(const std::vector<Eigen::Matrix4d>& cams, const std::vector<bool>& known) {
  const int T = static_cast<int>(cams.size());
  std::vector<int> idx;
  for (int t = 0; t < T; ++t)
    if (known[t]) idx.push_back(t);
  std::vector<Eigen::Matrix4d> out = cams;
  auto centre = [&](int t) { return Eigen::Vector3d(-cams[t].topLeftCorner<3, 3>().transpose() * cams[t].topRightCorner<3, 1>()); };
  size_t k = 0;
  for (int t = 0; t < T; ++t) {
    if (known[t]) continue;
    while (k + 1 < idx.size() && idx[k + 1] < t) ++k;
    int a = idx[k], b = idx[k];
    if (t > idx.back()) a = b = idx.back();
    else if (t < idx.front()) a = b = idx.front();
    else b = idx[k + 1];
    const double u = a == b ? 0.0 : static_cast<double>(t - a) / (b - a);
    const Eigen::Quaterniond qa(Eigen::Matrix3d(cams[a].topLeftCorner<3, 3>())), qb(Eigen::Matrix3d(cams[b].topLeftCorner<3, 3>()));
    const Eigen::Matrix3d R = qa.slerp(u, qb).toRotationMatrix();
    const Eigen::Vector3d c = (1 - u) * centre(a) + u * centre(b);
    out[t] = Eigen::Matrix4d::Identity();
    out[t].topLeftCorner<3, 3>() = R;
    out[t].topRightCorner<3, 1>() = -R * c;
  }
  return out;
}

std::string FramePath(const fs::path& dir, int t) {
  char name[32];
  for (const char* ext : {"jpg", "png"}) {
    std::snprintf(name, sizeof(name), "%06d.%s", t, ext);
    if (fs::exists(dir / name)) return (dir / name).string();
  }
  return "";
}

SfmCameras Fail(SfmCameras c, const std::string& why) {
  c.record.ok = false;
  c.record.failure = why;
  c.cam_from_world.clear();
  return c;
}

// The cameras of the mapper's largest model in work/sparse, in z-up metres, or why not. `*broken`
// is set when the model itself looks broken (too few frames registered, no ground plane, no frame
// that gives the scale), which another run of the mapper may not repeat; a static camera or a
// pan is what the footage is, and is not.
SfmCameras ModelCameras(const BodyModel& body, const Observations& obs, const fs::path& work, const SfmOptions& o,
                        const std::vector<int>& used, const std::string& log, SfmCameras res, bool* broken) {
  SfmRecord& rec = res.record;
  const int T = obs.num_frames;
  std::string err;
  rec.models = 0;
  auto fail_broken = [&](const std::string& why) {
    *broken = true;
    return Fail(res, why);
  };
  // The largest model.
  std::map<std::string, ColmapImage> images;
  std::vector<Eigen::Vector3d> xyz;
  std::vector<double> perr;
  for (const auto& e : fs::directory_iterator(work / "sparse")) {
    if (!e.is_directory()) continue;
    ++rec.models;
    const fs::path txt = work / ("txt_" + e.path().filename().string());
    fs::create_directories(txt);
    err = RunColmap(o, "model_converter --input_path " + ShellQuote(e.path().string()) + " --output_path " + ShellQuote(txt.string()) +
                           " --output_type TXT",
                    log);
    if (!err.empty()) return Fail(res, err);
    std::map<std::string, ColmapImage> im = ReadImagesTxt((txt / "images.txt").string());
    if (im.size() > images.size()) {
      images = std::move(im);
      xyz.clear();
      perr.clear();
      ReadPointsTxt((txt / "points3D.txt").string(), &xyz, &perr);
    }
  }
  rec.registered = static_cast<int>(images.size());
  rec.registered_fraction = rec.frames_used ? static_cast<double>(rec.registered) / rec.frames_used : 0;
  rec.points = static_cast<int>(xyz.size());
  double e_sum = 0;
  for (double e : perr) e_sum += e;
  rec.reprojection_error_px = perr.empty() ? 0 : e_sum / perr.size();
  if (rec.models == 0) return Fail(res, "COLMAP made no reconstruction (no initial pair with enough parallax and matches)");
  if (rec.registered_fraction < o.min_registered_fraction) {
    char b[200];
    std::snprintf(b, sizeof(b), "only %d of %d frames registered in the largest of %d models", rec.registered, rec.frames_used,
                  rec.models);
    return fail_broken(b);
  }

  // Registered cameras (COLMAP units), their centres, the scene depth.
  std::vector<Eigen::Matrix4d> cams(T, Eigen::Matrix4d::Identity());
  std::vector<bool> known(T, false);
  std::vector<Eigen::Vector3d> centres;
  for (int t : used) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.png", t);
    const auto it = images.find(name);
    if (it == images.end()) continue;
    cams[t].topLeftCorner<3, 3>() = it->second.R;
    cams[t].topRightCorner<3, 1>() = it->second.t;
    known[t] = true;
    centres.push_back(-it->second.R.transpose() * it->second.t);
  }
  const std::string no_parallax = ParallaxFailure(centres, xyz, o.min_baseline_ratio, &rec.baseline_ratio);
  if (!no_parallax.empty()) return Fail(res, no_parallax);
  std::vector<Eigen::Matrix3d> rotations;
  for (int t = 0; t < T; ++t)
    if (known[t]) rotations.push_back(cams[t].topLeftCorner<3, 3>());
  double turn = 0;
  const std::string pan = PanFailure(rotations, rec.baseline_ratio, o.min_baseline_per_turn, &turn);
  rec.turn_deg = turn * 180 / M_PI;
  if (!pan.empty()) return Fail(res, pan);
  Eigen::Vector3d cmean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& c : centres) cmean += c;
  cmean /= static_cast<double>(centres.size());
  std::vector<double> depth;
  for (const Eigen::Vector3d& p : xyz) depth.push_back((p - cmean).norm());
  const double scene_depth = Median(depth);

  // The ground: the dominant plane, its normal pointing to the cameras.
  Eigen::Vector3d n(0, 0, 1);
  double d = 0;
  rec.ground_inlier_fraction = GroundPlane(xyz, 0.01 * scene_depth, o.seed, &n, &d);
  if (rec.ground_inlier_fraction < o.min_ground_inlier_fraction)
    return fail_broken("no ground plane among the points (" + std::to_string(rec.ground_inlier_fraction) + " on the best plane)");
  if (n.dot(cmean) - d < 0) n = -n, d = -d;

  // Metres per unit: the camera height over the ground implied by the estimates (the lowest
  // joint of the person seen longest stands on it), against the height in the reconstruction.
  int anchor = 0, most = -1;
  for (int i = 0; i < obs.num_people; ++i) {
    const int k = static_cast<int>(std::count(obs.visible[i].begin(), obs.visible[i].end(), true));
    if (k > most) most = k, anchor = i;
  }
  std::vector<double> ratios;
  for (int t = 0; t < T; ++t) {
    if (!known[t] || !obs.visible[anchor][t]) continue;
    const Eigen::Matrix3d& R = cams[t].topLeftCorner<3, 3>();
    const Eigen::Vector3d c = -R.transpose() * cams[t].topRightCorner<3, 1>();
    const double h_units = n.dot(c) - d;
    const Eigen::Vector3d up_cam = R * n;
    const JointMat off =
        PelvisRelativeJoints(body, obs.est_betas[anchor].row(t).transpose(), obs.est_pose_body[anchor].row(t).transpose());
    const Eigen::Matrix3d Rp = rot::AxisAngleToMatrix<double>(obs.est_orient_cam[anchor].row(t).transpose());
    double lowest = 1e30;
    for (int j = 0; j < kNumJoints; ++j) {
      const Eigen::Vector3d J = Rp * off.row(j).transpose() + obs.est_root_cam[anchor].row(t).transpose();
      lowest = std::min(lowest, up_cam.dot(J));
    }
    if (h_units > 0 && -lowest > 0) ratios.push_back(-lowest / h_units);
  }
  if (ratios.empty()) return fail_broken("no registered frame sees the person seen longest: no scale");
  const double s = Median(ratios);
  rec.metres_per_unit = s;

  // World: z along the ground normal, x along the first camera's view projected on the ground,
  // origin on the ground below the first camera; metres.
  const int first = static_cast<int>(std::find(known.begin(), known.end(), true) - known.begin());
  const Eigen::Matrix3d& R0 = cams[first].topLeftCorner<3, 3>();
  const Eigen::Vector3d c0 = -R0.transpose() * cams[first].topRightCorner<3, 1>();
  Eigen::Vector3d x = R0.row(2).transpose();
  x = (x - x.dot(n) * n).normalized();
  const Eigen::Vector3d y = n.cross(x);
  Eigen::Matrix3d Rw;  // world_from_sfm rotation
  Rw.row(0) = x.transpose();
  Rw.row(1) = y.transpose();
  Rw.row(2) = n.transpose();
  const Eigen::Vector3d origin = c0 - (n.dot(c0) - d) * n;
  for (int t = 0; t < T; ++t) {
    if (!known[t]) continue;
    const Eigen::Matrix3d R = cams[t].topLeftCorner<3, 3>();
    const Eigen::Vector3d tt = cams[t].topRightCorner<3, 1>();
    cams[t].topLeftCorner<3, 3>() = R * Rw.transpose();
    cams[t].topRightCorner<3, 1>() = s * (R * origin + tt);
  }
  res.cam_from_world = InterpolateCameras(cams, known);
  rec.ok = true;
  return res;
}

// The reconstruction itself (no cache).
SfmCameras Reconstruct(const BodyModel& body, const std::string& seq_dir, const Observations& obs, const fs::path& work,
                       const SfmOptions& o) {
  SfmCameras res;
  SfmRecord& rec = res.record;
  const int T = obs.num_frames;
  rec.frames = T;
  const fs::path frames = fs::path(seq_dir) / "frames", masks = fs::path(seq_dir) / "masks";
  if (!fs::is_directory(frames) || FramePath(frames, 0).empty()) return Fail(res, "the sequence has no frames/ (output: frames: true)");
  if (!fs::is_directory(masks)) return Fail(res, "the sequence has no masks/ to hide the people (synth with output: masks: true)");
  if (static_cast<int>(obs.K.size()) != T) return Fail(res, "obs.npz has no intrinsics per frame");
  // The crop cameras differ only by their principal point: each crop is pasted at its place in
  // a common canvas, so that every image shares one K (docs/evaluation.md).
  double cx_max = -1e30, cy_max = -1e30;
  for (int t = 0; t < T; ++t) {
    if (std::abs(obs.K[t](0, 0) - obs.K[0](0, 0)) > 1e-6 || std::abs(obs.K[t](1, 1) - obs.K[0](1, 1)) > 1e-6)
      return Fail(res, "the focal length changes between frames");
    cx_max = std::max(cx_max, obs.K[t](0, 2));
    cy_max = std::max(cy_max, obs.K[t](1, 2));
  }
  const int step = std::max(1, (T + o.max_frames - 1) / std::max(1, o.max_frames));
  std::vector<int> used;
  for (int t = 0; t < T; t += step) used.push_back(t);
  if (used.back() != T - 1) used.push_back(T - 1);
  rec.frames_used = static_cast<int>(used.size());

  fs::remove_all(work);
  fs::create_directories(work / "images");
  fs::create_directories(work / "masks");
  fs::create_directories(work / "sparse");
  bool pasted = false;
  int canvas_w = 0, canvas_h = 0;
  for (int t : used) {
    const cv::Mat img = cv::imread(FramePath(frames, t), cv::IMREAD_COLOR);
    char mname[32];
    std::snprintf(mname, sizeof(mname), "%06d.png", t);
    const cv::Mat ids = cv::imread((masks / mname).string(), cv::IMREAD_UNCHANGED);
    if (img.empty()) return Fail(res, "cannot read frame " + std::to_string(t));
    if (ids.empty() || ids.size() != img.size()) return Fail(res, "mask " + std::string(mname) + " is missing or of another size");
    const int ox = static_cast<int>(std::lround(cx_max - obs.K[t](0, 2))), oy = static_cast<int>(std::lround(cy_max - obs.K[t](1, 2)));
    pasted |= ox != 0 || oy != 0;
    if (canvas_w == 0) {
      int max_ox = 0, max_oy = 0;
      for (int s = 0; s < T; ++s) {
        max_ox = std::max(max_ox, static_cast<int>(std::lround(cx_max - obs.K[s](0, 2))));
        max_oy = std::max(max_oy, static_cast<int>(std::lround(cy_max - obs.K[s](1, 2))));
      }
      canvas_w = img.cols + max_ox;
      canvas_h = img.rows + max_oy;
    }
    // Valid pixels: not a person (ids 1..100), dilated; inside the crop, shrunk when pasted.
    cv::Mat ids16;
    ids.convertTo(ids16, CV_16U);
    cv::Mat person = (ids16 >= 1) & (ids16 <= 100);
    if (o.person_dilate_px > 0)
      cv::dilate(person, person, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * o.person_dilate_px + 1, 2 * o.person_dilate_px + 1}));
    cv::Mat valid = 255 - person;
    cv::Mat canvas = cv::Mat::zeros(canvas_h, canvas_w, CV_8UC3), cmask = cv::Mat::zeros(canvas_h, canvas_w, CV_8U);
    img.copyTo(canvas(cv::Rect(ox, oy, img.cols, img.rows)));
    valid.copyTo(cmask(cv::Rect(ox, oy, img.cols, img.rows)));
    if (canvas_w != img.cols || canvas_h != img.rows) {
      const int b = o.crop_border_px;
      cv::Mat shrunk = cv::Mat::zeros(canvas_h, canvas_w, CV_8U);
      if (img.cols > 2 * b && img.rows > 2 * b) shrunk(cv::Rect(ox + b, oy + b, img.cols - 2 * b, img.rows - 2 * b)).setTo(255);
      cmask &= shrunk;
    }
    cv::imwrite((work / "images" / mname).string(), canvas);
    cv::imwrite((work / "masks" / (std::string(mname) + ".png")).string(), cmask);
  }
  (void)pasted;

  const std::string log = (work / "colmap.log").string();
  const std::string db = ShellQuote((work / "database.db").string());
  const Eigen::Matrix3d& K = obs.K[0];
  char params[160];
  std::snprintf(params, sizeof(params), "%.6f,%.6f,%.6f,%.6f", K(0, 0), K(1, 1), cx_max, cy_max);
  const std::string th = std::to_string(o.threads);
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = ChildrenCpuSeconds();
  std::string err = RunColmap(o,
                              "feature_extractor --database_path " + db + " --image_path " + ShellQuote((work / "images").string()) +
                                  " --ImageReader.mask_path " + ShellQuote((work / "masks").string()) +
                                  " --ImageReader.camera_model PINHOLE --ImageReader.single_camera 1 --ImageReader.camera_params " +
                                  params + " --SiftExtraction.use_gpu 0 --SiftExtraction.num_threads " + th +
                                  " --SiftExtraction.max_num_features " + std::to_string(o.max_features),
                              log);
  if (err.empty())
    err = RunColmap(o,
                    "sequential_matcher --database_path " + db + " --SiftMatching.use_gpu 0 --SiftMatching.num_threads " + th +
                        " --SequentialMatching.overlap " + std::to_string(o.overlap) + " --SequentialMatching.loop_detection 0",
                    log);
  rec.features_per_image = MeanFeaturesPerImage(log);
  if (!err.empty()) {
    rec.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rec.cpu_seconds = ChildrenCpuSeconds() - cpu0;
    return Fail(res, err);
  }
  // The mapper, again with another seed of its random sampling when its model is broken (see
  // ModelCameras): its choices hang on the matches, which COLMAP does not reproduce exactly.
  char tri[32];
  std::snprintf(tri, sizeof(tri), "%g", o.init_min_tri_angle_deg);
  for (int attempt = 0;; ++attempt) {
    rec.mapper_attempts = attempt + 1;
    fs::remove_all(work / "sparse");
    fs::create_directories(work / "sparse");
    for (const auto& e : fs::directory_iterator(work))
      if (e.is_directory() && e.path().filename().string().rfind("txt_", 0) == 0) fs::remove_all(e.path());
    err = RunColmap(o,
                    "mapper --random_seed " + std::to_string(attempt) + " --database_path " + db + " --image_path " +
                        ShellQuote((work / "images").string()) + " --output_path " + ShellQuote((work / "sparse").string()) +
                        " --Mapper.num_threads " + th + " --Mapper.init_min_tri_angle " + tri +
                        " --Mapper.ba_refine_focal_length 0 --Mapper.ba_refine_principal_point 0 --Mapper.ba_refine_extra_params 0",
                    log);
    rec.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rec.cpu_seconds = ChildrenCpuSeconds() - cpu0;
    // COLMAP 3.8's mapper exits with status 1 ("failed to create sparse model") when it finds no
    // initial pair: that is SfM failing on this sequence, not COLMAP failing to run.
    if (!err.empty() && fs::is_directory(work / "sparse") && fs::is_empty(work / "sparse")) {
      char b[300];
      std::snprintf(b, sizeof(b),
                    "COLMAP made no reconstruction: no initial pair of frames with enough inlier matches and a triangulation "
                    "angle of at least %g deg (%.0f features an image; a nearly pure rotation or too little texture)",
                    o.init_min_tri_angle_deg, rec.features_per_image);
      return Fail(res, b);
    }
    if (!err.empty()) return Fail(res, err);
    bool broken = false;
    SfmCameras r = ModelCameras(body, obs, work, o, used, log, res, &broken);
    if (r.record.ok || !broken || attempt + 1 >= o.mapper_attempts) {
      if (!r.record.ok && attempt > 0) r.record.failure += " (" + std::to_string(attempt + 1) + " mapper attempts)";
      return r;
    }
  }
}

}  // namespace

SfmCameras SequenceSfmCameras(const BodyModel& body, const std::string& seq_dir, const Observations& obs,
                              const std::string& cache_dir, const SfmOptions& options) {
  const fs::path cache(cache_dir);
  const nlohmann::json key = OptionsJson(options);
  const fs::path rec_path = cache / "record.json", cam_path = cache / "cameras.npz";
  if (fs::exists(rec_path)) {
    const nlohmann::json j = ReadJsonFile(rec_path.string());
    if (j.value("options", nlohmann::json()) == key && j.contains("record")) {
      SfmCameras c;
      c.record = RecordFromJson(j["record"]);
      c.record.cached = true;
      if (c.record.ok) {
        const NpzMap m = ReadNpz(cam_path.string());
        const auto it = m.find("cam_from_world");
        if (it != m.end()) {
          for (const Eigen::MatrixXd& M : it->second.ToMatricesXd()) c.cam_from_world.push_back(M);
          if (static_cast<int>(c.cam_from_world.size()) == obs.num_frames) return c;
        }
      } else {
        return c;
      }
    }
  }
  fs::create_directories(cache);
  SfmCameras c = Reconstruct(body, seq_dir, obs, cache / "work", options);
  // COLMAP's log stays beside the record (colmap.log), the rest of the work files go.
  std::error_code ec;
  fs::remove(cache / "colmap.log", ec);
  if (fs::exists(cache / "work" / "colmap.log")) fs::rename(cache / "work" / "colmap.log", cache / "colmap.log", ec);
  fs::remove_all(cache / "work");
  if (c.record.ok) {
    NpzMap m;
    std::vector<double> v;
    for (const Eigen::Matrix4d& M : c.cam_from_world)
      for (int r = 0; r < 4; ++r)
        for (int k = 0; k < 4; ++k) v.push_back(M(r, k));
    m["cam_from_world"] = NdArray::From<double>({static_cast<int64_t>(c.cam_from_world.size()), 4, 4}, v);
    WriteNpz(cam_path.string(), m);
  }
  WriteJsonFile(rec_path.string(), nlohmann::json{{"options", key}, {"record", RecordJson(c.record)}});
  return c;
}

std::string ParallaxFailure(const std::vector<Eigen::Vector3d>& centres, const std::vector<Eigen::Vector3d>& points, double min_ratio,
                            double* ratio) {
  *ratio = 0;
  if (centres.empty() || points.empty()) return "no parallax: no registered cameras or no points";
  Eigen::Vector3d cmean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& c : centres) cmean += c;
  cmean /= static_cast<double>(centres.size());
  double spread = 0;
  for (const Eigen::Vector3d& c : centres) spread += (c - cmean).squaredNorm();
  spread = std::sqrt(spread / centres.size());
  std::vector<double> depth;
  for (const Eigen::Vector3d& p : points) depth.push_back((p - cmean).norm());
  const double scene_depth = Median(depth);
  *ratio = scene_depth > 0 ? spread / scene_depth : 0;
  if (*ratio >= min_ratio) return "";
  char b[200];
  std::snprintf(b, sizeof(b), "no parallax: the camera centres spread %.4f of the scene depth (minimum %.3g)", *ratio, min_ratio);
  return b;
}

std::string PanFailure(const std::vector<Eigen::Matrix3d>& rotations, double baseline_ratio, double min_per_rad, double* turn_rad) {
  *turn_rad = 0;
  if (rotations.empty()) return "";
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const Eigen::Matrix3d& R : rotations) sum += R;
  const Eigen::Matrix3d mean = rot::ProjectToRotation<double>(sum);
  double sq = 0;
  for (const Eigen::Matrix3d& R : rotations) sq += std::pow(rot::GeodesicAngle<double>(R, mean), 2);
  *turn_rad = std::sqrt(sq / rotations.size());
  if (baseline_ratio >= min_per_rad * *turn_rad) return "";
  char b[260];
  std::snprintf(b, sizeof(b),
                "no parallax: a pan; the cameras turn %.1f deg (RMS) but their centres spread only %.4f of the scene depth "
                "(%.3f per radian, minimum %.3g)",
                *turn_rad * 180 / M_PI, baseline_ratio, baseline_ratio / *turn_rad, min_per_rad);
  return b;
}

CameraPathErrors CompareCameraPaths(const std::vector<Eigen::Matrix4d>& est, const std::vector<Eigen::Matrix4d>& gt) {
  if (est.size() != gt.size() || est.empty())
    throw MakeError("CompareCameraPaths: ", est.size(), " cameras against ", gt.size(), " true ones");
  const int T = static_cast<int>(est.size());
  CameraPathErrors e;
  std::vector<double> rot, cen;
  Eigen::Matrix3Xd src(3, T), dst(3, T);
  // The world gauge: the rotation G that best maps the estimated world onto the true one
  // (chordal mean of R_est_t^T R_true_t, projected onto SO(3)).
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (int t = 0; t < T; ++t) sum += est[t].topLeftCorner<3, 3>().transpose() * gt[t].topLeftCorner<3, 3>();
  const Eigen::Matrix3d G = rot::ProjectToRotation<double>(sum);
  for (int t = 0; t < T; ++t) {
    const Eigen::Matrix3d Re = est[t].topLeftCorner<3, 3>() * G;
    rot.push_back(rot::GeodesicAngle<double>(Re, Eigen::Matrix3d(gt[t].topLeftCorner<3, 3>())) * 180.0 / M_PI);
    src.col(t) = -est[t].topLeftCorner<3, 3>().transpose() * est[t].topRightCorner<3, 1>();
    dst.col(t) = -gt[t].topLeftCorner<3, 3>().transpose() * gt[t].topRightCorner<3, 1>();
    if (t > 0) e.path_length_m += (dst.col(t) - dst.col(t - 1)).norm();
  }
  // A still camera has no shape to align: only its position (and no scale) is compared.
  const bool still = (src.colwise() - src.rowwise().mean()).norm() < 1e-9 || (dst.colwise() - dst.rowwise().mean()).norm() < 1e-9;
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  if (!still) A = Eigen::umeyama(src, dst, true);
  else A.topRightCorner<3, 1>() = dst.rowwise().mean() - src.rowwise().mean();
  e.scale = std::cbrt(A.topLeftCorner<3, 3>().determinant());
  for (int t = 0; t < T; ++t) cen.push_back((A.topLeftCorner<3, 3>() * src.col(t) + A.topRightCorner<3, 1>() - dst.col(t)).norm());
  e.rot_median_deg = Median(rot);
  e.rot_max_deg = *std::max_element(rot.begin(), rot.end());
  e.centre_median_m = Median(cen);
  e.centre_max_m = *std::max_element(cen.begin(), cen.end());
  return e;
}

}  // namespace glamr::eval

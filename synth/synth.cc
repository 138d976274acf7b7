#include "synth/synth.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <cerrno>
#include <cstdlib>
#include <signal.h>
#include <unistd.h>

#include "eval/metrics.h"
#include "render/camera.h"
#include "render/gltf_scene.h"
#include "render/renderer.h"
#include "render/video.h"
#include "src/body/body_io.h"
#include "src/core/checksum.h"
#include "src/core/config.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/npy.h"
#include "src/core/progress.h"
#include "src/core/rotation.h"
#include "src/core/validate.h"
#include "src/motion/clip_io.h"
#include "src/motion/library.h"
#include "src/motion/procedural.h"
#include "src/motion/resample.h"
#include "synth/random.h"
#include "synth/raycast.h"

namespace glamr::synth {
namespace fs = std::filesystem;

const std::array<int, 17> kH36mLikeJoints = {0, 1, 2, 4, 5, 7, 8, 3, 9, 12, 15, 16, 17, 18, 19, 20, 21};

namespace {

constexpr int kOccluderIdBase = 100;

JointMat FramePose(const MotionClip& c, int t) {
  JointMat p;
  p.row(0) = c.root_orient.row(t);
  for (int j = 1; j < kNumJoints; ++j) p.row(j) = c.pose_body.block<1, 3>(t, 3 * (j - 1));
  return p;
}

// Rotates a clip about world z by dphi and moves it so that frame 0's pelvis is at `start_xy`.
// `rest_pelvis` is the body's rest pelvis (SMPL translation semantics).
void PlaceClip(MotionClip* c, double dphi, const Eigen::Vector2d& start_xy, const Eigen::Vector3d& rest_pelvis) {
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(dphi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (int t = 0; t < c->num_frames(); ++t) {
    const Eigen::Matrix3d R = rot::AxisAngleToMatrix<double>(c->root_orient.row(t).transpose());
    c->root_orient.row(t) = rot::MatrixToAxisAngle<double>(Rz * R).transpose();
    const Eigen::Vector3d pelvis = c->trans.row(t).transpose() + rest_pelvis;
    c->trans.row(t) = (Rz * pelvis - rest_pelvis).transpose();
  }
  const Eigen::Vector3d p0 = c->trans.row(0).transpose() + rest_pelvis;
  for (int t = 0; t < c->num_frames(); ++t) {
    c->trans(t, 0) += start_xy.x() - p0.x();
    c->trans(t, 1) += start_xy.y() - p0.y();
  }
}

MotionClip SliceClip(const MotionClip& c, int start, int frames) {
  MotionClip o = c;
  const int avail = c.num_frames() - start;
  o.trans.resize(frames, 3);
  o.root_orient.resize(frames, 3);
  o.pose_body.resize(frames, 69);
  for (int t = 0; t < frames; ++t) {
    const int s = start + std::min(t, avail - 1);  // holds the last frame when the clip is short
    o.trans.row(t) = c.trans.row(s);
    o.root_orient.row(t) = c.root_orient.row(s);
    o.pose_body.row(t) = c.pose_body.row(s);
  }
  return o;
}

std::mutex g_index_mu;
std::map<std::string, std::vector<LibraryEntry>> g_index_cache;

const std::vector<LibraryEntry>& LibraryIndexCached(const std::string& dir) {
  std::lock_guard<std::mutex> lock(g_index_mu);
  auto it = g_index_cache.find(dir);
  if (it == g_index_cache.end()) it = g_index_cache.emplace(dir, ReadLibraryIndex(dir)).first;
  return it->second;
}

MotionClip PersonMotion(const PersonSpec& p, int person, int frames, double fps, uint64_t seed, const BodyModel& body) {
  Rng rng(DeriveSeed(seed, "person", static_cast<uint64_t>(person)));
  MotionClip clip;
  const double heading = (p.heading_deg + rng.Uniform(-1, 1) * p.heading_jitter_deg) * M_PI / 180.0;
  const double ja = rng.Uniform(0, 2 * M_PI), jr = p.start_jitter_m * std::sqrt(rng.Uniform());
  const Eigen::Vector2d start = p.start_xy + jr * Eigen::Vector2d(std::cos(ja), std::sin(ja));
  if (p.motion == "procedural") {
    ProceduralMotionOptions o;
    o.seed = rng.NextU64();
    o.duration_s = (frames + 2) / fps;
    o.fps = fps;
    o.gait = p.gait;
    o.speed_scale = p.speed_scale;
    o.max_turn_rate_deg_s = p.max_turn_rate_deg_s;
    o.start_x_m = start.x();
    o.start_y_m = start.y();
    o.start_heading_rad = heading;
    // Bounded: the walker steers to stay inside the circle around the spec's `start` (the
    // capture area); it starts at the jittered start.
    o.area_radius_m = p.area_radius_m;
    o.area_x_m = p.start_xy.x();
    o.area_y_m = p.start_xy.y();
    return SliceClip(ProceduralMotion(o), 0, frames);
  }
  if (p.motion == "clip") {
    clip = ResampleClip(ReadClipNpz(p.clip), fps);
  } else {  // mocap
    const std::vector<LibraryEntry>& index = LibraryIndexCached(p.library);
    std::vector<const LibraryEntry*> pool;
    for (const LibraryEntry& e : index) {
      if (p.split != "all" && e.split != p.split) continue;
      if (!p.clip.empty() && e.name != p.clip) continue;
      pool.push_back(&e);
    }
    if (pool.empty())
      throw MakeError(p.library, ": no clip ", p.clip.empty() ? "" : "named '" + p.clip + "' ", "in split '", p.split, "'");
    std::vector<const LibraryEntry*> long_enough;
    for (const LibraryEntry* e : pool)
      if (e->frames * fps / e->fps >= frames) long_enough.push_back(e);
    const auto& from = long_enough.empty() ? pool : long_enough;
    const LibraryEntry* pick = from[static_cast<size_t>(rng.UniformInt(0, static_cast<int>(from.size()) - 1))];
    clip = ResampleClip(ReadClipNpz((fs::path(p.library) / pick->file).string()), fps);
  }
  int start_frame = p.clip_start_frame;
  if (start_frame < 0) start_frame = rng.UniformInt(0, std::max(0, clip.num_frames() - frames));
  if (start_frame >= clip.num_frames()) throw MakeError("clip '", clip.name, "' has only ", clip.num_frames(), " frames, clip_start_frame is ", start_frame);
  clip = SliceClip(clip, start_frame, frames);
  const Eigen::Vector3d rest_pelvis = RestJoints(body, Eigen::VectorXd::Zero(std::min(10, body.num_betas()))).row(0).transpose();
  const Quat q0 = rot::AxisAngleToQuat<double>(clip.root_orient.row(0).transpose());
  PlaceClip(&clip, heading - eval::RootHeading(q0), start, rest_pelvis);
  return clip;
}

// An occluder: a mesh in its own frame (base centre at the origin, z up) and its placement.
struct Occluder {
  OccluderSpec spec;
  RowMatX3d local;
  RowMatX3i faces;
  std::shared_ptr<const render::StaticScene> gltf;
  double path_length = 0;

  Eigen::Matrix4d WorldFromLocal(double time_s) const {
    Eigen::Vector2d xy = spec.position;
    if (spec.path.size() >= 2 && path_length > 0) {
      // Back and forth along the polyline at speed_mps.
      double s = std::fmod(spec.speed_mps * time_s, 2 * path_length);
      if (s > path_length) s = 2 * path_length - s;
      for (size_t i = 0; i + 1 < spec.path.size(); ++i) {
        const double seg = (spec.path[i + 1] - spec.path[i]).norm();
        if (s <= seg || i + 2 == spec.path.size()) {
          xy = spec.path[i] + (seg > 0 ? std::min(s / seg, 1.0) : 0.0) * (spec.path[i + 1] - spec.path[i]);
          break;
        }
        s -= seg;
      }
    }
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(spec.yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    m.block<2, 1>(0, 3) = xy;
    return m;
  }
};

void BoxGeometry(const Eigen::Vector3d& size, RowMatX3d* v, RowMatX3i* f) {
  const render::Mesh m = render::BoxMesh(Eigen::Vector3d(-size.x() / 2, -size.y() / 2, 0),
                                         Eigen::Vector3d(size.x() / 2, size.y() / 2, size.z()));
  *v = m.vertices_world;
  *f = m.faces;
}

void PillarGeometry(double r, double h, RowMatX3d* v, RowMatX3i* f) {
  const int n = 24;
  v->resize(2 * n + 2, 3);
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    v->row(i) << r * std::cos(a), r * std::sin(a), 0;
    v->row(n + i) << r * std::cos(a), r * std::sin(a), h;
  }
  v->row(2 * n) << 0, 0, 0;
  v->row(2 * n + 1) << 0, 0, h;
  f->resize(4 * n, 3);
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    f->row(4 * i + 0) << i, j, n + j;
    f->row(4 * i + 1) << i, n + j, n + i;
    f->row(4 * i + 2) << 2 * n, j, i;                // bottom, facing down
    f->row(4 * i + 3) << 2 * n + 1, n + i, n + j;    // top, facing up
  }
}

std::vector<Occluder> BuildOccluders(const SynthSpec& spec) {
  std::vector<Occluder> out;
  for (const OccluderSpec& o : spec.occluders) {
    Occluder oc;
    oc.spec = o;
    if (o.type == "box" || o.type == "wall") {
      BoxGeometry(o.size, &oc.local, &oc.faces);
    } else if (o.type == "pillar") {
      PillarGeometry(o.radius_m, o.height_m, &oc.local, &oc.faces);
    } else {
      oc.gltf = render::LoadGltfScene(o.file);
      std::vector<Eigen::Vector3d> vs;
      std::vector<Eigen::Vector3i> fs;
      for (const render::ScenePrimitive& p : oc.gltf->primitives) {
        const int base = static_cast<int>(vs.size());
        for (size_t i = 0; i + 2 < p.positions.size(); i += 3)
          vs.emplace_back(o.scale * p.positions[i], o.scale * p.positions[i + 1], o.scale * p.positions[i + 2]);
        for (size_t i = 0; i + 2 < p.indices.size(); i += 3)
          fs.emplace_back(base + static_cast<int>(p.indices[i]), base + static_cast<int>(p.indices[i + 1]),
                          base + static_cast<int>(p.indices[i + 2]));
      }
      oc.local.resize(static_cast<Eigen::Index>(vs.size()), 3);
      for (size_t i = 0; i < vs.size(); ++i) oc.local.row(static_cast<Eigen::Index>(i)) = vs[i].transpose();
      oc.faces.resize(static_cast<Eigen::Index>(fs.size()), 3);
      for (size_t i = 0; i < fs.size(); ++i) oc.faces.row(static_cast<Eigen::Index>(i)) = fs[i].transpose();
    }
    for (size_t i = 0; i + 1 < o.path.size(); ++i) oc.path_length += (o.path[i + 1] - o.path[i]).norm();
    out.push_back(std::move(oc));
  }
  return out;
}

RowMatX3d Transform(const Eigen::Matrix4d& m, const RowMatX3d& v) {
  return (v * m.topLeftCorner<3, 3>().transpose()).rowwise() + m.block<3, 1>(0, 3).transpose();
}

// AR(1) noise with unit stationary variance: x_t = rho x_{t-1} + sqrt(1 - rho^2) e_t.
class Ar1 {
 public:
  Ar1(int dims, double corr_frames, Rng* rng) : x_(Eigen::VectorXd::Zero(dims)), rng_(rng) {
    rho_ = corr_frames > 0 ? std::exp(-1.0 / corr_frames) : 0.0;
    for (int i = 0; i < dims; ++i) x_[i] = rng_->Normal();
  }
  const Eigen::VectorXd& Next() {
    const double k = std::sqrt(1 - rho_ * rho_);
    for (Eigen::Index i = 0; i < x_.size(); ++i) x_[i] = rho_ * x_[i] + k * rng_->Normal();
    return x_;
  }

 private:
  Eigen::VectorXd x_;
  double rho_ = 0;
  Rng* rng_;
};

Eigen::Vector2d Project(const Eigen::Matrix3d& K, const Mat34& cw, const Eigen::Vector3d& x, double* depth = nullptr) {
  const Eigen::Vector3d c = cw.leftCols<3>() * x + cw.col(3);
  if (depth) *depth = c.z();
  if (c.z() <= 1e-6) return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  const Eigen::Vector3d p = K * c;
  return p.head<2>() / p.z();
}

}  // namespace

void InstanceMask(const void* instance_mat, int max_value, void* mask_mat) {
  const cv::Mat& ids = *static_cast<const cv::Mat*>(instance_mat);
  if (ids.type() != CV_32S) throw Error("InstanceMask: the instance buffer is not CV_32S");
  // Renderer ids: person p -> p, occluder k -> kOccluderIdBase + k, nothing -> kNoInstance (-1).
  static_assert(kMaskOccluderBase == kOccluderIdBase + 1 && render::kNoInstance == -1, "mask values are renderer ids + 1");
  cv::Mat plus_one = ids + 1;
  plus_one.convertTo(*static_cast<cv::Mat*>(mask_mat), max_value < 256 ? CV_8U : CV_16U);
}

Sequence SimulateSequence(const SynthSpec& spec, int index, uint64_t seed, const FrameSink& sink) {
  const int P = static_cast<int>(spec.people.size()), T = spec.frames;
  Sequence s;
  s.num_people = P;
  s.num_frames = T;
  s.fps = spec.fps;
  s.seed = seed;
  s.full_width = spec.camera.width;
  s.full_height = spec.camera.height;
  (void)index;

  // Bodies and motions.
  std::vector<const BodyModel*> bodies;
  std::vector<Eigen::VectorXd> betas;
  std::vector<std::unique_ptr<BodyPoser>> posers;
  for (int p = 0; p < P; ++p) {
    const PersonSpec& ps = spec.people[p];
    bodies.push_back(&BodyModelByName(ps.body));
    Eigen::VectorXd b = Eigen::VectorXd::Zero(std::min(10, bodies[p]->num_betas()));
    for (size_t k = 0; k < ps.betas.size() && static_cast<Eigen::Index>(k) < b.size(); ++k) b[static_cast<Eigen::Index>(k)] = ps.betas[k];
    betas.push_back(b);
    posers.push_back(std::make_unique<BodyPoser>(*bodies[p], b));
    MotionClip c = PersonMotion(ps, p, T, spec.fps, seed, *bodies[p]);
    c.betas = b;
    s.motion_sources.push_back(c.source.empty() ? c.name : c.source);
    s.motion_licences.push_back(c.licence);
    s.motion.push_back(std::move(c));
  }

  // World joints and (lazily) vertices.
  s.joints_world.assign(P, std::vector<JointMat>(T));
  for (int p = 0; p < P; ++p)
    for (int t = 0; t < T; ++t)
      s.joints_world[p][t] = posers[p]->Joints(FramePose(s.motion[p], t), s.motion[p].trans.row(t).transpose());

  // Cameras.
  std::vector<Eigen::Vector3d> track(T);
  for (int t = 0; t < T; ++t) track[t] = s.joints_world[spec.camera.track_person][t].row(0).transpose();
  s.cam_from_world = CameraPath(spec.camera, T, spec.fps, track, DeriveSeed(seed, "camera"));
  const Eigen::Matrix3d K_full = FullIntrinsics(spec.camera);
  s.K_full.assign(T, K_full);

  std::vector<Occluder> occluders = BuildOccluders(spec);
  OcclusionTester tester;
  Rng det_rng(DeriveSeed(seed, "detections"));
  Rng kp_rng(DeriveSeed(seed, "keypoints"));
  Rng est_rng(DeriveSeed(seed, "estimates"));
  std::vector<int> burst_left(P, 0);

  const EstimateSpec& es = spec.estimates;
  std::vector<Ar1> n_depth, n_lat, n_root, n_pose, n_shape;
  std::vector<Eigen::VectorXd> shape_bias;
  for (int p = 0; p < P; ++p) {
    n_depth.emplace_back(1, es.correlation_frames, &est_rng);
    n_lat.emplace_back(2, es.correlation_frames, &est_rng);
    n_root.emplace_back(3, es.correlation_frames, &est_rng);
    n_pose.emplace_back(69, es.correlation_frames, &est_rng);
    n_shape.emplace_back(static_cast<int>(betas[p].size()), es.correlation_frames, &est_rng);
    Eigen::VectorXd sb(betas[p].size());
    for (Eigen::Index k = 0; k < sb.size(); ++k) sb[k] = es.shape_sigma * est_rng.Normal();
    shape_bias.push_back(sb);
  }

  // Allocate observation arrays.
  auto alloc = [&](auto& v, auto value) { v.assign(P, std::vector<std::decay_t<decltype(value)>>(T, value)); };
  alloc(s.visible, uint8_t{0});
  alloc(s.dropped, uint8_t{0});
  std::array<uint8_t, kNumJoints> zeros{};
  alloc(s.joint_visible, zeros);
  alloc(s.joint_in_crop, zeros);
  alloc(s.bbox, Eigen::Vector4d::Zero().eval());
  alloc(s.keypoints, Eigen::Matrix<double, kNumJoints, 3>::Zero().eval());
  alloc(s.est_root_cam, Eigen::Vector3d::Zero().eval());
  alloc(s.est_root_orient_cam, Eigen::Vector3d::Zero().eval());
  alloc(s.est_pose_body, Eigen::VectorXd::Zero(69).eval());
  alloc(s.est_betas, Eigen::VectorXd::Zero(10).eval());

  std::unique_ptr<render::Renderer> renderer;
  render::Scene scene;
  if (sink) {
    render::RendererOptions ro;
    renderer = std::make_unique<render::Renderer>(ro);
    scene.ground.pattern = spec.ground == "grid" ? render::GroundPattern::kGrid
                           : spec.ground == "none" ? render::GroundPattern::kNone
                                                   : render::GroundPattern::kChecker;
    scene.background_rgb = {0.86, 0.89, 0.93};
    if (!spec.scene.empty()) {
      render::SceneObject so;
      so.scene = render::LoadGltfScene(spec.scene);
      scene.objects.push_back(so);
    }
  }

  // Fixed surface samples per person for the unoccluded-area estimate.
  std::vector<std::vector<int>> samples(P);
  for (int p = 0; p < P; ++p) {
    const int n = bodies[p]->num_vertices(), k = 96;
    for (int i = 0; i < k; ++i) samples[p].push_back(static_cast<int>((static_cast<int64_t>(i) * n) / k));
  }

  // Error accumulators.
  double se_mpjpe = 0, se_pa = 0, se_depth = 0, se_root = 0, se_joint = 0, se_shape = 0;
  int n_err = 0, n_joint_axes = 0, n_shape_el = 0;
  std::vector<RowMatX3d> verts(P);

  for (int t = 0; t < T; ++t) {
    const Mat34& cw = s.cam_from_world[t];
    const Eigen::Matrix3d Rcw = cw.leftCols<3>();
    const Eigen::Vector3d cam_center = -Rcw.transpose() * cw.col(3);
    for (int p = 0; p < P; ++p) {
      posers[p]->Pose(FramePose(s.motion[p], t), s.motion[p].trans.row(t).transpose(), &verts[p]);
      tester.SetMesh(p, verts[p], bodies[p]->faces);
    }
    std::vector<RowMatX3d> occ_world(occluders.size());
    for (size_t k = 0; k < occluders.size(); ++k) {
      occ_world[k] = Transform(occluders[k].WorldFromLocal(t / spec.fps), occluders[k].local);
      tester.SetMesh(kOccluderIdBase + static_cast<int>(k), occ_world[k], occluders[k].faces);
    }
    tester.Commit();

    // The crop follows the target person's box in the full image.
    auto full_box = [&](int p) {
      Eigen::Vector4d b(1e18, 1e18, -1e18, -1e18);
      bool any = false;
      for (Eigen::Index i = 0; i < verts[p].rows(); ++i) {
        const Eigen::Vector2d u = Project(K_full, cw, verts[p].row(i).transpose());
        if (!u.allFinite()) continue;
        any = true;
        b[0] = std::min(b[0], u.x());
        b[1] = std::min(b[1], u.y());
        b[2] = std::max(b[2], u.x());
        b[3] = std::max(b[3], u.y());
      }
      return any ? b : Eigen::Vector4d(0, 0, 0, 0);
    };
    std::vector<Eigen::Vector4d> boxes(P);
    for (int p = 0; p < P; ++p) boxes[p] = full_box(p);
    const Eigen::Vector4d& tb = boxes[spec.crop.target_person];
    const CropWindow crop = OscillatingCrop(spec.crop, t, Eigen::Vector2d((tb[0] + tb[2]) / 2, (tb[1] + tb[3]) / 2),
                                            spec.camera.width, spec.camera.height);
    s.crops.push_back(crop);
    const Eigen::Matrix3d Kc = CropIntrinsics(K_full, crop);
    s.K_crop.push_back(Kc);
    s.K_assumed.push_back(spec.crop.assumed_intrinsics == "approximate" ? ApproximateCropIntrinsics(crop) : Kc);

    for (int p = 0; p < P; ++p) {
      // Joints: inside the crop, unoccluded.
      int inside17 = 0;
      for (int j = 0; j < kNumJoints; ++j) {
        const Eigen::Vector3d X = s.joints_world[p][t].row(j).transpose();
        const Eigen::Vector2d u = Project(Kc, cw, X);
        const bool in = u.allFinite() && u.x() >= -0.5 && u.y() >= -0.5 && u.x() < crop.width - 0.5 && u.y() < crop.height - 0.5;
        s.joint_in_crop[p][t][j] = in;
        s.joint_visible[p][t][j] = in && !tester.Occluded(cam_center, X, p);
      }
      for (int j : kH36mLikeJoints) inside17 += s.joint_in_crop[p][t][j];
      int unocc = 0, considered = 0;
      for (int i : samples[p]) {
        const Eigen::Vector3d X = verts[p].row(i).transpose();
        const Eigen::Vector2d u = Project(Kc, cw, X);
        if (!u.allFinite()) continue;
        ++considered;
        unocc += !tester.Occluded(cam_center, X, p);
      }
      const double unocc_frac = considered ? static_cast<double>(unocc) / considered : 0.0;
      const double box_frac = BoxFractionInside(boxes[p], crop);
      // Missed detections: bursts started at random.
      if (burst_left[p] == 0 && spec.detections.miss_rate > 0 && det_rng.Bernoulli(spec.detections.miss_rate))
        burst_left[p] = det_rng.UniformInt(spec.detections.burst_min, spec.detections.burst_max);
      s.dropped[p][t] = burst_left[p] > 0;
      if (burst_left[p] > 0) --burst_left[p];
      const bool vis = box_frac >= spec.visibility.min_bbox_fraction && inside17 >= spec.visibility.min_joints_inside &&
                       unocc_frac >= spec.visibility.min_unoccluded_fraction && !s.dropped[p][t];
      s.visible[p][t] = vis;

      // Noise processes advance every frame so that errors stay correlated in time.
      const double e_depth = n_depth[p].Next()[0];
      const Eigen::VectorXd e_lat = n_lat[p].Next();
      const Eigen::VectorXd e_root = n_root[p].Next();
      const Eigen::VectorXd e_pose = n_pose[p].Next();
      const Eigen::VectorXd e_shape = n_shape[p].Next();
      if (!vis) continue;

      // Box in crop pixels, clipped.
      const Eigen::Vector4d& fb = boxes[p];
      s.bbox[p][t] << std::max(fb[0] - crop.x0, -0.5), std::max(fb[1] - crop.y0, -0.5),
          std::min(fb[2] - crop.x0, crop.width - 0.5), std::min(fb[3] - crop.y0, crop.height - 0.5);
      for (int j = 0; j < kNumJoints; ++j) {
        const Eigen::Vector2d u = Project(Kc, cw, s.joints_world[p][t].row(j).transpose());
        const double nx = kp_rng.Normal() * spec.keypoints.noise_px, ny = kp_rng.Normal() * spec.keypoints.noise_px;
        s.keypoints[p][t].row(j) << u.x() + nx, u.y() + ny,
            !s.joint_in_crop[p][t][j] ? 0.0 : s.joint_visible[p][t][j] ? spec.keypoints.visible_conf : spec.keypoints.occluded_conf;
      }

      // Simulated stage-I estimates in the camera frame.
      const Eigen::Vector3d pelvis_c = Rcw * s.joints_world[p][t].row(0).transpose() + cw.col(3);
      const double z = pelvis_c.z();
      const double rel_sigma = es.depth_rel * std::max(1.0, z / es.depth_ref_m);
      Eigen::Vector3d est = pelvis_c * (1.0 + rel_sigma * e_depth);
      est.x() += est.z() / K_full(0, 0) * es.lateral_px * e_lat[0];
      est.y() += est.z() / K_full(1, 1) * es.lateral_px * e_lat[1];
      s.est_root_cam[p][t] = est;
      const Eigen::Matrix3d R_root = Rcw * rot::AxisAngleToMatrix<double>(s.motion[p].root_orient.row(t).transpose());
      const Eigen::Matrix3d R_est = rot::AxisAngleToMatrix<double>(e_root * (es.root_rot_deg * M_PI / 180.0)) * R_root;
      s.est_root_orient_cam[p][t] = rot::MatrixToAxisAngle<double>(R_est);
      Eigen::VectorXd pose(69);
      for (int j = 0; j < 23; ++j) {
        const Eigen::Vector3d aa = s.motion[p].pose_body.block<1, 3>(t, 3 * j).transpose();
        const Eigen::Vector3d n = e_pose.segment<3>(3 * j) * (es.joint_rot_deg * M_PI / 180.0);
        pose.segment<3>(3 * j) = rot::MatrixToAxisAngle<double>(rot::AxisAngleToMatrix<double>(n) * rot::AxisAngleToMatrix<double>(aa));
      }
      s.est_pose_body[p][t] = pose;
      Eigen::VectorXd b = Eigen::VectorXd::Zero(10);
      b.head(betas[p].size()) = betas[p] + shape_bias[p] + 0.1 * es.shape_sigma * e_shape;
      s.est_betas[p][t] = b;

      // Measure what was produced (camera frame, pelvis aligned).
      JointMat gt_pose = FramePose(s.motion[p], t);
      gt_pose.row(0) = rot::MatrixToAxisAngle<double>(R_root).transpose();
      JointMat est_pose;
      est_pose.row(0) = s.est_root_orient_cam[p][t].transpose();
      for (int j = 1; j < kNumJoints; ++j) est_pose.row(j) = pose.segment<3>(3 * (j - 1)).transpose();
      const JointMat Jg = ForwardKinematics(posers[p]->rest_joints(), bodies[p]->parents, gt_pose, Eigen::Vector3d::Zero());
      const JointMat Je = ForwardKinematics(RestJoints(*bodies[p], b.head(betas[p].size())), bodies[p]->parents, est_pose,
                                            Eigen::Vector3d::Zero());
      const Eigen::MatrixX3d A = Je.rowwise() - Je.row(0), B = Jg.rowwise() - Jg.row(0);
      se_mpjpe += 1000.0 * (A - B).rowwise().norm().mean();
      se_pa += eval::PaMpjpeFrame(A, B, 0);
      se_depth += std::pow((est.z() - z) / z, 2);
      se_root += std::pow(rot::GeodesicAngle<double>(R_est, R_root) * 180.0 / M_PI, 2);
      for (int j = 0; j < 23; ++j) {
        const Eigen::Matrix3d Rg = rot::AxisAngleToMatrix<double>(s.motion[p].pose_body.block<1, 3>(t, 3 * j).transpose());
        const Eigen::Matrix3d Re = rot::AxisAngleToMatrix<double>(pose.segment<3>(3 * j));
        const Eigen::Vector3d d = rot::MatrixToAxisAngle<double>(Re * Rg.transpose()) * 180.0 / M_PI;
        se_joint += d.squaredNorm();
        n_joint_axes += 3;
      }
      se_shape += (b.head(betas[p].size()) - betas[p]).squaredNorm();
      n_shape_el += static_cast<int>(betas[p].size());
      ++n_err;

      // An estimator run on the crop with the assumed intrinsics answers in the crop's own
      // virtual camera: its optical axis through the crop centre, its depth from apparent size
      // under the assumed focal length. This is what makes a swinging crop look like a moving
      // camera (Dynamic Human3.6M); the noise above was measured in the true camera.
      if (spec.crop.assumed_intrinsics == "approximate") {
        const Eigen::Matrix3d& Ka = s.K_assumed.back();
        const Eigen::Matrix3d R_virtual = VirtualCropRotation(Kc, Ka);
        const Eigen::Vector3d uvw = Kc * est;
        const double z_virtual = est.z() * Ka(0, 0) / Kc(0, 0);
        s.est_root_cam[p][t] = z_virtual * (Ka.inverse() * Eigen::Vector3d(uvw.x() / uvw.z(), uvw.y() / uvw.z(), 1.0));
        s.est_root_orient_cam[p][t] = rot::MatrixToAxisAngle<double>(R_virtual.transpose() * R_est);
      }
    }

    if (sink) {
      scene.meshes.clear();
      for (int p = 0; p < P; ++p) {
        render::Mesh m;
        m.vertices_world = verts[p];
        m.faces = bodies[p]->faces;
        m.color_rgb = render::PersonColor(p);
        m.instance_id = p;
        scene.meshes.push_back(std::move(m));
      }
      scene.objects.resize(spec.scene.empty() ? 0 : 1);  // the backdrop, then glTF occluders
      for (size_t k = 0; k < occluders.size(); ++k) {
        if (occluders[k].gltf) {
          render::SceneObject so;
          so.scene = occluders[k].gltf;
          so.world_from_scene = occluders[k].WorldFromLocal(t / spec.fps);
          so.world_from_scene.topLeftCorner<3, 3>() *= occluders[k].spec.scale;
          so.instance_id = kOccluderIdBase + static_cast<int>(k);
          scene.objects.push_back(so);
          continue;
        }
        render::Mesh m;
        m.vertices_world = occ_world[k];
        m.faces = occluders[k].faces;
        m.color_rgb = occluders[k].spec.color;
        m.phong = false;
        m.instance_id = kOccluderIdBase + static_cast<int>(k);
        scene.meshes.push_back(std::move(m));
      }
      render::Camera cam;
      cam.K = Kc;
      cam.cam_from_world = cw;
      cam.width = crop.width;
      cam.height = crop.height;
      render::ReadbackMask read;
      read.depth = false;
      read.instance = spec.output.masks;
      const render::FrameBuffers fb = renderer->RenderFrame(scene, cam, read);
      if (spec.output.masks) {
        cv::Mat mask;
        InstanceMask(&fb.instance, std::max(P, kMaskOccluderBase + static_cast<int>(occluders.size()) - 1), &mask);
        sink(t, &fb.bgr, &mask);
      } else {
        sink(t, &fb.bgr, nullptr);
      }
    }
  }

  EstimateErrors& e = s.errors;
  e.frames = n_err;
  if (n_err > 0) {
    e.mpjpe_mm = se_mpjpe / n_err;
    e.pa_mpjpe_mm = se_pa / n_err;
    e.root_depth_rel = std::sqrt(se_depth / n_err);
    e.root_rot_deg = std::sqrt(se_root / n_err);
    e.joint_rot_axis_deg = std::sqrt(se_joint / std::max(1, n_joint_axes));
    e.shape_rms = std::sqrt(se_shape / std::max(1, n_shape_el));
  }
  return s;
}

namespace {

template <class F> NdArray PackDouble(std::vector<int64_t> shape, F&& fill) {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  std::vector<double> v(static_cast<size_t>(n), 0.0);
  fill(v);
  return NdArray::From<double>(std::move(shape), v);
}

}  // namespace

void WriteSequenceArrays(const Sequence& s, const std::string& dir) {
  const int P = s.num_people, T = s.num_frames;
  NpzMap gt, obs;
  gt["fps"] = NdArray::From<double>({}, {s.fps});
  gt["trans"] = PackDouble({P, T, 3}, [&](std::vector<double>& v) {
    for (int p = 0; p < P; ++p)
      for (int t = 0; t < T; ++t)
        for (int k = 0; k < 3; ++k) v[(static_cast<size_t>(p) * T + t) * 3 + k] = s.motion[p].trans(t, k);
  });
  gt["root_orient"] = PackDouble({P, T, 3}, [&](std::vector<double>& v) {
    for (int p = 0; p < P; ++p)
      for (int t = 0; t < T; ++t)
        for (int k = 0; k < 3; ++k) v[(static_cast<size_t>(p) * T + t) * 3 + k] = s.motion[p].root_orient(t, k);
  });
  gt["pose_body"] = PackDouble({P, T, 69}, [&](std::vector<double>& v) {
    for (int p = 0; p < P; ++p)
      for (int t = 0; t < T; ++t)
        for (int k = 0; k < 69; ++k) v[(static_cast<size_t>(p) * T + t) * 69 + k] = s.motion[p].pose_body(t, k);
  });
  gt["betas"] = PackDouble({P, 10}, [&](std::vector<double>& v) {
    for (int p = 0; p < P; ++p)
      for (Eigen::Index k = 0; k < std::min<Eigen::Index>(10, s.motion[p].betas.size()); ++k) v[static_cast<size_t>(p) * 10 + k] = s.motion[p].betas[k];
  });
  gt["joints_world"] = PackDouble({P, T, kNumJoints, 3}, [&](std::vector<double>& v) {
    for (int p = 0; p < P; ++p)
      for (int t = 0; t < T; ++t)
        for (int j = 0; j < kNumJoints; ++j)
          for (int k = 0; k < 3; ++k) v[((static_cast<size_t>(p) * T + t) * kNumJoints + j) * 3 + k] = s.joints_world[p][t](j, k);
  });
  gt["cam_from_world"] = PackDouble({T, 4, 4}, [&](std::vector<double>& v) {
    for (int t = 0; t < T; ++t) {
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) v[static_cast<size_t>(t) * 16 + r * 4 + c] = s.cam_from_world[t](r, c);
      v[static_cast<size_t>(t) * 16 + 15] = 1.0;
    }
  });
  auto packK = [&](const std::vector<Eigen::Matrix3d>& Ks) {
    return PackDouble({T, 3, 3}, [&](std::vector<double>& v) {
      for (int t = 0; t < T; ++t)
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) v[static_cast<size_t>(t) * 9 + r * 3 + c] = Ks[t](r, c);
    });
  };
  gt["K"] = packK(s.K_crop);
  gt["K_full"] = packK(s.K_full);
  std::vector<int32_t> crop(static_cast<size_t>(T) * 4);
  for (int t = 0; t < T; ++t) {
    crop[4 * t] = s.crops[t].x0;
    crop[4 * t + 1] = s.crops[t].y0;
    crop[4 * t + 2] = s.crops[t].width;
    crop[4 * t + 3] = s.crops[t].height;
  }
  gt["crop_box"] = NdArray::From<int32_t>({T, 4}, crop);
  const int cw = s.crops.empty() ? s.full_width : s.crops[0].width, ch = s.crops.empty() ? s.full_height : s.crops[0].height;
  gt["image_size"] = NdArray::From<int32_t>({2}, {cw, ch});
  gt["full_image_size"] = NdArray::From<int32_t>({2}, {s.full_width, s.full_height});

  obs["fps"] = gt["fps"];
  obs["K"] = packK(s.K_assumed);
  obs["image_size"] = gt["image_size"];
  std::vector<bool> vis(static_cast<size_t>(P) * T), jv(static_cast<size_t>(P) * T * kNumJoints);
  for (int p = 0; p < P; ++p)
    for (int t = 0; t < T; ++t) {
      vis[static_cast<size_t>(p) * T + t] = s.visible[p][t];
      for (int j = 0; j < kNumJoints; ++j) jv[(static_cast<size_t>(p) * T + t) * kNumJoints + j] = s.joint_visible[p][t][j];
    }
  obs["visible"] = NdArray::From<bool>({P, T}, vis);
  obs["joint_visible"] = NdArray::From<bool>({P, T, kNumJoints}, jv);
  obs["bbox"] = PackDouble({P, T, 4}, [&](std::vector<double>& v) {
    for (int p = 0; p < P; ++p)
      for (int t = 0; t < T; ++t)
        for (int k = 0; k < 4; ++k) v[(static_cast<size_t>(p) * T + t) * 4 + k] = s.bbox[p][t][k];
  });
  obs["keypoints_2d"] = PackDouble({P, T, kNumJoints, 3}, [&](std::vector<double>& v) {
    for (int p = 0; p < P; ++p)
      for (int t = 0; t < T; ++t)
        for (int j = 0; j < kNumJoints; ++j)
          for (int k = 0; k < 3; ++k) v[((static_cast<size_t>(p) * T + t) * kNumJoints + j) * 3 + k] = s.keypoints[p][t](j, k);
  });
  auto pack3 = [&](const std::vector<std::vector<Eigen::Vector3d>>& a) {
    return PackDouble({P, T, 3}, [&](std::vector<double>& v) {
      for (int p = 0; p < P; ++p)
        for (int t = 0; t < T; ++t)
          for (int k = 0; k < 3; ++k) v[(static_cast<size_t>(p) * T + t) * 3 + k] = a[p][t][k];
    });
  };
  obs["est_root_cam"] = pack3(s.est_root_cam);
  obs["est_root_orient_cam"] = pack3(s.est_root_orient_cam);
  auto packN = [&](const std::vector<std::vector<Eigen::VectorXd>>& a, int n) {
    return PackDouble({P, T, n}, [&](std::vector<double>& v) {
      for (int p = 0; p < P; ++p)
        for (int t = 0; t < T; ++t)
          for (int k = 0; k < n; ++k) v[(static_cast<size_t>(p) * T + t) * n + k] = a[p][t][k];
    });
  };
  obs["est_pose_body"] = packN(s.est_pose_body, 69);
  obs["est_betas"] = packN(s.est_betas, 10);
  // Ground truth is never NaN: a non-finite input that slipped past the spec and clip checks
  // stops here instead of becoming a "complete" sequence.
  for (const auto& [name, a] : gt) RequireFiniteArray(a, dir + "/gt.npz: field '" + name + "' (generated)");
  WriteNpz(dir + "/gt.npz", gt);
  WriteNpz(dir + "/obs.npz", obs);
}

namespace {

std::string SeqName(int i) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "seq_%04d", i);
  return buf;
}

nlohmann::json ErrorsJson(const EstimateErrors& e) {
  return {{"visible_person_frames", e.frames},       {"mpjpe_mm", e.mpjpe_mm},
          {"pa_mpjpe_mm", e.pa_mpjpe_mm},           {"root_depth_rel_rms", e.root_depth_rel},
          {"root_rot_deg_rms", e.root_rot_deg},     {"joint_rot_axis_deg_rms", e.joint_rot_axis_deg},
          {"shape_rms", e.shape_rms}};
}

}  // namespace

std::vector<SequenceReport> RunSynth(const SynthSpec& spec, const SynthOptions& opt) {
  if (opt.out_dir.empty()) throw Error("glamr synth: --out DIR is required");
  if (opt.shard_count < 1 || opt.shard_index < 0 || opt.shard_index >= opt.shard_count)
    throw MakeError("--shard ", opt.shard_index, "/", opt.shard_count, ": need 0 <= I < N");
  const int n = opt.sequences > 0 ? opt.sequences : spec.sequences;
  const uint64_t base_seed = opt.override_seed ? opt.seed : spec.seed;
  fs::create_directories(opt.out_dir);
  // A complete sequence from another spec or seed would be kept as if it were this one's.
  {
    std::vector<std::string> stale;
    for (const auto& entry : fs::directory_iterator(opt.out_dir)) {
      const std::string name = entry.path().filename().string();
      if (!entry.is_directory() || name.rfind("seq_", 0) != 0 || name.find(".partial") != std::string::npos) continue;
      if (!fs::exists(entry.path() / "COMPLETE")) continue;
      std::string why;
      try {
        const nlohmann::json m = ReadJsonFile((entry.path() / "meta.json").string());
        if (!m.contains("spec") || m["spec"].get<std::string>() != spec.text) why = "another spec";
        else if (!m.contains("seed") || m["seed"].get<uint64_t>() != base_seed) why = "seed " + m.value("seed", nlohmann::json()).dump();
        else if (!m.contains("frames") || m["frames"].get<int>() != spec.frames) why = m.value("frames", nlohmann::json()).dump() + " frames";
      } catch (const std::exception& e) {
        why = std::string("an unreadable meta.json (") + e.what() + ")";
      }
      if (!why.empty()) stale.push_back(name + " (" + why + ")");
      if (!why.empty() && opt.force) fs::remove_all(entry.path());
    }
    if (!stale.empty() && !opt.force) {
      std::string list;
      for (size_t k = 0; k < stale.size() && k < 3; ++k) list += (k ? ", " : "") + stale[k];
      if (stale.size() > 3) list += ", ...";
      throw MakeError("glamr synth: ", opt.out_dir, " holds ", stale.size(), " sequence(s) made from another spec or seed than ",
                      spec.source, " with seed ", base_seed, ": ", list,
                      "; use another --out, or --force to delete and regenerate them");
    }
  }
  std::vector<int> mine;
  for (int i = 0; i < n; ++i)
    if (i % opt.shard_count == opt.shard_index) mine.push_back(i);
  std::vector<SequenceReport> reports;
  int todo = 0;
  for (int i : mine) todo += !fs::exists(fs::path(opt.out_dir) / SeqName(i) / "COMPLETE");
  Progress progress("synth", static_cast<int64_t>(todo) * spec.frames, opt.quiet);
  for (int i : mine) {
    SequenceReport rep;
    rep.index = i;
    const fs::path final_dir = fs::path(opt.out_dir) / SeqName(i);
    rep.dir = final_dir.string();
    // An interrupted run (Ctrl-C, a killed job) leaves SEQ.partial-PID behind; a later run of the
    // same sequence removes those of processes that are gone, so that no half-written sequence
    // stays beside the complete one. (Shards never share a sequence.)
    for (const auto& entry : fs::directory_iterator(opt.out_dir)) {
      const std::string name = entry.path().filename().string();
      const std::string prefix = SeqName(i) + ".partial-";
      if (!entry.is_directory() || name.rfind(prefix, 0) != 0) continue;
      const long pid = std::strtol(name.c_str() + prefix.size(), nullptr, 10);
      if (pid > 0 && pid != ::getpid() && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) fs::remove_all(entry.path());
    }
    if (fs::exists(final_dir / "COMPLETE")) {
      rep.skipped = true;
      reports.push_back(rep);
      continue;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const fs::path tmp = fs::path(opt.out_dir) / (SeqName(i) + ".partial-" + std::to_string(::getpid()));
    fs::remove_all(tmp);
    // A sequence that fails (a bad glTF occluder, a clip with NaN) removes its half-written
    // folder; declared before the video writer, so that ffmpeg has finished when it runs.
    struct RemoveUnlessDone {
      fs::path dir;
      bool done = false;
      ~RemoveUnlessDone() {
        std::error_code ec;
        if (!done) fs::remove_all(dir, ec);
      }
    } partial{tmp};
    fs::create_directories(tmp / "frames");
    if (spec.output.masks) fs::create_directories(tmp / "masks");
    const uint64_t seed = DeriveSeed(base_seed, "sequence", static_cast<uint64_t>(i));
    std::unique_ptr<render::Mp4Writer> video;
    if (spec.output.video) video = std::make_unique<render::Mp4Writer>((tmp / "video.mp4").string(), spec.fps);
    const std::string ext = spec.output.image_format;
    const std::vector<int> params = ext == "jpg" ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, spec.output.jpeg_quality}
                                                 : std::vector<int>{cv::IMWRITE_PNG_COMPRESSION, 1};
    FrameSink sink = nullptr;
    if (spec.output.frames || spec.output.video || spec.output.masks) {
      sink = [&](int t, const void* m, const void* mask) {
        const cv::Mat& bgr = *static_cast<const cv::Mat*>(m);
        if (spec.output.frames) {
          std::vector<uchar> buf;
          if (!cv::imencode("." + ext, bgr, buf, params)) throw MakeError("cannot encode frame ", t, " as ", ext);
          char name[32];
          std::snprintf(name, sizeof(name), "%06d.%s", t, ext.c_str());
          AtomicWriteFile((tmp / "frames" / name).string(), buf.data(), buf.size());
        }
        if (mask) {
          std::vector<uchar> buf;
          if (!cv::imencode(".png", *static_cast<const cv::Mat*>(mask), buf)) throw MakeError("cannot encode mask ", t, " as png");
          char name[32];
          std::snprintf(name, sizeof(name), "%06d.png", t);
          AtomicWriteFile((tmp / "masks" / name).string(), buf.data(), buf.size());
        }
        if (video) video->Write(bgr);
        progress.Advance();
      };
    }
    Sequence seq = SimulateSequence(spec, i, seed, sink);
    if (!sink) progress.Advance(spec.frames);
    if (video) video->Close();
    WriteSequenceArrays(seq, tmp.string());
    int vis = 0;
    for (const auto& v : seq.visible) vis += static_cast<int>(std::count(v.begin(), v.end(), 1));
    rep.visible_fraction = static_cast<double>(vis) / (seq.num_people * seq.num_frames);
    rep.errors = seq.errors;
    nlohmann::json meta;
    meta["tool"] = "glamr";
    meta["version"] = GLAMR_VERSION;
    meta["spec_file"] = spec.source;
    meta["spec"] = spec.text;
    meta["spec_crc32"] = Crc32Hex(Crc32(spec.text.data(), spec.text.size()));
    meta["sequence_index"] = i;
    meta["seed"] = base_seed;
    meta["sequence_seed"] = seed;
    meta["frames"] = spec.frames;
    meta["fps"] = spec.fps;
    meta["image_format"] = ext;
    meta["visible_fraction"] = rep.visible_fraction;
    meta["estimate_errors"] = ErrorsJson(seq.errors);
    nlohmann::json people = nlohmann::json::array();
    for (int p = 0; p < seq.num_people; ++p)
      people.push_back({{"motion", seq.motion[p].name}, {"source", seq.motion_sources[p]}, {"licence", seq.motion_licences[p]},
                        {"skeleton", seq.motion[p].skeleton}, {"body", spec.people[p].body}});
    meta["people"] = people;
    if (spec.output.masks) {
      nlohmann::json ids = nlohmann::json::object();
      for (int p = 0; p < seq.num_people; ++p) ids[std::to_string(1 + p)] = "person " + std::to_string(p);
      for (size_t k = 0; k < spec.occluders.size(); ++k)
        ids[std::to_string(kMaskOccluderBase + static_cast<int>(k))] = "occluder " + std::to_string(k) + " (" + spec.occluders[k].type + ")";
      meta["masks"] = {{"folder", "masks"}, {"background", 0}, {"ids", ids}};
    }
    WriteJsonFile((tmp / "meta.json").string(), meta);
    AtomicWriteFile((tmp / "COMPLETE").string(), std::string("ok\n"));
    fs::remove_all(final_dir);  // a stale incomplete folder from an interrupted run
    fs::rename(tmp, final_dir);
    partial.done = true;
    rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    reports.push_back(rep);
  }
  progress.Finish();
  return reports;
}

}  // namespace glamr::synth

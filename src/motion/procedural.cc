#include "src/motion/procedural.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/rotation.h"
#include "src/motion/foot_ground.h"

namespace glamr {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// splitmix64: a tiny generator whose output is fixed by the seed on every platform (the
// standard library's distributions are not).
class Rng {
 public:
  explicit Rng(uint64_t seed) : s_(seed ^ 0x5DEECE66DF00Dull) {}
  uint64_t Next() {
    uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double Uniform(double a, double b) { return a + (b - a) * (static_cast<double>(Next() >> 11) * (1.0 / 9007199254740992.0)); }

 private:
  uint64_t s_;
};

// Gait parameters; the jog values are blended in by g in [0, 1].
struct GaitParams {
  double stride_hz, hip_amp, knee_stance, knee_swing, ankle_push, arm_swing, elbow_base, elbow_amp, torso_yaw, lean,
      flight_m, step_scale;
};
GaitParams Blend(const GaitParams& a, const GaitParams& b, double g) {
  auto m = [g](double x, double y) { return x + g * (y - x); };
  return {m(a.stride_hz, b.stride_hz), m(a.hip_amp, b.hip_amp),     m(a.knee_stance, b.knee_stance),
          m(a.knee_swing, b.knee_swing), m(a.ankle_push, b.ankle_push), m(a.arm_swing, b.arm_swing),
          m(a.elbow_base, b.elbow_base), m(a.elbow_amp, b.elbow_amp), m(a.torso_yaw, b.torso_yaw),
          m(a.lean, b.lean),             m(a.flight_m, b.flight_m),     m(a.step_scale, b.step_scale)};
}

struct Segment {
  double end_s, turn_rate, gait;
};

Eigen::Vector3d Aa(const Mat3& R) { return rot::MatrixToAxisAngle<double>(R); }
Mat3 Rx(double a) { return rot::AxisAngleToMatrix<double>(Vec3(a, 0, 0)); }
Mat3 Ry(double a) { return rot::AxisAngleToMatrix<double>(Vec3(0, a, 0)); }
Mat3 Rz(double a) { return rot::AxisAngleToMatrix<double>(Vec3(0, 0, a)); }

}  // namespace

MotionClip ProceduralMotion(const ProceduralMotionOptions& o) {
  if (!(o.duration_s > 0) || !(o.fps > 0)) throw MakeError("procedural motion: duration_s (", o.duration_s, ") and fps (", o.fps, ") must be positive");
  if (o.gait != "walk" && o.gait != "jog" && o.gait != "mixed")
    throw MakeError("procedural motion: unknown gait '", o.gait, "' (walk, jog or mixed)");
  if (!(o.speed_scale > 0)) throw MakeError("procedural motion: speed_scale must be positive, got ", o.speed_scale);
  Rng rng(o.seed);
  // Style of this person: small per-seed changes of every amplitude.
  const double style = rng.Uniform(0.9, 1.1), arm_style = rng.Uniform(0.8, 1.2), cadence = rng.Uniform(0.95, 1.05);
  const GaitParams walk{0.9 * cadence, 22 * kDeg * style, 8 * kDeg, 55 * kDeg, 15 * kDeg, 18 * kDeg * arm_style,
                        15 * kDeg, 8 * kDeg, 4 * kDeg, 2 * kDeg, 0.0, 1.0};
  const GaitParams jog{1.4 * cadence, 30 * kDeg * style, 15 * kDeg, 95 * kDeg, 25 * kDeg, 30 * kDeg * arm_style,
                       80 * kDeg, 12 * kDeg, 6 * kDeg, 8 * kDeg, 0.05, 1.25};

  // Path segments: straight or turning, each with a gait (mixed switches between them).
  std::vector<Segment> segs;
  for (double t = 0; t < o.duration_s;) {
    const double len = rng.Uniform(2.0, 5.0);
    double rate = 0;
    if (rng.Uniform(0, 1) >= o.straight_probability) {
      const double r = rng.Uniform(20.0, std::max(20.0, o.max_turn_rate_deg_s)) * kDeg;
      rate = rng.Uniform(0, 1) < 0.5 ? -r : r;
    }
    double g = o.gait == "jog" ? 1.0 : 0.0;
    if (o.gait == "mixed") g = rng.Uniform(0, 1) < 0.5 ? 0.0 : 1.0;
    t += len;
    segs.push_back({t, rate, g});
  }

  const BodyModel& body = DefaultBodyModel();
  const FootGround feet(body);
  const JointMat& J = feet.rest_joints();
  const double leg_m = (J.row(1) - J.row(4)).norm() + (J.row(4) - J.row(7)).norm();
  const int T = std::max(1, static_cast<int>(std::lround(o.duration_s * o.fps)));
  const double dt = 1.0 / o.fps;
  const Mat3 base = rot::QuatToMatrix<double>(Quat(0.5, 0.5, 0.5, 0.5));

  MotionClip c;
  c.name = o.name.empty() ? "procedural/" + o.gait + "-" + std::to_string(o.seed) : o.name;
  c.source = "procedural";
  c.licence = "CC0";
  c.skeleton = "smpl";
  c.fps = o.fps;
  c.trans.resize(T, 3);
  c.root_orient.resize(T, 3);
  c.pose_body.resize(T, 69);
  c.betas = Eigen::VectorXd::Zero(body.num_betas());

  double x = o.start_x_m, y = o.start_y_m, heading = o.start_heading_rad, phase = rng.Uniform(0, 2 * kPi);
  double rate_s = 0, gait_s = segs.front().gait;  // smoothed turn rate and gait blend
  size_t seg = 0;
  const double tau = 0.6;  // smoothing time constant, seconds
  for (int f = 0; f < T; ++f) {
    const double time = f * dt;
    while (seg + 1 < segs.size() && time >= segs[seg].end_s) ++seg;
    const double a = f == 0 ? 1.0 : 1.0 - std::exp(-dt / tau);
    rate_s += a * (segs[seg].turn_rate - rate_s);
    gait_s += a * (segs[seg].gait - gait_s);
    const GaitParams p = Blend(walk, jog, gait_s);
    if (f > 0) {
      const double step_m = 2 * leg_m * std::sin(p.hip_amp) * p.step_scale * o.speed_scale;
      const double speed = 2 * step_m * p.stride_hz;
      heading += rate_s * dt;
      x += speed * dt * std::cos(heading);
      y += speed * dt * std::sin(heading);
      phase += 2 * kPi * p.stride_hz * dt;
    }
    JointMat pose = JointMat::Zero();
    for (int side = 0; side < 2; ++side) {  // 0 left, 1 right (half a stride later)
      const double ph = phase + side * kPi;
      const double fwd = std::sin(ph);                  // +1: this leg furthest forward
      const double swing = std::max(0.0, std::cos(ph));  // > 0 while the leg swings forward
      const double hip = -p.hip_amp * fwd;               // about the model's x: negative is forward
      const double knee = p.knee_stance + p.knee_swing * swing * swing;
      const double push = p.ankle_push * std::pow(std::max(0.0, -fwd) * std::max(0.0, -std::cos(ph + 0.6)), 2);
      const double ankle = -(hip + knee) * 0.85 + push - 0.1 * swing;
      pose.row(1 + side) = Aa(Rx(hip)).transpose();
      pose.row(4 + side) = Aa(Rx(knee)).transpose();
      pose.row(7 + side) = Aa(Rx(ankle)).transpose();
      // Arms hang down and swing against the leg of their own side.
      const double sgn = side == 0 ? 1.0 : -1.0;
      const double arm = p.arm_swing * fwd;
      pose.row(16 + side) = Aa(Rx(arm) * Rz(-sgn * 72 * kDeg)).transpose();
      const double elbow = p.elbow_base + p.elbow_amp * std::max(0.0, -fwd);
      pose.row(18 + side) = Aa(Ry(-sgn * elbow)).transpose();
    }
    const double s = std::sin(phase);
    pose.row(3) = Aa(Ry(p.torso_yaw / 2 * s) * Rx(p.lean)).transpose();
    pose.row(6) = Aa(Ry(p.torso_yaw / 2 * s)).transpose();
    pose.row(9) = Aa(Ry(p.torso_yaw / 2 * s)).transpose();
    pose.row(15) = Aa(Rx(-p.lean * 0.5)).transpose();
    const Mat3 root = Rz(heading) * base * Ry(-p.torso_yaw * s);
    pose.row(0) = Aa(root).transpose();
    const double lowest = feet.LowestZ(pose, Eigen::Vector3d(x, y, 0));
    const double flight = p.flight_m * std::pow(std::max(0.0, -std::cos(2 * phase)), 2);
    c.trans.row(f) << x, y, -lowest + flight;
    c.root_orient.row(f) = pose.row(0);
    for (int j = 1; j < kNumJoints; ++j) c.pose_body.block<1, 3>(f, 3 * (j - 1)) = pose.row(j);
  }
  return c;
}

}  // namespace glamr

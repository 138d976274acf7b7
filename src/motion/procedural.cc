#include "src/motion/procedural.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <deque>
#include <vector>

#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/rotation.h"
#include "src/core/validate.h"
#include "src/motion/foot_ground.h"

namespace glamr {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kGravity = 9.81;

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
  double Sign() { return Uniform(0, 1) < 0.5 ? -1.0 : 1.0; }

 private:
  uint64_t s_;
};

double Clamp01(double x) { return std::min(1.0, std::max(0.0, x)); }
double Smooth(double x) {  // smoothstep on [0, 1]
  x = Clamp01(x);
  return x * x * (3 - 2 * x);
}
double MinJerk(double s) {
  s = Clamp01(s);
  return s * s * s * (10 - 15 * s + 6 * s * s);
}
double Lerp(double a, double b, double u) { return a + u * (b - a); }

Vec3 Aa(const Mat3& R) { return rot::MatrixToAxisAngle<double>(R); }
Mat3 Rx(double a) { return rot::AxisAngleToMatrix<double>(Vec3(a, 0, 0)); }
Mat3 Ry(double a) { return rot::AxisAngleToMatrix<double>(Vec3(0, a, 0)); }
Mat3 Rz(double a) { return rot::AxisAngleToMatrix<double>(Vec3(0, 0, a)); }

// Per-person variation of the gait.
struct Style {
  double cadence, arms, width, walk_speed, jog_speed;
};

// Gait parameters at one pelvis speed (m/s): the walk blends into the jog between 1.8 and
// 2.3 m/s; amplitudes of the walk grow with speed from standing (0) to a normal walk.
struct Gait {
  double jog;         // 0 walk .. 1 jog
  double step_hz;     // steps per second
  double stance;      // fraction of a stride a foot is on the ground
  double width_m;     // lateral distance between the footprints
  double lift_m;      // ankle lift in swing (a full step)
  double heel_off, heel_strike;  // foot pitch at lift-off (about the ball) and touch-down (toes up), rad
  double pelvis_yaw, pelvis_list, sway_m, tilt;
  double arm, elbow, trunk;
  double compress;    // shortening of the stance leg at mid-stance (jog)
};

Gait GaitAt(double v, double turn_rate, const Style& st) {
  const double g = Smooth((v - 1.8) / 0.5), w = Clamp01(v / 1.3);
  Gait p;
  p.jog = g;
  // Cadence rises with speed less than the step length does (real walks: about 1.45 steps/s
  // at 0.8 m/s, 1.6 at 1.1 m/s).
  p.step_hz = st.cadence * (0.8 + 0.65 * std::min(v, 1.9) + 0.15 * std::max(0.0, v - 1.9) + 0.35 * g);
  p.step_hz = std::max(p.step_hz, st.cadence * (1.3 + 0.3 * std::min(1.0, std::abs(turn_rate) / (90 * kDeg))));
  p.stance = Lerp(0.76 - 0.1 * std::min(v, 1.4), 0.38, g);
  p.width_m = st.width * Lerp(0.12, 0.07, g);
  p.lift_m = Lerp(0.06 + 0.08 * std::min(1.0, 2 * w), 0.16, g);
  p.heel_off = Lerp(38, 30, g) * kDeg;
  p.heel_strike = Lerp(10 * w, 4, g) * kDeg;
  p.pelvis_yaw = Lerp(5 * std::min(1.0, 2 * w), 7, g) * kDeg;
  p.pelvis_list = Lerp(3 * w, 4, g) * kDeg;
  p.sway_m = Lerp(0.02 * w, 0.01, g);
  p.tilt = Lerp(3, 7, g) * kDeg;
  p.arm = st.arms * Lerp(22 * std::min(1.0, 3 * w), 32, g) * kDeg;
  p.elbow = Lerp(12 + 6 * w, 85, g) * kDeg;
  p.trunk = Lerp(2 * w, 8, g) * kDeg;
  p.compress = 0.06 * g;
  return p;
}

// ---------------------------------------------------------------------------------------------
// The path: pelvis position, heading, speed and turn rate per frame.

struct PathSample {
  double x = 0, y = 0, heading = 0, speed = 0, rate = 0, lean = 0;
};

struct Behaviour {
  enum Kind { kWalk, kTurn, kPause } kind = kWalk;
  double end_s = 0;    // walk: ends at this time
  double hold_s = 0;   // pause: seconds of standing still once stopped
  double speed = 0;    // walk, turn: target speed
  double rate = 0;     // walk: constant turn rate (a curve); turn: peak rate; rad/s, signed
  double heading = 0;  // turn: heading to reach
  bool steer = false;  // made by the area constraint
  double still_since = -1;  // pause: when the walker stood still; turn: when it began
};

class PathPlanner {
 public:
  PathPlanner(const ProceduralMotionOptions& o, const Style& st, Rng* rng, double fps)
      : o_(o), st_(st), rng_(rng), dt_(1.0 / fps), max_rate_(o.max_turn_rate_deg_s * kDeg) {}

  // Samples for frames [first, last]; frame 0 is at the options' start.
  // `steer` = false ignores the area (for finding the pre-roll's distance).
  std::vector<PathSample> Plan(int first, int last, bool steer = true) {
    const bool standing = rng_->Uniform(0, 1) < o_.start_standing_probability;
    const double v0 = SegmentSpeed();
    // Before frame 0 the walker starts from standing and walks straight (or stands), so that
    // frame 0 has a settled gait; the distance covered is taken off the start.
    Behaviour pre;
    pre.kind = standing ? Behaviour::kPause : Behaviour::kWalk;
    pre.speed = v0;
    pre.end_s = 0;
    pre.hold_s = 1e9;
    queue_.push_back(pre);
    heading_ = o_.start_heading_rad;
    std::vector<PathSample> out;
    for (int f = first; f <= last; ++f) {
      const double t = f * dt_;
      if (f == 0) {  // from now on the drawn behaviours
        queue_.clear();
        if (standing) {
          Behaviour b;
          b.kind = Behaviour::kPause;
          b.hold_s = rng_->Uniform(0.3, 1.5);
          queue_.push_back(b);
        } else {
          Behaviour b;
          b.speed = v0;
          b.end_s = rng_->Uniform(0.5, 2.5);
          queue_.push_back(b);
        }
      }
      if (f > first) Step(t, steer && f >= 0);
      PathSample s;
      s.x = x_, s.y = y_, s.heading = heading_, s.speed = v_, s.rate = rate_;
      const double lean_target = std::max(-12 * kDeg, std::min(12 * kDeg, std::atan(v_ * rate_ / kGravity)));
      lean_ += (lean_target - lean_) * (1 - std::exp(-dt_ / 0.2));
      s.lean = lean_;
      out.push_back(s);
    }
    const PathSample& at0 = out[static_cast<size_t>(-first)];
    const double dx = o_.start_x_m - at0.x, dy = o_.start_y_m - at0.y;
    for (PathSample& s : out) s.x += dx, s.y += dy;
    return out;
  }

  // Positions before the shift of Plan are relative to where the pre-roll began; the area
  // is kept in those coordinates by setting the origin so that frame 0 lands on the start.
  void SetOrigin(double x, double y) { x_ = x, y_ = y; }

 private:
  double SegmentSpeed() {
    bool jog = o_.gait == "jog";
    if (o_.gait == "mixed") jog = rng_->Uniform(0, 1) < 0.5;
    // People do not get up to their cruising speed in a small room.
    const double room = o_.area_radius_m > 0 ? std::min(1.0, std::max(0.8, 0.6 + 0.15 * o_.area_radius_m)) : 1.0;
    return room * (jog ? st_.jog_speed * rng_->Uniform(0.92, 1.08) : st_.walk_speed * rng_->Uniform(0.9, 1.1));
  }

  void DrawSegment(double t) {
    Behaviour b;
    const double u = rng_->Uniform(0, 1);
    if (u < o_.pause_probability) {
      b.kind = Behaviour::kPause;
      b.hold_s = rng_->Uniform(0.5, 1.5);
      queue_.push_back(b);
      if (rng_->Uniform(0, 1) < 0.4) {  // then turn on the spot
        Behaviour turn;
        turn.kind = Behaviour::kTurn;
        turn.heading = heading_ + rng_->Sign() * rng_->Uniform(60, 180) * kDeg;
        turn.rate = rng_->Uniform(0.6, 0.9) * max_rate_;
        turn.speed = 0;
        queue_.push_back(turn);
      }
      return;
    }
    b.speed = SegmentSpeed();
    if (rng_->Uniform(0, 1) < o_.straight_probability) {
      b.end_s = t + rng_->Uniform(1.5, 4.0);
    } else if (rng_->Uniform(0, 1) < 0.5) {  // a gentle curve
      b.end_s = t + rng_->Uniform(1.5, 3.5);
      b.rate = rng_->Sign() * std::min(max_rate_, rng_->Uniform(8, 25) * kDeg);
    } else {  // a turn
      b.kind = Behaviour::kTurn;
      b.heading = heading_ + rng_->Sign() * rng_->Uniform(40, 150) * kDeg;
      b.rate = rng_->Uniform(0.6, 1.0) * max_rate_;
      b.speed *= rng_->Uniform(0.65, 0.9);
    }
    queue_.push_back(b);
  }

  // Distance covered when braking from speed v with the speed dynamics of Step.
  double BrakingDistance(double v) const {
    double d = 0;
    for (int i = 0; i < 100000 && v > 0; ++i) {
      v = NextSpeed(v, 0);
      d += v * dt_;
    }
    return d;
  }
  double NextSpeed(double v, double target) const {
    const double dv = std::max(-kDecel * dt_, std::min(kAccel * dt_, (target - v) * dt_ / kSpeedTau));
    v += dv;
    if (target == 0 && v < 0.02) v = 0;
    return v;
  }

  // The area constraint: turn back toward the inside, or stop, pause and turn on the spot.
  void SteerBack(double t, bool walking_turn) {
    queue_.clear();
    const double rx = x_ - o_.area_x_m, ry = y_ - o_.area_y_m;
    const double inward = std::atan2(-ry, -rx) + rng_->Uniform(-50, 50) * kDeg;
    Behaviour turn;
    turn.kind = Behaviour::kTurn;
    turn.heading = heading_ + rot::WrapAngle(inward - heading_);
    turn.steer = true;
    if (walking_turn) {
      turn.rate = rng_->Uniform(0.75, 1.0) * max_rate_;
      turn.speed = std::min(v_, st_.walk_speed) * rng_->Uniform(0.75, 0.9);
    } else {
      Behaviour pause;
      pause.kind = Behaviour::kPause;
      pause.hold_s = rng_->Uniform(0.5, 1.5);
      pause.steer = true;
      queue_.push_back(pause);
      turn.rate = rng_->Uniform(0.75, 1.0) * max_rate_;
      turn.speed = 0;
    }
    queue_.push_back(turn);
    Behaviour walk;
    walk.speed = SegmentSpeed();
    walk.end_s = t + rng_->Uniform(1.0, 2.5);
    walk.steer = true;
    queue_.push_back(walk);
  }

  void Step(double t, bool drawn) {
    if (queue_.empty()) DrawSegment(t);
    const double cx = std::cos(heading_), cy = std::sin(heading_);
    if (drawn && o_.area_radius_m > 0) {
      const double rx = x_ - o_.area_x_m, ry = y_ - o_.area_y_m, R = o_.area_radius_m;
      const double along = rx * cx + ry * cy;
      const bool outward = along > 0;
      // Distance along the heading to a circle 0.25 m inside the edge: time to turn back.
      const double inner = std::max(0.05, R - 0.25);
      const double disc = along * along - (rx * rx + ry * ry - inner * inner);
      const double to_edge = disc > 0 ? std::max(0.0, -along + std::sqrt(disc)) : 0.0;
      if (!queue_.front().steer && outward && to_edge < 0.4 + 0.8 * v_) SteerBack(t, v_ > 0.3 && rng_->Uniform(0, 1) < 0.65);
      const double bd = BrakingDistance(v_) + 0.02;
      if (outward && std::hypot(rx + bd * cx, ry + bd * cy) > R - kAreaMargin) {
        Behaviour& b = queue_.front();
        if (!b.steer) SteerBack(t, false);
        brake_ = true;
      }
    }
    Behaviour& b = queue_.front();
    double v_target = b.speed, rate_target = 0;
    bool done = false;
    if (b.kind == Behaviour::kWalk) {
      rate_target = b.rate;
      done = t >= b.end_s;
    } else if (b.kind == Behaviour::kTurn) {
      const double rem = b.heading - heading_;
      rate_target = (rem > 0 ? 1.0 : -1.0) * std::min(std::abs(b.rate), std::sqrt(2 * kTurnAccel * std::abs(rem)));
      if (b.still_since < 0) b.still_since = t;  // (the start of the turn; a turn never takes more than 8 s)
      done = std::abs(rem) < 0.5 * kDeg || t - b.still_since > 8;
    } else {
      v_target = 0;
      if (v_ == 0 && std::abs(rate_) < 1e-3 && b.still_since < 0) b.still_since = t;
      done = b.still_since >= 0 && t - b.still_since >= b.hold_s;
    }
    if (brake_) {
      v_target = 0;
      if (v_ == 0) brake_ = false;
    }
    rate_target = std::max(-max_rate_, std::min(max_rate_, rate_target));
    rate_ += std::max(-kTurnAccel * dt_, std::min(kTurnAccel * dt_, rate_target - rate_));
    v_ = NextSpeed(v_, v_target);
    const double mid = heading_ + 0.5 * rate_ * dt_;
    x_ += v_ * dt_ * std::cos(mid);
    y_ += v_ * dt_ * std::sin(mid);
    heading_ += rate_ * dt_;
    if (drawn && o_.area_radius_m > 0) {
      // The hard limit: a step that would cross the edge slides along it instead (the feet
      // follow the path, so this bends the path without sliding a foot).
      const double rx = x_ - o_.area_x_m, ry = y_ - o_.area_y_m, r = std::hypot(rx, ry);
      const double limit = o_.area_radius_m - kEdgeKeep;
      if (r > limit) x_ = o_.area_x_m + rx * limit / r, y_ = o_.area_y_m + ry * limit / r;
    }
    if (done) queue_.pop_front();
  }

  static constexpr double kAccel = 1.0, kDecel = 1.4, kSpeedTau = 0.35;  // m/s^2, m/s^2, s
  static constexpr double kTurnAccel = 240 * kDeg;                       // rad/s^2
  static constexpr double kAreaMargin = 0.12;  // m from the edge where braking ends
  static constexpr double kEdgeKeep = 0.04;     // m the path always keeps from the edge (the pelvis sways 2 cm)

  const ProceduralMotionOptions& o_;
  Style st_;
  Rng* rng_;
  double dt_, max_rate_;
  std::deque<Behaviour> queue_;
  double x_ = 0, y_ = 0, heading_ = 0, v_ = 0, rate_ = 0, lean_ = 0;
  bool brake_ = false;
};

// ---------------------------------------------------------------------------------------------
// The body: rest geometry of the default body's legs and feet.

struct LegGeometry {
  int hip, knee, ankle, toe;
  Vec3 thigh, shin;      // rest bone vectors (canonical frame)
  double a, b, c;        // |v(k)|^2 = c + 2 (a cos k + b sin k) for the knee angle k
  double reach;          // longest hip-ankle distance
};

LegGeometry MakeLeg(const JointMat& J, int side) {
  LegGeometry g;
  g.hip = 1 + side, g.knee = 4 + side, g.ankle = 7 + side, g.toe = 10 + side;
  g.thigh = (J.row(g.knee) - J.row(g.hip)).transpose();
  g.shin = (J.row(g.ankle) - J.row(g.knee)).transpose();
  const Vec3& t = g.thigh;
  const Vec3& s = g.shin;
  g.a = t.y() * s.y() + t.z() * s.z();
  g.b = t.z() * s.y() - t.y() * s.z();
  g.c = t.squaredNorm() + s.squaredNorm() + 2 * t.x() * s.x();
  g.reach = std::sqrt(g.c + 2 * std::hypot(g.a, g.b));
  return g;
}

// Two-bone leg inverse kinematics. The hip (in the pelvis frame) and knee (a hinge about the
// thigh's x axis, positive = flexion) put the ankle at `ankle_world` (or as far toward it as
// the leg reaches) with the knee pointing along the foot; the ankle then gives the foot the
// world orientation `foot_world` (canonical frame to world).
void SolveLeg(const LegGeometry& g, const Mat3& root, const Vec3& hip_world, const Vec3& ankle_world, const Mat3& foot_world,
              Mat3* hip, Mat3* knee, Mat3* ankle) {
  const Vec3 d = ankle_world - hip_world;
  const double D = std::min(d.norm(), 0.9999 * g.reach);
  const double r = std::hypot(g.a, g.b);
  const double q = std::max(-1.0, std::min(1.0, (D * D - g.c) / (2 * r)));  // cos(k - atan2(b, a))
  const double k = std::max(0.0, std::atan2(g.b, g.a) + std::acos(q));
  *knee = Rx(k);
  const Vec3 v = g.thigh + *knee * g.shin;
  const Vec3 v_hat = v.normalized();
  const Vec3 u = (root.transpose() * d).normalized();
  const Vec3 ex(1, 0, 0);
  const Vec3 h0 = (ex - ex.dot(v_hat) * v_hat).normalized();
  Vec3 h1 = root.transpose() * foot_world * ex;
  h1 = (h1 - h1.dot(u) * u).normalized();
  Mat3 F0, F1;
  F0 << v_hat, h0, v_hat.cross(h0);
  F1 << u, h1, u.cross(h1);
  *hip = F1 * F0.transpose();
  *ankle = (root * *hip * *knee).transpose() * foot_world;
}

// Where a foot's ankle is for a footprint: `print` is the ground point under the ankle when the
// foot is flat; the foot pitches about its heel (pitch < 0, toes up) or its ball (pitch > 0,
// heel up), whose ground point stays fixed.
struct FootGeometry {
  Vec3 ankle;      // rest ankle (canonical)
  Vec3 ball, heel; // rest contact points on the sole (canonical)
  Vec3 ground;     // rest point of the sole under the ankle
};

Mat3 FootWorld(double yaw, double pitch, const Mat3& base) { return Rz(yaw) * base * Rx(pitch); }

Vec3 AnkleOfFootprint(const FootGeometry& fg, const Mat3& base, const Eigen::Vector2d& print, double yaw, double pitch) {
  const Vec3 p0(print.x(), print.y(), 0);
  const Mat3 flat = Rz(yaw) * base;
  const Vec3& pivot_rest = pitch < 0 ? fg.heel : fg.ball;
  const Vec3 pivot = p0 + flat * (pivot_rest - fg.ground);
  return pivot + FootWorld(yaw, pitch, base) * (fg.ankle - pivot_rest);
}

struct FootState {
  bool stance = true;
  Eigen::Vector2d print = Eigen::Vector2d::Zero();
  double yaw = 0;
  double td_phase = 0, td_time = -1e9, td_pitch = 0;
  double lo_phase = 0, land_phase = 0, lo_pitch = 0, lo_yaw = 0, lo_toe = 0;
  Vec3 lo_ankle = Vec3::Zero();
  Eigen::Vector2d lo_print = Eigen::Vector2d::Zero(), target = Eigen::Vector2d::Zero();
  double target_yaw = 0;
};

struct FootFrame {
  Vec3 ankle = Vec3::Zero();
  double yaw = 0, pitch = 0, toe = 0, stance_progress = 0;
  bool stance = true;
};

struct BodyFrame {
  double phase = 0;
  Eigen::Vector2d pelvis_xy = Eigen::Vector2d::Zero();
  Mat3 root = Mat3::Identity();
  FootFrame foot[2];
  Gait gait;
};

}  // namespace

MotionClip ProceduralMotion(const ProceduralMotionOptions& o) {
  if (!(o.duration_s > 0) || !(o.fps > 0)) throw MakeError("procedural motion: duration_s (", o.duration_s, ") and fps (", o.fps, ") must be positive");
  // The frame count is an int: --duration 1e9 overflowed it and wrote a 1-frame clip (exit 0).
  // A million frames is the benchmark spec's limit too.
  if (!(o.duration_s * o.fps <= 1e6))
    throw MakeError("procedural motion: ", ShortNumber(o.duration_s), " s at ", ShortNumber(o.fps), " fps is ",
                    ShortNumber(o.duration_s * o.fps), " frames, more than the largest supported, 1e+06");
  if (o.gait != "walk" && o.gait != "jog" && o.gait != "mixed")
    throw MakeError("procedural motion: unknown gait '", o.gait, "' (walk, jog or mixed)");
  if (!(o.speed_scale > 0)) throw MakeError("procedural motion: speed_scale must be positive, got ", o.speed_scale);
  if (!(o.max_turn_rate_deg_s > 0)) throw MakeError("procedural motion: max_turn_rate_deg_s must be positive, got ", o.max_turn_rate_deg_s);
  if (o.area_radius_m > 0 && std::hypot(o.start_x_m - o.area_x_m, o.start_y_m - o.area_y_m) > o.area_radius_m - 0.1)
    throw MakeError("procedural motion: the start (", o.start_x_m, ", ", o.start_y_m, ") is not inside the area of radius ", o.area_radius_m,
                    " m around (", o.area_x_m, ", ", o.area_y_m, ") with 0.1 m to spare");
  Rng rng(o.seed);
  Style st;
  st.cadence = rng.Uniform(0.95, 1.05);
  st.arms = rng.Uniform(0.8, 1.2);
  st.width = rng.Uniform(0.85, 1.15);
  st.walk_speed = rng.Uniform(1.15, 1.45) * o.speed_scale;
  st.jog_speed = rng.Uniform(2.4, 2.9) * o.speed_scale;
  const double fps = o.fps, dt = 1.0 / fps;
  const int T = std::max(1, static_cast<int>(std::lround(o.duration_s * fps)));
  // The gait settles before frame 0 (a start from standing) and footprints look ahead.
  const int pre = static_cast<int>(std::lround(rng.Uniform(3.0, 3.6) * fps));
  const int post = static_cast<int>(std::lround(2.5 * fps));
  const int first = -pre, last = T - 1 + post;

  // 1. The path. The pre-roll's distance is found by a first plan that ignores the area; the
  // real plan starts where that distance ends at the start.
  std::vector<PathSample> path;
  {
    const uint64_t plan_seed = rng.Next();
    Rng r1(plan_seed);
    PathPlanner probe(o, st, &r1, fps);
    const std::vector<PathSample> p0 = probe.Plan(first, 0, false);
    Rng r2(plan_seed);
    PathPlanner planner(o, st, &r2, fps);
    planner.SetOrigin(o.start_x_m - p0.back().x + p0.front().x, o.start_y_m - p0.back().y + p0.front().y);
    path = planner.Plan(first, last);
  }
  auto sample_at = [&](double time) {  // linear interpolation in time, clamped to the plan
    const double fi = std::min(static_cast<double>(last), std::max(static_cast<double>(first), time * fps)) - first;
    const size_t i = std::min(path.size() - 2, static_cast<size_t>(std::floor(fi)));
    const double u = fi - static_cast<double>(i);
    const PathSample &a = path[i], &b = path[i + 1];
    PathSample s;
    s.x = Lerp(a.x, b.x, u), s.y = Lerp(a.y, b.y, u), s.heading = Lerp(a.heading, b.heading, u);
    s.speed = Lerp(a.speed, b.speed, u), s.rate = Lerp(a.rate, b.rate, u), s.lean = Lerp(a.lean, b.lean, u);
    return s;
  };

  // 2. Body geometry.
  const BodyModel& body = DefaultBodyModel();
  const FootGround feet(body);
  const JointMat& J = feet.rest_joints();
  const Mat3 base = rot::QuatToMatrix<double>(Quat(0.5, 0.5, 0.5, 0.5));
  const LegGeometry legs[2] = {MakeLeg(J, 0), MakeLeg(J, 1)};
  // The sole's canonical height: the base orientation maps canonical y to world z.
  JointMat rest_pose = JointMat::Zero();
  rest_pose.row(0) = Aa(base).transpose();
  const double sole = feet.LowestZ(rest_pose, Vec3::Zero());
  FootGeometry fgeo[2];
  for (int side = 0; side < 2; ++side) {
    const Vec3 ankle = J.row(7 + side).transpose(), ball = J.row(10 + side).transpose();
    fgeo[side].ankle = ankle;
    fgeo[side].ground = Vec3(ankle.x(), sole, ankle.z());
    fgeo[side].ball = Vec3(ball.x(), sole, ball.z());
    fgeo[side].heel = Vec3(ankle.x(), sole, ankle.z() - 0.05);
  }
  const Vec3 pelvis_rest = J.row(0).transpose();
  const double hip_height = (J(0, 1) - sole);
  const double toe_out = 5 * kDeg;
  constexpr double kMaxBehind = 0.50;  // m, farthest a stance foot stays behind the pelvis
  constexpr double kPlacement = 0.5;   // the pelvis is over a footprint at this fraction of its stance

  // 3. Gait clock and feet, frame by frame.
  const bool left_first = rng.Uniform(0, 1) < 0.5;
  double phase = left_first ? 0.0 : 0.5;
  bool halted = true;
  FootState fs[2];
  auto lateral = [&](int side, const PathSample& s, double width) {
    const double sgn = side == 0 ? 1.0 : -1.0;
    // Leaning into a turn moves the pelvis inward of the feet: the footprints move outward.
    return sgn * 0.5 * width - hip_height * std::tan(0.5 * s.lean);
  };
  auto footprint_at = [&](int side, const PathSample& s, double width, Eigen::Vector2d* xy, double* yaw) {
    const double l = lateral(side, s, width);
    *xy = Eigen::Vector2d(s.x - l * std::sin(s.heading), s.y + l * std::cos(s.heading));
    *yaw = s.heading + (side == 0 ? toe_out : -toe_out);
  };
  {
    const PathSample& s0 = path.front();
    const Gait g0 = GaitAt(0, 0, st);
    for (int side = 0; side < 2; ++side) {
      footprint_at(side, s0, g0.width_m, &fs[side].print, &fs[side].yaw);
      fs[side].td_phase = side == 0 ? 0.0 : (left_first ? -0.5 : 0.5);  // both feet down, one just landed
    }
  }
  auto off_target = [&](const PathSample& s, const Gait& g) {
    for (int side = 0; side < 2; ++side) {
      Eigen::Vector2d xy;
      double yaw;
      footprint_at(side, s, g.width_m, &xy, &yaw);
      if (!fs[side].stance || (xy - fs[side].print).norm() > 0.04 || std::abs(rot::WrapAngle(yaw - fs[side].yaw)) > 6 * kDeg) return true;
    }
    return false;
  };
  const int ahead = std::max(1, static_cast<int>(std::lround(0.25 * fps)));
  std::vector<BodyFrame> frames;
  frames.reserve(path.size());
  for (int f = first; f <= T - 1 + ahead; ++f) {
    const double t = f * dt;
    const PathSample& s = path[static_cast<size_t>(f - first)];
    const PathSample& soon = path[static_cast<size_t>(std::min(last, f + ahead) - first)];
    const Gait g = GaitAt(s.speed, s.rate, st);
    const bool still = s.speed < 0.05 && std::abs(s.rate) < 2 * kDeg && soon.speed < 0.05 && std::abs(soon.rate) < 2 * kDeg;
    if (halted && (!still || off_target(s, g))) halted = false;
    if (!halted && f > first) {
      double next = phase + 0.5 * g.step_hz * dt;
      const double event = (std::floor(2 * phase + 1e-9) + 1) / 2;  // the next touch-down
      if (next >= event && still) {
        // Stop the clock at that touch-down when the other foot already stands where it should.
        const int landing = std::abs(event - std::round(event)) < 1e-9 ? 0 : 1;
        const int other = 1 - landing;
        Eigen::Vector2d xy;
        double yaw;
        footprint_at(other, s, g.width_m, &xy, &yaw);
        if (fs[other].stance && (xy - fs[other].print).norm() < 0.04 && std::abs(rot::WrapAngle(yaw - fs[other].yaw)) < 6 * kDeg) {
          next = event;
          halted = true;
        }
      }
      phase = next;
    }
    BodyFrame bf;
    bf.phase = phase;
    bf.gait = g;
    // Pelvis: the path plus a sway toward the stance foot.
    const double sway = g.sway_m * std::sin(2 * kPi * phase);
    bf.pelvis_xy = Eigen::Vector2d(s.x - sway * std::sin(s.heading), s.y + sway * std::cos(s.heading));
    const double yaw_osc = -g.pelvis_yaw * std::cos(2 * kPi * phase);
    const double list = g.pelvis_list * std::sin(2 * kPi * phase);
    bf.root = Rz(s.heading + yaw_osc) * base * Rz(-0.5 * s.lean + list) * Rx(g.tilt);
    for (int side = 0; side < 2; ++side) {
      FootState& F = fs[side];
      FootFrame& out = bf.foot[side];
      // Events: landing, then lift-off.
      if (!F.stance && phase >= F.land_phase - 1e-12) {
        F.stance = true;
        F.print = F.target;
        F.yaw = F.target_yaw;
        F.td_phase = F.land_phase;
        F.td_time = t;
        F.td_pitch = g.heel_strike;
      }
      auto stance_pose = [&](double* pitch, double* toe) {
        const Eigen::Vector2d fwd(std::cos(F.yaw), std::sin(F.yaw));
        const double behind = -(F.print - bf.pelvis_xy).dot(fwd);
        const double off = g.heel_off * Smooth((behind - 0.06) / 0.30);
        const double strike = F.td_pitch * (1 - Smooth((t - F.td_time) / 0.12));
        if (strike > 1e-9) {
          *pitch = -strike, *toe = 0;
        } else {
          *pitch = off, *toe = -off;
        }
      };
      // Lift-off at the end of the stance phase, or earlier when the pelvis has run ahead of
      // the foot (a gait that slows from a jog to a walk lengthens the stance phase).
      const double behind = -(F.print - bf.pelvis_xy).dot(Eigen::Vector2d(std::cos(F.yaw), std::sin(F.yaw)));
      if (F.stance && !halted && (phase >= F.td_phase + g.stance || (behind > kMaxBehind && phase > F.td_phase + 0.25))) {
        double pitch, toe;
        stance_pose(&pitch, &toe);
        F.stance = false;
        F.lo_phase = phase;
        F.land_phase = F.td_phase + 1;
        F.lo_pitch = pitch, F.lo_toe = toe, F.lo_yaw = F.yaw;
        F.lo_ankle = AnkleOfFootprint(fgeo[side], base, F.print, F.yaw, pitch);
        F.lo_print = F.print;
      }
      out.stance = F.stance;
      if (F.stance) {
        stance_pose(&out.pitch, &out.toe);
        out.yaw = F.yaw;
        out.ankle = AnkleOfFootprint(fgeo[side], base, F.print, F.yaw, out.pitch);
        out.stance_progress = Clamp01((phase - F.td_phase) / g.stance);
      } else {
        // Where this foot lands: beside the pelvis at its mid-stance.
        const double stride_hz = std::max(1e-3, 0.5 * g.step_hz);
        const double t_td = t + (F.land_phase - phase) / stride_hz;
        const PathSample at_td = sample_at(t_td);
        const Gait g_td = GaitAt(at_td.speed, at_td.rate, st);
        // (a little before mid-stance: the stance foot spends more of its time behind the hip,
        // on its ball, than ahead of it)
        const double t_ms = t_td + kPlacement * g_td.stance / std::max(1e-3, 0.5 * g_td.step_hz);
        const PathSample at = sample_at(t_ms);
        footprint_at(side, at, GaitAt(at.speed, at.rate, st).width_m, &F.target, &F.target_yaw);
        const double sw = Clamp01((phase - F.lo_phase) / std::max(1e-9, F.land_phase - F.lo_phase));
        const double m = MinJerk(sw);
        const Vec3 land = AnkleOfFootprint(fgeo[side], base, F.target, F.target_yaw, -g.heel_strike);
        const double step = (F.target - F.lo_print).norm();
        const double lift = g.lift_m * (0.4 + 0.6 * Clamp01(step / 0.5));
        out.ankle = F.lo_ankle + m * (land - F.lo_ankle) + Vec3(0, 0, lift * 6.75 * sw * (1 - sw) * (1 - sw));
        out.yaw = F.lo_yaw + m * rot::WrapAngle(F.target_yaw - F.lo_yaw);
        out.pitch = F.lo_pitch * (1 - Smooth(sw / 0.45)) - g.heel_strike * Smooth((sw - 0.55) / 0.45);
        out.toe = F.lo_toe * (1 - Smooth(sw / 0.3));
      }
    }
    frames.push_back(bf);
  }

  // 4. Pelvis height: as high as the legs allow (stance legs slightly flexed, all legs within
  // reach), its rise over the lowest point of the last and next half second capped (a walk
  // bobs by a few centimetres, a jog rises in flight), then smoothed.
  const int N = static_cast<int>(frames.size());
  std::vector<double> h_soft(N), h_hard(N);
  for (int i = 0; i < N; ++i) {
    const BodyFrame& bf = frames[i];
    h_soft[i] = h_hard[i] = 1e9;
    for (int side = 0; side < 2; ++side) {
      const FootFrame& ff = bf.foot[side];
      const Vec3 off = bf.root * (J.row(legs[side].hip).transpose() - pelvis_rest);
      const double dxy = std::hypot(bf.pelvis_xy.x() + off.x() - ff.ankle.x(), bf.pelvis_xy.y() + off.y() - ff.ankle.y());
      auto top = [&](double k) { return ff.ankle.z() - off.z() + std::sqrt(std::max(0.0, k * k * legs[side].reach * legs[side].reach - dxy * dxy)); };
      h_hard[i] = std::min(h_hard[i], top(0.999));
      const double k = ff.stance ? 0.99 - bf.gait.compress * std::sin(kPi * ff.stance_progress) : 0.999;
      h_soft[i] = std::min(h_soft[i], top(k));
    }
  }
  const int env = std::max(1, static_cast<int>(std::lround(0.5 * fps)));
  std::vector<double> h_cap(N);
  for (int i = 0; i < N; ++i) {
    double low = 1e9;
    for (int k = std::max(0, i - env); k <= std::min(N - 1, i + env); ++k) low = std::min(low, h_soft[k]);
    h_cap[i] = std::min(h_soft[i], low + Lerp(0.05, 0.07, frames[i].gait.jog));
  }
  const int sm = std::max(1, static_cast<int>(std::lround(0.05 * fps)));
  std::vector<double> height(N);
  for (int i = 0; i < N; ++i) {
    double acc = 0;
    int n = 0;
    for (int k = std::max(0, i - sm); k <= std::min(N - 1, i + sm); ++k) acc += h_cap[k], ++n;
    height[i] = std::min(acc / n, h_hard[i]);
  }

  // 5. Poses of frames 0..T-1.
  MotionClip c;
  c.name = o.name.empty() ? "procedural/" + o.gait + "-" + std::to_string(o.seed) : o.name;
  c.source = "procedural";
  c.licence = "CC0";
  c.skeleton = "smpl";
  c.fps = fps;
  c.trans.resize(T, 3);
  c.root_orient.resize(T, 3);
  c.pose_body.resize(T, 69);
  c.betas = Eigen::VectorXd::Zero(body.num_betas());
  std::vector<double> correction(T, 0.0);
  std::vector<bool> grounded(T, false);
  for (int f = 0; f < T; ++f) {
    const int i = f - first;
    const BodyFrame& bf = frames[static_cast<size_t>(i)];
    const PathSample& s = path[static_cast<size_t>(i)];
    const Gait& g = bf.gait;
    const Vec3 pelvis(bf.pelvis_xy.x(), bf.pelvis_xy.y(), height[i]);
    JointMat pose = JointMat::Zero();
    pose.row(0) = Aa(bf.root).transpose();
    for (int side = 0; side < 2; ++side) {
      const FootFrame& ff = bf.foot[side];
      const LegGeometry& leg = legs[side];
      const Vec3 hip_world = pelvis + bf.root * (J.row(leg.hip).transpose() - pelvis_rest);
      Mat3 Rh, Rk, Ra;
      SolveLeg(leg, bf.root, hip_world, ff.ankle, FootWorld(ff.yaw, ff.pitch, base), &Rh, &Rk, &Ra);
      pose.row(leg.hip) = Aa(Rh).transpose();
      pose.row(leg.knee) = Aa(Rk).transpose();
      pose.row(leg.ankle) = Aa(Ra).transpose();
      pose.row(leg.toe) = Aa(Rx(ff.toe)).transpose();
      grounded[f] = grounded[f] || ff.stance;
    }
    // Torso: counter-rotation against the pelvis, the rest of the lean into a turn, forward
    // lean with speed; the head looks into the turn and stays level.
    const double yaw_osc = -g.pelvis_yaw * std::cos(2 * kPi * bf.phase);
    for (int j : {3, 6, 9}) pose.row(j) = Aa(Ry(-1.2 * yaw_osc / 3) * Rz(-0.5 * s.lean / 3) * Rx(g.trunk / 3)).transpose();
    const double look = std::max(-25 * kDeg, std::min(25 * kDeg, 0.4 * s.rate));
    pose.row(12) = Aa(Ry(0.4 * look) * Rx(-0.3 * (g.trunk + g.tilt))).transpose();
    pose.row(15) = Aa(Ry(0.6 * look) * Rz(0.3 * s.lean) * Rx(-0.5 * (g.trunk + g.tilt))).transpose();
    // Arms hang down and swing against the leg of their own side.
    for (int side = 0; side < 2; ++side) {
      const double sgn = side == 0 ? 1.0 : -1.0;
      const double forward = -sgn * g.arm * std::cos(2 * kPi * bf.phase) + 10 * kDeg * g.jog;
      const double hang = (72 - 6 * g.jog) * kDeg;
      pose.row(16 + side) = Aa(Rx(-forward) * Rz(-sgn * hang)).transpose();
      const double elbow = g.elbow + 0.5 * std::max(0.0, forward);
      pose.row(18 + side) = Aa(Ry(-sgn * elbow)).transpose();
    }
    const Vec3 trans = pelvis - pelvis_rest;
    if (grounded[f]) correction[f] = -feet.LowestZ(pose, trans);
    c.trans.row(f) = trans.transpose();
    c.root_orient.row(f) = pose.row(0);
    for (int j = 1; j < kNumJoints; ++j) c.pose_body.block<1, 3>(f, 3 * (j - 1)) = pose.row(j);
  }
  // Ground contact: the lowest foot point on z = 0 whenever a foot is down (the skinned sole
  // differs from the rigid foot by millimetres); flight frames take the correction
  // interpolated between their neighbours, and never go below the ground.
  for (int f = 0; f < T; ++f) {
    if (grounded[f]) continue;
    int a = f, b = f;
    while (a >= 0 && !grounded[a]) --a;
    while (b < T && !grounded[b]) ++b;
    if (a < 0 && b >= T) continue;
    correction[f] = a < 0 ? correction[b] : b >= T ? correction[a] : Lerp(correction[a], correction[b], double(f - a) / (b - a));
  }
  JointMat pose;
  for (int f = 0; f < T; ++f) {
    c.trans(f, 2) += correction[f];
    if (!grounded[f]) {
      pose.row(0) = c.root_orient.row(f);
      for (int j = 1; j < kNumJoints; ++j) pose.row(j) = c.pose_body.block<1, 3>(f, 3 * (j - 1));
      const double low = feet.LowestZ(pose, c.trans.row(f).transpose());
      if (low < 0) c.trans(f, 2) -= low;
    }
  }
  return c;
}

}  // namespace glamr

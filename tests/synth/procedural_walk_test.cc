// The procedural walker inside the dynamic-h36m preset (motion: procedural): planted feet,
// human turn rates inside the capture area, and a body motion from which the committed
// trajectory predictor reads the walking speed (issue 16's acceptance numbers).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "src/motion/gait_stats.h"
#include "src/motion/procedural.h"
#include "src/nn/trajpred.h"
#include "synth/random.h"
#include "synth/spec.h"
#include "synth/synth.h"

namespace glamr::synth {
namespace {

constexpr int kSequences = 8;

SynthSpec ProceduralPreset() {
  SynthSpec spec = LoadSynthSpec(std::string(GLAMR_SOURCE_DIR) + "/scenes/dynamic-h36m.yaml");
  for (PersonSpec& p : spec.people) p.motion = "procedural";
  return spec;
}

double MeanHorizontalSpeed(const Eigen::MatrixXd& trans, double fps) {
  double d = 0;
  for (int t = 1; t < trans.rows(); ++t) d += (trans.row(t).head<2>() - trans.row(t - 1).head<2>()).norm();
  return d / (trans.rows() - 1) * fps;
}

TEST(ProceduralWalk, DynamicH36mPresetFeetTurnsAndArea) {
  const SynthSpec spec = ProceduralPreset();
  std::vector<double> ankle;
  double turn_sum = 0, turn_p99_max = 0;
  for (int i = 0; i < kSequences; ++i) {
    const Sequence s = SimulateSequence(spec, i, DeriveSeed(spec.seed, "sequence", static_cast<uint64_t>(i)));
    const GaitStats g = MeasureGait(s.joints_world[0], s.fps);
    std::printf("seq %d: lower ankle %.3f m/s, turn mean %.1f p99 %.1f deg/s, speed %.2f m/s, steps %d of %.2f m\n", i,
                g.lower_ankle_speed_median_mps, g.turn_rate_mean_deg_s, g.turn_rate_p99_deg_s, g.root_speed_mean_mps, g.steps,
                g.step_length_median_m);
    EXPECT_LE(g.lower_ankle_speed_median_mps, 0.30) << i;
    EXPECT_LE(g.turn_rate_p99_deg_s, 120.0) << i;
    EXPECT_GT(g.steps, 4) << i;  // they walk
    turn_sum += g.turn_rate_mean_deg_s;
    turn_p99_max = std::max(turn_p99_max, g.turn_rate_p99_deg_s);
    // Inside the capture area around the preset's start (the pelvis).
    const PersonSpec& p = spec.people[0];
    for (int t = 0; t < s.num_frames; ++t)
      ASSERT_LE((s.motion[0].trans.row(t).head<2>().transpose() - p.start_xy).norm(), p.area_radius_m) << i << " " << t;
  }
  std::printf("mean absolute turn rate %.1f deg/s over %d sequences, largest p99 %.1f deg/s\n", turn_sum / kSequences, kSequences,
              turn_p99_max);
  EXPECT_LE(turn_sum / kSequences, 35.0);
}

// The committed clean-input predictor (trajpred_run.pt, trained on mocap only; the pipeline's
// trajpred_pipeline.pt is trained mostly on infilled input and reads clean procedural walks
// 0.96-1.28x too fast) on the true body poses: the mean speed it reads from the legs of
// procedural walks (turns, starts, stops), unbounded and inside the preset's capture area, is
// within 15 % of the truth.
TEST(ProceduralWalk, TrajectoryPredictorReadsTheSpeedFromTheLegs) {
  const std::string model = std::string(GLAMR_SOURCE_DIR) + "/models/trajpred_run.pt";
  ASSERT_TRUE(std::filesystem::exists(model)) << model;
  nn::SetTrajPredThreads(1);
  const nn::TrajPredictor predictor = nn::TrajPredictor::Load(model);
  nn::TrajPredictOptions o;
  o.prior_mean = true;
  double truth = 0, predicted = 0;
  for (uint64_t seed = 0; seed < kSequences; ++seed) {
    ProceduralMotionOptions po;
    po.seed = seed;
    po.duration_s = 10;
    const MotionClip c = ProceduralMotion(po);
    const double vt = MeanHorizontalSpeed(c.trans, c.fps);
    const double vp = MeanHorizontalSpeed(nn::PredictTrajectory(predictor, c.pose_body, o)[0].trans, c.fps);
    std::printf("unbounded walk %d: true mean speed %.3f m/s, predicted %.3f (ratio %.3f)\n", static_cast<int>(seed), vt, vp, vp / vt);
    truth += vt;
    predicted += vp;
  }
  std::printf("unbounded walks: predicted / true mean speed %.3f\n", predicted / truth);
  EXPECT_NEAR(predicted / truth, 1.0, 0.15);

  const SynthSpec spec = ProceduralPreset();
  truth = predicted = 0;
  for (int i = 0; i < kSequences; ++i) {
    const Sequence s = SimulateSequence(spec, i, DeriveSeed(spec.seed, "sequence", static_cast<uint64_t>(i)));
    const double vt = MeanHorizontalSpeed(s.motion[0].trans, s.fps);
    const double vp = MeanHorizontalSpeed(nn::PredictTrajectory(predictor, s.motion[0].pose_body, o)[0].trans, s.fps);
    std::printf("dynamic-h36m procedural seq %d: true mean speed %.3f m/s, predicted %.3f (ratio %.3f)\n", i, vt, vp, vp / vt);
    truth += vt;
    predicted += vp;
  }
  std::printf("dynamic-h36m procedural: predicted / true mean speed %.3f\n", predicted / truth);
  EXPECT_NEAR(predicted / truth, 1.0, 0.15);
}

}  // namespace
}  // namespace glamr::synth

#include "src/nn/infiller.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <tuple>

#include "src/core/error.h"
#include "src/core/rotation.h"
#include "src/motion/mirror.h"
#include "src/nn/infiller_train.h"
#include "src/nn/nn_common.h"
#include "src/nn/weights_reader.h"
#include "tests/test_util.h"

namespace glamr::nn {
namespace {

InfillerConfig TinyConfig() {
  InfillerConfig c;
  c.d_model = 32;
  c.heads = 2;
  c.feedforward = 64;
  c.latent = 8;
  c.mlp_hidden1 = 64;
  c.mlp_hidden2 = 32;
  return c;
}

// A smooth synthetic "motion": every pose number is a slow sinusoid, phase set by `seed`.
MotionClip SyntheticClip(int frames, int seed) {
  MotionClip c;
  c.name = "synthetic_" + std::to_string(seed);
  c.trans = Eigen::MatrixXd::Zero(frames, 3);
  c.root_orient = Eigen::MatrixXd::Zero(frames, 3);
  c.pose_body.resize(frames, 69);
  for (int t = 0; t < frames; ++t)
    for (int k = 0; k < 69; ++k)
      c.pose_body(t, k) = 0.4 * std::sin(0.05 * (1 + k % 5) * t + 0.7 * k + seed) + 0.1 * std::cos(0.013 * k * t);
  return c;
}

std::vector<bool> GapMask(int frames, int start, int len) {
  std::vector<bool> v(frames, true);
  for (int t = start; t < std::min(frames, start + len); ++t) v[t] = false;
  return v;
}

TEST(NnCommon, SixDRoundTripAndTimeCode) {
  const MotionClip clip = SyntheticClip(7, 3);
  const Eigen::MatrixXd d6 = AxisAngleRowsTo6D(clip.pose_body);
  ASSERT_EQ(d6.cols(), 138);
  EXPECT_LT((SixDRowsToAxisAngle(d6) - clip.pose_body).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_THROW(AxisAngleRowsTo6D(Eigen::MatrixXd::Zero(2, 4)), Error);
  const Eigen::MatrixXd code = FrameIndexEncoding({0.0, 3.0}, 8);
  EXPECT_DOUBLE_EQ(code(0, 0), 0.0);
  EXPECT_DOUBLE_EQ(code(0, 1), 1.0);
  EXPECT_NEAR(code(1, 0), std::sin(3.0), 1e-12);
  EXPECT_NEAR(code(1, 2), std::sin(3.0 * std::pow(10000.0, -2.0 / 8)), 1e-12);
  EXPECT_THROW(FrameIndexEncoding({0.0}, 3), Error);
}

TEST(NnCommon, NormalStreamIsSeededAndStandard) {
  NormalStream a(5), b(5), c(6);
  double sum = 0, sq = 0;
  bool differs = false;
  for (int i = 0; i < 20000; ++i) {
    const double x = a.Next();
    EXPECT_EQ(x, b.Next());
    differs |= x != c.Next();
    sum += x;
    sq += x * x;
  }
  EXPECT_TRUE(differs);
  EXPECT_NEAR(sum / 20000, 0.0, 0.03);
  EXPECT_NEAR(sq / 20000, 1.0, 0.05);
}

TEST(Infiller, ShapesVisibleFramesAndDeterminism) {
  const Infiller inf(TinyConfig(), 1);
  const MotionClip clip = SyntheticClip(137, 0);
  const std::vector<bool> vis = GapMask(137, 20, 60);
  InfillOptions opt;
  opt.num_samples = 3;
  opt.seed = 11;
  const InfillResult r = Infill(inf, clip.pose_body, vis, opt);
  ASSERT_EQ(r.samples.size(), 3u);
  EXPECT_GT(r.windows_run, 0);
  for (const Eigen::MatrixXd& s : r.samples) {
    ASSERT_EQ(s.rows(), 137);
    ASSERT_EQ(s.cols(), 69);
    EXPECT_TRUE(s.allFinite());
    for (int t = 0; t < 137; ++t) {
      if (vis[t]) {
        EXPECT_EQ(s.row(t), clip.pose_body.row(t)) << "visible frame " << t << " changed";
      }
    }
  }
  // Samples differ from each other in the gap; the same seed reproduces them exactly.
  EXPECT_GT((r.samples[0].row(50) - r.samples[1].row(50)).norm(), 1e-6);
  const InfillResult again = Infill(inf, clip.pose_body, vis, opt);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(again.samples[i], r.samples[i]);
  opt.seed = 12;
  EXPECT_NE(Infill(inf, clip.pose_body, vis, opt).samples[0], r.samples[0]);
  opt.prior_mean = true;
  const InfillResult mean = Infill(inf, clip.pose_body, vis, opt);
  EXPECT_EQ(mean.samples.size(), 1u);
  opt.seed = 99;
  EXPECT_EQ(Infill(inf, clip.pose_body, vis, opt).samples[0], mean.samples[0]);
}

TEST(Infiller, OccludedInputFramesChangeNothing) {
  const Infiller inf(TinyConfig(), 2);
  const MotionClip clip = SyntheticClip(120, 1);
  const std::vector<bool> vis = GapMask(120, 35, 40);
  Eigen::MatrixXd garbage = clip.pose_body;
  for (int t = 35; t < 75; ++t) garbage.row(t).setConstant(1.5 + 0.01 * t);
  InfillOptions opt;
  opt.num_samples = 2;
  const InfillResult a = Infill(inf, clip.pose_body, vis, opt);
  const InfillResult b = Infill(inf, garbage, vis, opt);
  for (int i = 0; i < 2; ++i) EXPECT_EQ(a.samples[i], b.samples[i]);
}

TEST(Infiller, StartEndAndFullOcclusionExtrapolate) {
  const Infiller inf(TinyConfig(), 3);
  const MotionClip clip = SyntheticClip(95, 2);
  std::vector<bool> vis(95, true);
  for (int t = 0; t < 25; ++t) vis[t] = false;
  for (int t = 80; t < 95; ++t) vis[t] = false;
  const InfillResult r = Infill(inf, clip.pose_body, vis, {});
  ASSERT_EQ(r.samples.size(), 1u);
  EXPECT_TRUE(r.samples[0].allFinite());
  const InfillResult none = Infill(inf, clip.pose_body, std::vector<bool>(95, false), {});
  EXPECT_TRUE(none.samples[0].allFinite());
  // Nothing occluded: no window needs the network and the input comes back unchanged.
  const InfillResult all = Infill(inf, clip.pose_body, std::vector<bool>(95, true), {});
  EXPECT_EQ(all.windows_run, 0);
  EXPECT_EQ(all.samples[0], clip.pose_body);
  EXPECT_THROW(Infill(inf, clip.pose_body, std::vector<bool>(94, true), {}), Error);
  EXPECT_THROW(Infill(inf, Eigen::MatrixXd::Zero(5, 68), std::vector<bool>(5, true), {}), Error);
}

// Temperature 0 collapses every sample onto the prior mean; other temperatures spread them, and
// a negative one is an error.
TEST(Infiller, SampleTemperature) {
  const Infiller inf(TinyConfig(), 4);
  const MotionClip clip = SyntheticClip(70, 7);
  const std::vector<bool> vis = GapMask(70, 12, 30);
  InfillOptions mean;
  mean.prior_mean = true;
  const Eigen::MatrixXd mu = Infill(inf, clip.pose_body, vis, mean).samples.at(0);
  InfillOptions o;
  o.num_samples = 2;
  o.temperature = 0.0;
  const InfillResult cold = Infill(inf, clip.pose_body, vis, o);
  for (const Eigen::MatrixXd& s : cold.samples) EXPECT_LT((s - mu).cwiseAbs().maxCoeff(), 1e-5);
  o.temperature = 1.0;
  const InfillResult warm = Infill(inf, clip.pose_body, vis, o);
  EXPECT_GT((warm.samples[0] - warm.samples[1]).norm(), 1e-4);
  o.temperature = -1.0;
  EXPECT_THROW(Infill(inf, clip.pose_body, vis, o), Error);
}

// The default two-pass infilling: a gap between visible frames slerps, joint by joint, from
// the forward pass (just after the last visible frame) to the time-reversed pass (just before
// the next one); a gap at the start is the reversed pass alone, one at the end the forward
// pass alone; visible frames stay the input's.
TEST(Infiller, BidirectionalBlendsForwardAndReversedPasses) {
  const Infiller inf(TinyConfig(), 5);
  const int T = 110;
  const MotionClip clip = SyntheticClip(T, 8);
  std::vector<bool> vis(T, true);
  for (int t = 0; t < 8; ++t) vis[t] = false;     // start gap
  for (int t = 30; t < 70; ++t) vis[t] = false;   // middle gap, visible 29 and 70
  for (int t = 100; t < T; ++t) vis[t] = false;   // end gap
  InfillOptions o;
  o.num_samples = 2;
  o.seed = 9;
  ASSERT_TRUE(o.bidirectional);  // the default
  o.blend = InfillOptions::Blend::kLinear;
  const InfillResult bi = Infill(inf, clip.pose_body, vis, o);
  o.bidirectional = false;
  const InfillResult fwd = Infill(inf, clip.pose_body, vis, o);
  o.seed = 9 + kReverseSeedOffset;
  const Eigen::MatrixXd rev_in = clip.pose_body.colwise().reverse();
  const InfillResult rev = Infill(inf, rev_in, std::vector<bool>(vis.rbegin(), vis.rend()), o);
  ASSERT_EQ(bi.samples.size(), 2u);
  EXPECT_EQ(bi.windows_run, fwd.windows_run + rev.windows_run);
  for (int i = 0; i < 2; ++i) {
    const Eigen::MatrixXd f = fwd.samples[i], r = rev.samples[i].colwise().reverse(), b = bi.samples[i];
    for (int t = 0; t < T; ++t) {
      if (vis[t]) {
        EXPECT_EQ(b.row(t), clip.pose_body.row(t)) << t;
      } else if (t < 8) {
        EXPECT_LT((b.row(t) - r.row(t)).cwiseAbs().maxCoeff(), 1e-9) << t;
      } else if (t >= 100) {
        EXPECT_EQ(b.row(t), f.row(t)) << t;
      } else {
        const double u = (t - 29) / 41.0;
        for (int j = 0; j < 23; ++j) {
          const Vec4 qf = rot::MatrixToQuat<double>(rot::AxisAngleToMatrix<double>(f.block<1, 3>(t, 3 * j).transpose()));
          const Vec4 qr = rot::MatrixToQuat<double>(rot::AxisAngleToMatrix<double>(r.block<1, 3>(t, 3 * j).transpose()));
          const Mat3 want = rot::QuatToMatrix<double>(rot::Slerp<double>(qf, qr, u));
          const Mat3 got = rot::AxisAngleToMatrix<double>(b.block<1, 3>(t, 3 * j).transpose());
          EXPECT_LT((want - got).cwiseAbs().maxCoeff(), 1e-9) << t << " joint " << j;
        }
      }
    }
    // Not a no-op: the two passes differ inside the middle gap.
    EXPECT_GT((b.middleRows(40, 20) - f.middleRows(40, 20)).norm(), 1e-3);
  }
}

// Summed joint rotation angle between two axis-angle pose rows.
double PoseAngle(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, int t) {
  double d = 0;
  for (int j = 0; j < 23; ++j) {
    const Vec4 qa = rot::AxisAngleToQuat<double>(a.block<1, 3>(t, 3 * j).transpose());
    const Vec4 qb = rot::AxisAngleToQuat<double>(b.block<1, 3>(t, 3 * j).transpose());
    d += 2.0 * std::acos(std::min(1.0, std::abs(qa.dot(qb))));
  }
  return d;
}

// The default blend: inside a long gap the output is the forward pass up to a cross-fade of
// blend_frames frames centred on the frame of the gap's middle half where the two passes
// agree best, and the reversed pass after it (no averaging of two gaits across the gap);
// gaps no longer than 2 x blend_frames blend linearly.
TEST(Infiller, BestMatchBlendSwitchesPassesWhereTheyAgree) {
  const Infiller inf(TinyConfig(), 5);
  const int T = 140;
  const MotionClip clip = SyntheticClip(T, 3);
  std::vector<bool> vis(T, true);
  for (int t = 20; t < 100; ++t) vis[t] = false;   // 80 frames, visible 19 and 100
  for (int t = 115; t < 130; ++t) vis[t] = false;  // 15 frames: linear
  InfillOptions o;
  o.num_samples = 1;
  o.seed = 4;
  ASSERT_EQ(o.blend, InfillOptions::Blend::kBestMatch);  // the default
  const InfillResult bi = Infill(inf, clip.pose_body, vis, o);
  o.bidirectional = false;
  const Eigen::MatrixXd f = Infill(inf, clip.pose_body, vis, o).samples[0];
  o.seed = 4 + kReverseSeedOffset;
  const Eigen::MatrixXd r =
      Infill(inf, clip.pose_body.colwise().reverse(), std::vector<bool>(vis.rbegin(), vis.rend()), o).samples[0].colwise().reverse();
  const Eigen::MatrixXd& b = bi.samples[0];
  int best = -1;
  double best_d = 1e300;
  for (int t = 20 + 20; t < 100 - 20; ++t)
    if (PoseAngle(f, r, t) < best_d) best_d = PoseAngle(f, r, t), best = t;
  ASSERT_GE(best, 0);
  int fwd_frames = 0, rev_frames = 0;
  for (int t = 20; t < 100; ++t) {
    if (t < best - 5) {
      EXPECT_EQ(b.row(t), f.row(t)) << t;
      ++fwd_frames;
    } else if (t > best + 5) {
      EXPECT_LT(PoseAngle(b, r, t), 1e-6) << t;
      ++rev_frames;
    }
  }
  EXPECT_GT(fwd_frames, 25);
  EXPECT_GT(rev_frames, 25);
  // Frames of the cross-fade lie between the passes.
  EXPECT_LE(PoseAngle(b, f, best) + PoseAngle(b, r, best), PoseAngle(f, r, best) + 1e-6);
  // The short gap: linear, as before.
  for (int t = 115; t < 130; ++t) {
    const double u = (t - 114) / 16.0;
    for (int j = 0; j < 23; ++j) {
      const Vec4 qf = rot::AxisAngleToQuat<double>(f.block<1, 3>(t, 3 * j).transpose());
      const Vec4 qr = rot::AxisAngleToQuat<double>(r.block<1, 3>(t, 3 * j).transpose());
      const Mat3 want = rot::QuatToMatrix<double>(rot::Slerp<double>(qf, qr, u));
      EXPECT_LT((want - rot::AxisAngleToMatrix<double>(b.block<1, 3>(t, 3 * j).transpose())).cwiseAbs().maxCoeff(), 1e-9);
    }
  }
  o = {};
  o.blend_frames = 0;
  EXPECT_THROW(Infill(inf, clip.pose_body, vis, o), Error);
}

// A coarse infiller gives keyframes every coarse_step frames inside long gaps only; the fine
// infiller keeps them exactly and fills between them. Short gaps infill as without it.
TEST(Infiller, MatchedSamplesComeAfterTheNetworksOwn) {
  const Infiller inf(TinyConfig(), 1);
  std::vector<MotionClip> library = {SyntheticClip(300, 7), SyntheticClip(250, 8)};
  const MotionMatchDatabase db = MotionMatchDatabase::Build(library);
  const int T = 120;
  const MotionClip clip = SyntheticClip(T, 3);
  std::vector<bool> vis = GapMask(T, 30, 50);
  InfillOptions plain;
  plain.num_samples = 3;
  plain.seed = 9;
  InfillOptions opt = plain;
  opt.num_samples = 5;
  opt.match = &db;
  opt.match_samples = 2;
  const InfillResult r = Infill(inf, clip.pose_body, vis, opt);
  ASSERT_EQ(r.samples.size(), 5u);
  const InfillResult net = Infill(inf, clip.pose_body, vis, plain);
  MotionMatchOptions mo;
  mo.num_samples = 2;
  const std::vector<Eigen::MatrixXd> matched = MotionMatchInfill(db, clip.pose_body, vis, mo);
  for (int n = 0; n < 3; ++n) EXPECT_EQ(r.samples[n], net.samples[n]) << "network sample " << n;
  for (int n = 0; n < 2; ++n) EXPECT_EQ(r.samples[3 + n], matched[n]) << "matched sample " << n;
  // All matched; the prior mean never is; bad counts are refused.
  opt.match_samples = 5;
  const InfillResult all = Infill(inf, clip.pose_body, vis, opt);
  ASSERT_EQ(all.samples.size(), 5u);
  EXPECT_EQ(all.samples[0], matched[0]);
  InfillOptions mean = opt;
  mean.prior_mean = true;
  plain.prior_mean = true;
  EXPECT_EQ(Infill(inf, clip.pose_body, vis, mean).samples.at(0), Infill(inf, clip.pose_body, vis, plain).samples.at(0));
  opt.match_samples = 6;
  EXPECT_THROW(Infill(inf, clip.pose_body, vis, opt), Error);
  opt.match_samples = -1;
  EXPECT_THROW(Infill(inf, clip.pose_body, vis, opt), Error);
}

TEST(Infiller, CoarseKeyframesFillLongGaps) {
  const Infiller fine(TinyConfig(), 1), coarse(TinyConfig(), 2);
  const int T = 200, S = 4;
  const MotionClip clip = SyntheticClip(T, 3);
  std::vector<bool> vis = GapMask(T, 41, 99);  // long: frames 41..139
  for (int t = 160; t < 180; ++t) vis[t] = false;  // short: 20 frames
  InfillOptions plain;
  plain.num_samples = 2;
  plain.seed = 5;
  InfillOptions opt = plain;
  opt.coarse = &coarse;
  opt.coarse_step = S;
  opt.coarse_min_gap = 60;
  const InfillResult r = Infill(fine, clip.pose_body, vis, opt);
  ASSERT_EQ(r.samples.size(), 2u);
  // What the coarse infiller makes of the subsampled sequence.
  const int Tc = (T - 1) / S + 1;
  Eigen::MatrixXd sub(Tc, 69);
  std::vector<bool> sub_vis(Tc);
  for (int k = 0; k < Tc; ++k) sub.row(k) = clip.pose_body.row(k * S), sub_vis[k] = vis[k * S];
  const InfillResult c = Infill(coarse, sub, sub_vis, plain);
  const InfillResult without = Infill(fine, clip.pose_body, vis, plain);
  for (int n = 0; n < 2; ++n) {
    const Eigen::MatrixXd& s = r.samples[n];
    EXPECT_TRUE(s.allFinite());
    for (int t = 0; t < T; ++t) {
      if (vis[t]) {
        EXPECT_EQ(s.row(t), clip.pose_body.row(t)) << "visible frame " << t;
      }
    }
    for (int t = 44; t < 140; t += S) EXPECT_EQ(s.row(t), c.samples[n].row(t / S)) << "keyframe " << t << ", sample " << n;
    EXPECT_NE(s.row(42), without.samples[n].row(42));
    // Between keyframes the fine infiller moves on: not a copy of either keyframe.
    EXPECT_GT((s.row(46) - s.row(44)).norm(), 1e-9);
    EXPECT_GT((s.row(46) - s.row(48)).norm(), 1e-9);
  }
  EXPECT_NE(r.samples[0].row(100), r.samples[1].row(100));
  const InfillResult again = Infill(fine, clip.pose_body, vis, opt);
  for (int n = 0; n < 2; ++n) EXPECT_EQ(again.samples[n], r.samples[n]);
  // No gap as long as coarse_min_gap: the plain infill, bit for bit.
  opt.coarse_min_gap = 100;
  const InfillResult none = Infill(fine, clip.pose_body, vis, opt);
  for (int n = 0; n < 2; ++n) EXPECT_EQ(none.samples[n], without.samples[n]);
  opt.coarse_step = 1;
  EXPECT_THROW(Infill(fine, clip.pose_body, vis, opt), Error);
  opt.coarse_step = S;
  opt.coarse_min_gap = 0;
  EXPECT_THROW(Infill(fine, clip.pose_body, vis, opt), Error);
  // coarse_step 0 takes the step the weights record; none recorded, or another one given, is
  // refused, even when no gap is long enough.
  opt.coarse_min_gap = 60;
  opt.coarse_step = 0;
  EXPECT_NE(test::ErrorOf([&] { Infill(fine, clip.pose_body, vis, opt); }).find("records frame step 0"), std::string::npos);
  const std::string path = test::TempDir("infiller-coarse") + "/coarse.pt";
  coarse.Save(path, "{\"frame_step\": 4.0}");
  const Infiller recorded = Infiller::Load(path);
  opt.coarse = &recorded;
  const InfillResult by_record = Infill(fine, clip.pose_body, vis, opt);
  for (int n = 0; n < 2; ++n) EXPECT_EQ(by_record.samples[n], r.samples[n]);
  opt.coarse_step = 2;
  opt.coarse_min_gap = 1000;
  EXPECT_NE(test::ErrorOf([&] { Infill(fine, clip.pose_body, vis, opt); }).find("trained with frame step 4, not the coarse_step 2"),
            std::string::npos);
}

TEST(Infiller, SaveLoadRoundTrip) {
  const std::string dir = test::TempDir("infiller_io");
  const Infiller inf(TinyConfig(), 4);
  const std::string path = dir + "/m.pt";
  inf.Save(path, "{\"note\":\"x\"}");
  const Infiller back = Infiller::Load(path);
  EXPECT_EQ(back.config().d_model, 32);
  EXPECT_EQ(back.metadata(), "{\"note\":\"x\"}");
  EXPECT_EQ(back.num_parameters(), inf.num_parameters());
  const MotionClip clip = SyntheticClip(70, 5);
  const std::vector<bool> vis = GapMask(70, 12, 30);
  InfillOptions opt;
  opt.num_samples = 2;
  const InfillResult a = Infill(inf, clip.pose_body, vis, opt), b = Infill(back, clip.pose_body, vis, opt);
  for (int i = 0; i < 2; ++i) EXPECT_EQ(a.samples[i], b.samples[i]);
  std::ofstream(dir + "/bad.pt") << "not a checkpoint";
  EXPECT_THROW(Infiller::Load(dir + "/bad.pt"), Error);
  EXPECT_THROW(Infiller::Load(dir + "/missing.pt"), Error);
}

TEST(Infiller, MirrorIsAnInvolution) {
  const MotionClip clip = SyntheticClip(9, 6);
  const Eigen::MatrixXd m = MirrorPoseBody(clip.pose_body);
  EXPECT_GT((m - clip.pose_body).norm(), 1e-3);
  EXPECT_LT((MirrorPoseBody(m) - clip.pose_body).norm(), 1e-15);
  // L_hip (body joint 1, columns 0..2) takes R_hip's rotation reflected.
  EXPECT_DOUBLE_EQ(m(3, 0), clip.pose_body(3, 3));
  EXPECT_DOUBLE_EQ(m(3, 1), -clip.pose_body(3, 4));
}

// Training occlusions: length-limited ones leave the look-ahead visible unless they are the
// longest; with extrapolate_prob = 1 every occlusion starts after the context and runs to the
// window's end, the situation of every window inside a long gap.
TEST(Infiller, TrainingOcclusionsCoverTheEndOfTheWindow) {
  InfillerTrainOptions o;
  const int W = o.model.window(), C = o.model.context;
  auto count_to_end = [&](double extrapolate_prob, double start_prob) {
    o.extrapolate_prob = extrapolate_prob;
    o.start_occlusion_prob = start_prob;
    NormalStream rng(5);
    int to_end = 0;
    for (int i = 0; i < 2000; ++i) {
      const auto [start, len] = SampleOcclusion(o, rng);
      EXPECT_GE(start, start_prob > 0 ? 0 : C);
      EXPECT_GE(len, o.min_occlusion);
      EXPECT_LE(start + len, W);
      if (extrapolate_prob == 0) {
        EXPECT_LE(len, o.max_occlusion);
      }
      to_end += start + len == W;
    }
    return to_end;
  };
  EXPECT_EQ(count_to_end(1.0, 0.0), 2000);
  const int none = count_to_end(0.0, 0.0), quarter = count_to_end(0.25, 0.0);
  EXPECT_LT(none, 2000 * 0.15);  // only occlusions that happen to reach the end
  EXPECT_GT(quarter, none + 2000 * 0.15);  // expected: 0.25 * 2000 + 0.75 * none
}

// The sliding inference's windows as training patterns: what each window knows, which of its
// context frames the inference filled itself, and the earlier window that filled them.
TEST(InfillerTrain, InferenceWindowPatternsMatchTheSlidingInference) {
  const InfillerConfig c;
  const int W = c.window(), C = c.context, I = c.infill;
  const std::vector<InferenceWindowPattern> pats = InferenceWindowPatterns(c, 5, 200, 300, 7);
  ASSERT_GT(pats.size(), 300u);
  int blind = 0, with_filled = 0, first_windows = 0;
  for (const InferenceWindowPattern& p : pats) {
    ASSERT_EQ(p.known.size(), static_cast<size_t>(W));
    ASSERT_EQ(p.filled.size(), static_cast<size_t>(W));
    bool context_known = true, rest_unknown = true, any_unknown = false;
    for (int t = 0; t < W; ++t) {
      if (t < C) context_known &= p.known[t];
      if (t >= C) rest_unknown &= !p.known[t];
      any_unknown |= !p.known[t];
      if (p.filled[t]) {
        EXPECT_LT(t, C);
        EXPECT_TRUE(p.known[t]);
        ASSERT_EQ(p.prev_known.size(), static_cast<size_t>(W));
        EXPECT_FALSE(p.prev_known[t + I]) << "a filled context frame was a gap frame of the earlier window";
      }
    }
    EXPECT_TRUE(any_unknown);  // windows without a gap frame are skipped
    first_windows += context_known ? 0 : 1;
    blind += context_known && rest_unknown;
    with_filled += p.any_filled();
  }
  // Inside long gaps the network sees its context and nothing else: a large share of windows,
  // which U[10, 40] training occlusions almost never produce.
  EXPECT_GT(blind, static_cast<int>(pats.size()) / 4);
  EXPECT_GT(with_filled, static_cast<int>(pats.size()) / 4);
  EXPECT_LT(first_windows, static_cast<int>(pats.size()) / 10);
  // Seeded.
  const std::vector<InferenceWindowPattern> again = InferenceWindowPatterns(c, 5, 200, 300, 7);
  ASSERT_EQ(again.size(), pats.size());
  for (size_t k = 0; k < pats.size(); ++k) EXPECT_EQ(again[k].known, pats[k].known);
  EXPECT_THROW(InferenceWindowPatterns(c, 0, 10, 5, 1), Error);
}

// Mean squared axis-angle error on the selected frames.
double FrameError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const std::vector<bool>& vis, bool on_visible) {
  double e = 0;
  int n = 0;
  for (int t = 0; t < a.rows(); ++t)
    if (vis[t] == on_visible) {
      e += (a.row(t) - b.row(t)).squaredNorm();
      ++n;
    }
  return e / n;
}

TEST(InfillerTrain, LossFallsResumesAndReproducesVisibleFrames) {
  const std::string dir = test::TempDir("infiller_train");
  std::vector<MotionClip> train, val;
  for (int i = 0; i < 6; ++i) train.push_back(SyntheticClip(120, i));
  val.push_back(SyntheticClip(120, 10));
  InfillerTrainOptions o;
  o.model = TinyConfig();
  o.model.dropout = 0.0;
  o.batch_size = 16;
  o.max_steps = 40;
  o.val_every = 20;
  o.log_every = 10;
  o.val_windows = 32;
  o.warmup_steps = 10;
  o.lr = 2e-3;
  o.out = dir + "/inf.pt";
  o.seed = 3;
  std::vector<std::string> lines;
  const InfillerTrainReport r1 = TrainInfiller(train, val, o, [&](const std::string& s) { lines.push_back(s); });
  EXPECT_EQ(r1.steps, 40);
  EXPECT_TRUE(std::filesystem::exists(r1.log_csv));
  EXPECT_TRUE(std::filesystem::exists(r1.plot_png));
  EXPECT_TRUE(std::filesystem::exists(o.out));
  // Resume from the checkpoint and continue to 120 steps.
  o.max_steps = 120;
  lines.clear();
  const InfillerTrainReport r2 = TrainInfiller(train, val, o, [&](const std::string& s) { lines.push_back(s); });
  ASSERT_FALSE(lines.empty());
  EXPECT_NE(lines.front().find("resumed"), std::string::npos) << lines.front();
  EXPECT_EQ(r2.steps, 120);
  // The log holds both runs: the training loss falls far below its first value, and the
  // best validation loss improves on the first validation.
  std::ifstream csv(r2.log_csv);
  std::string line;
  std::getline(csv, line);
  std::vector<double> train_loss, val_loss;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string tok; std::getline(ss, tok, ',');) f.push_back(tok);
    train_loss.push_back(std::stod(f.at(3)));
    if (f.size() > 6 && !f[6].empty()) val_loss.push_back(std::stod(f[6]));
  }
  ASSERT_EQ(train_loss.size(), 12u);
  ASSERT_EQ(val_loss.size(), 6u);
  EXPECT_LT(train_loss.back(), 0.5 * train_loss.front());
  EXPECT_LT(r2.best_val_loss, val_loss.front()) << "validation loss did not fall";

  // The trained network reproduces visible frames even when asked to rewrite them, far
  // better than an untrained one.
  const Infiller trained = Infiller::Load(o.out), fresh(o.model, 3);
  const MotionClip clip = SyntheticClip(110, 20);
  const std::vector<bool> vis = GapMask(110, 40, 20);
  InfillOptions io;
  io.prior_mean = true;
  io.keep_visible = false;
  const double err_trained = FrameError(Infill(trained, clip.pose_body, vis, io).samples[0], clip.pose_body, vis, true);
  const double err_fresh = FrameError(Infill(fresh, clip.pose_body, vis, io).samples[0], clip.pose_body, vis, true);
  EXPECT_LT(err_trained, 0.25 * err_fresh) << err_trained << " vs " << err_fresh;
}

// Training with the inference's window patterns, one-step rollout of the context, time warp
// and reversal: runs, is reproducible, logs the KL of every latent dimension; --init-from with
// a zero learning rate leaves the source weights as they were.
TEST(InfillerTrain, InferencePatternsRolloutWarpAndInitFrom) {
  const std::string dir = test::TempDir("infiller_train_opts");
  std::vector<MotionClip> train, val;
  for (int i = 0; i < 4; ++i) train.push_back(SyntheticClip(160, i));
  val.push_back(SyntheticClip(160, 10));
  InfillerTrainOptions o;
  o.model = TinyConfig();
  o.batch_size = 8;
  o.max_steps = 6;
  o.val_every = 3;
  o.val_windows = 8;
  o.warmup_steps = 2;
  o.inference_mask_prob = 0.8;
  o.rollout_prob = 1.0;
  o.time_warp_prob = 0.5;
  o.reverse_prob = 0.5;
  o.seed = 5;
  auto run = [&](const std::string& name) {
    InfillerTrainOptions oo = o;
    oo.out = dir + "/" + name + ".pt";
    return TrainInfiller(train, val, oo);
  };
  const InfillerTrainReport a = run("a"), b = run("b");
  EXPECT_EQ(a.steps, 6);
  EXPECT_TRUE(std::isfinite(a.best_val_loss));
  EXPECT_DOUBLE_EQ(a.best_val_loss, b.best_val_loss);
  std::ifstream kl(dir + "/a.pt.train/kl_per_dim.csv");
  std::string header, row;
  std::getline(kl, header);
  EXPECT_EQ(header.rfind("step,kl_0,", 0), 0u) << header;
  EXPECT_NE(header.find("kl_" + std::to_string(o.model.latent - 1)), std::string::npos);
  int rows = 0;
  while (std::getline(kl, row)) ++rows;
  EXPECT_EQ(rows, 2);

  // --init-from: lr 0 keeps the source weights.
  InfillerTrainOptions z = o;
  z.lr = z.lr_final = 0.0;
  z.max_steps = 1;
  z.init_from = dir + "/a.pt";
  z.out = dir + "/z.pt";
  TrainInfiller(train, val, z);
  const Infiller src = Infiller::Load(dir + "/a.pt"), copy = Infiller::Load(dir + "/z.pt");
  const MotionClip clip = SyntheticClip(90, 21);
  InfillOptions io;
  io.prior_mean = true;
  EXPECT_EQ(Infill(src, clip.pose_body, GapMask(90, 30, 30), io).samples[0],
            Infill(copy, clip.pose_body, GapMask(90, 30, 30), io).samples[0]);
  z.init_from = dir + "/missing.pt";
  z.out = dir + "/z2.pt";
  EXPECT_THROW(TrainInfiller(train, val, z), Error);
  InfillerTrainOptions bad = o;
  bad.out = dir + "/bad.pt";
  bad.rollout_prob = 1.5;
  EXPECT_THROW(TrainInfiller(train, val, bad), Error);

  // --frame-step: windows of every other frame train and are recorded; a step whose windows no
  // clip is long enough for (4: 197 frames of these 160), or one out of range, is refused.
  InfillerTrainOptions fs = o;
  fs.time_warp_prob = fs.rollout_prob = fs.inference_mask_prob = 0.0;
  fs.out = dir + "/step1.pt";
  const InfillerTrainReport st1 = TrainInfiller(train, val, fs);
  fs.frame_step = 2.0;
  fs.out = dir + "/step2.pt";
  const InfillerTrainReport st = TrainInfiller(train, val, fs);
  EXPECT_EQ(st.steps, 6);
  EXPECT_TRUE(std::isfinite(st.best_val_loss));
  EXPECT_NE(st.best_val_loss, st1.best_val_loss);  // other windows, everything else the same
  EXPECT_EQ(TrainedFrameStep(Infiller::Load(fs.out)), 2.0);
  EXPECT_EQ(TrainedFrameStep(Infiller::Load(dir + "/step1.pt")), 1.0);
  fs.frame_step = 4.0;
  fs.out = dir + "/step4.pt";
  std::string e = test::ErrorOf([&] { TrainInfiller(train, val, fs); });
  EXPECT_NE(e.find("no training clip has at least 197 frames"), std::string::npos) << e;
  fs.frame_step = 9.0;
  fs.out = dir + "/step9.pt";
  e = test::ErrorOf([&] { TrainInfiller(train, val, fs); });
  EXPECT_NE(e.find("frame_step 9 must lie in [1, 8]"), std::string::npos) << e;
}

}  // namespace
}  // namespace glamr::nn

namespace glamr::nn {
namespace {

TEST(InfillerTraining, WarmUpThenCosineDecay) {
  InfillerTrainOptions o;
  o.lr = 1e-3;
  o.lr_final = 1e-4;
  o.warmup_steps = 10;
  o.max_steps = 110;
  EXPECT_NEAR(InfillerLearningRate(o, 0), 1e-4, 1e-12);   // 1/10 of the peak
  EXPECT_NEAR(InfillerLearningRate(o, 9), 1e-3, 1e-12);   // end of the warm-up
  EXPECT_NEAR(InfillerLearningRate(o, 59), 5.5e-4, 1e-12);  // half way: the mean of peak and final
  EXPECT_NEAR(InfillerLearningRate(o, 109), 1e-4, 1e-12);  // last step
  o.lr_final = o.lr;
  EXPECT_NEAR(InfillerLearningRate(o, 80), 1e-3, 1e-12);  // constant when lr_final = lr
}

}  // namespace
}  // namespace glamr::nn

namespace glamr::nn {
namespace {

TEST(InfillerBoundaries, GapsAreRotatedOntoTheVisibleFramesOnBothSides) {
  // Two joints; the network is off by a constant 0.3 rad about x on joint 0 at the left visible
  // frame and 0.5 rad at the right one; joint 1 exact.
  const int T = 6;
  Eigen::MatrixXd net = Eigen::MatrixXd::Zero(T, 6), kept = Eigen::MatrixXd::Zero(T, 6);
  for (int t = 0; t < T; ++t) net(t, 2) = 0.1 * t;  // joint 0 turns about z in the network output
  kept = net;
  kept.block<1, 3>(0, 0) = Vec3(0.3, 0, 0).transpose();  // visible frame 0: net is the identity there
  kept.block<1, 3>(4, 0) = rot::MatrixToAxisAngle<double>(
                               Mat3(rot::AxisAngleToMatrix<double>(Vec3(0.5, 0, 0)) * rot::AxisAngleToMatrix<double>(Vec3(0, 0, 0.4))))
                               .transpose();
  const std::vector<bool> vis = {true, false, false, false, true, false};
  const Eigen::MatrixXd out = CorrectGapBoundaries(net, kept, vis);
  // Frame 2 is half way between frames 0 and 4: the correction is 0.4 rad about x.
  const Mat3 expect2 = rot::AxisAngleToMatrix<double>(Vec3(0.4, 0, 0)) * rot::AxisAngleToMatrix<double>(Vec3(0, 0, 0.2));
  EXPECT_LT((rot::AxisAngleToMatrix<double>(out.block<1, 3>(2, 0).transpose()) - expect2).norm(), 1e-9);
  // The trailing run (frame 5) only has a left side: frame 4's correction.
  const Mat3 expect5 = rot::AxisAngleToMatrix<double>(Vec3(0.5, 0, 0)) * rot::AxisAngleToMatrix<double>(Vec3(0, 0, 0.5));
  EXPECT_LT((rot::AxisAngleToMatrix<double>(out.block<1, 3>(5, 0).transpose()) - expect5).norm(), 1e-9);
  // Joint 1 was exact: untouched. Visible rows come back as the network's (the caller keeps its own).
  EXPECT_LT((out.rightCols<3>() - net.rightCols<3>()).norm(), 1e-12);
  EXPECT_LT((out.row(0) - net.row(0)).norm(), 1e-12);
  EXPECT_THROW(CorrectGapBoundaries(net, kept, std::vector<bool>(5, true)), Error);
}

}  // namespace
}  // namespace glamr::nn

namespace glamr::nn {
namespace {

// The first validation row's (val_loss, val_rec, val_kl) of a training log.
std::array<double, 3> FirstValidation(const std::string& csv_path) {
  std::ifstream csv(csv_path);
  std::string line;
  std::getline(csv, line);
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string tok; std::getline(ss, tok, ',');) f.push_back(tok);
    if (f.size() > 8 && !f[6].empty()) return {std::stod(f[6]), std::stod(f[7]), std::stod(f[8])};
  }
  ADD_FAILURE() << csv_path << ": no validation row";
  return {NAN, NAN, NAN};
}

// Free bits: with a zero learning rate the validation loss of the same network is
// rec + kl_weight * sum_d max(KL_d, floor); with a floor above every dimension's KL that is
// rec + kl_weight * latent * floor. The best-of-K prior-sample term adds a positive amount,
// nothing at weight 0, and falls when trained.
// Four synthetic training clips, one validation clip, and options for one step of the tiny
// network without dropout at learning rate 0, validated once (the latent tests below).
InfillerTrainOptions OneValidationRun(std::vector<MotionClip>* train, std::vector<MotionClip>* val) {
  for (int i = 0; i < 4; ++i) train->push_back(SyntheticClip(120, i));
  val->push_back(SyntheticClip(120, 10));
  InfillerTrainOptions o;
  o.model = TinyConfig();
  o.model.dropout = 0.0;
  o.batch_size = 8;
  o.max_steps = 1;
  o.val_every = 1;
  o.val_windows = 16;
  o.warmup_steps = 1;
  o.lr = o.lr_final = 0.0;
  return o;
}

TEST(InfillerTrain, FreeBitsAndBestOfPriorSamples) {
  const std::string dir = test::TempDir("infiller_train_latent");
  std::vector<MotionClip> train, val;
  InfillerTrainOptions o = OneValidationRun(&train, &val);
  o.kl_weight = 1.0;
  o.seed = 4;
  auto run = [&](const std::string& name, const InfillerTrainOptions& oo) {
    InfillerTrainOptions x = oo;
    x.out = dir + "/" + name + ".pt";
    const InfillerTrainReport r = TrainInfiller(train, val, x);
    return std::make_pair(r, FirstValidation(r.log_csv));
  };
  const auto [plain, plain_v] = run("plain", o);
  EXPECT_NEAR(plain_v[0], plain_v[1] + plain_v[2], 1e-4 * plain_v[0]);
  InfillerTrainOptions fb = o;
  fb.free_bits = 5.0;
  const auto [floored, floored_v] = run("fb", fb);
  ASSERT_LT(floored_v[2], fb.free_bits) << "every dimension's KL must lie below the floor for this check";
  EXPECT_NEAR(floored_v[1], plain_v[1], 1e-6);  // the same network and windows
  EXPECT_NEAR(floored_v[0], floored_v[1] + o.model.latent * fb.free_bits, 1e-4 * floored_v[0]);

  InfillerTrainOptions pk = o;
  pk.prior_samples = 3;
  const auto [prior, prior_v] = run("pk", pk);
  EXPECT_GT(prior_v[0], plain_v[0] + 1e-3);
  pk.prior_sample_weight = 0.0;
  const auto [prior0, prior0_v] = run("pk0", pk);
  EXPECT_NEAR(prior0_v[0], plain_v[0], 1e-6 * plain_v[0]);
  EXPECT_THROW(
      {
        InfillerTrainOptions bad = o;
        bad.free_bits = -1;
        run("bad", bad);
      },
      Error);
  // The pace and diversity terms score prior samples: they need them, and they change the loss.
  for (const auto& [speed, diversity, samples] : {std::tuple{1.0, 0.0, 0}, std::tuple{0.0, 1.0, 1}}) {
    InfillerTrainOptions bad = o;
    bad.speed_weight = speed;
    bad.diversity_weight = diversity;
    bad.prior_samples = samples;
    EXPECT_THROW(run("bad_terms", bad), Error) << speed << " " << diversity << " " << samples;
  }
  InfillerTrainOptions terms = o;
  terms.prior_samples = 3;
  terms.speed_weight = 1.0;
  terms.diversity_weight = 1.0;
  const auto [with_terms, with_terms_v] = run("terms", terms);
  EXPECT_GT(with_terms_v[0], prior_v[0] + 1e-3);

  // Which loss terms reach the prior: train 3 steps from the same weights and see whether the
  // prior's output layer moved. Without KL (weight 0) nothing but the prior-sample term trains
  // it; with a free-bits floor above every dimension's KL the KL gives it no gradient either.
  auto prior_moved = [&](const std::string& name, double kl_weight, double free_bits, int prior_samples) {
    InfillerTrainOptions t = o;
    t.kl_weight = kl_weight;
    t.free_bits = free_bits;
    t.prior_samples = prior_samples;
    t.lr = t.lr_final = 1e-3;
    t.max_steps = 3;
    t.val_every = 3;
    t.init_from = dir + "/plain.pt";
    t.out = dir + "/" + name + ".pt";
    TrainInfiller(train, val, t);
    const std::vector<int64_t> shape = {o.model.latent, o.model.d_model};
    const WeightsFileContents src = ReadWeightsFileNoTorch(t.init_from), dst = ReadWeightsFileNoTorch(t.out);
    const NamedTensor& before = FindTensor(src.tensors, "prior_mu.weight", shape, t.init_from);
    const NamedTensor& after = FindTensor(dst.tensors, "prior_mu.weight", shape, t.out);
    double change = 0;
    for (size_t k = 0; k < before.data.size(); ++k) change = std::max(change, std::abs(double(after.data[k]) - before.data[k]));
    return change;
  };
  EXPECT_EQ(prior_moved("no_kl", 0.0, 0.0, 0), 0.0);
  EXPECT_GT(prior_moved("no_kl_best_k", 0.0, 0.0, 3), 1e-5);
  EXPECT_GT(prior_moved("kl", 1.0, 0.0, 0), 1e-5);
  EXPECT_EQ(prior_moved("kl_under_floor", 1.0, 5.0, 0), 0.0);
}

// A one-mode infiller grows a multi-mode prior: mode 0 starts as its prior, the other modes
// next to it; with train_only_prior only the prior's tensors move (the decoder and encoder are
// bitwise those of init_from), and the mode terms reach the other modes' tokens. Mode counts
// that the prior samples cannot cover, and prior-only training from scratch, are errors.
TEST(InfillerTrain, PriorModesGrowFromOneModeAndTrainOnlyThePrior) {
  const std::string dir = test::TempDir("infiller_train_modes");
  std::vector<MotionClip> train, val;
  InfillerTrainOptions o = OneValidationRun(&train, &val);
  o.seed = 4;
  o.out = dir + "/one.pt";
  TrainInfiller(train, val, o);

  InfillerTrainOptions m = o;
  m.model.prior_modes = 3;
  m.prior_samples = 3;
  m.diversity_weight = 1.0;
  m.mode_kl_weight = 0.1;
  m.train_only_prior = true;
  m.init_from = o.out;
  m.lr = m.lr_final = 1e-2;
  m.max_steps = 3;
  m.val_every = 3;
  m.out = dir + "/modes.pt";
  TrainInfiller(train, val, m);
  const WeightsFileContents src = ReadWeightsFileNoTorch(o.out), dst = ReadWeightsFileNoTorch(m.out);
  const int64_t d = o.model.d_model;
  const NamedTensor& t1 = FindTensor(src.tensors, "prior_tokens", {2, 1, d}, o.out);
  const NamedTensor& t3 = FindTensor(dst.tensors, "prior_tokens", {2, 3, d}, m.out);
  auto max_change = [](const std::vector<float>& a, const std::vector<float>& b) {
    double c = 0;
    for (size_t k = 0; k < a.size(); ++k) c = std::max(c, std::abs(double(a[k]) - b[k]));
    return c;
  };
  std::vector<float> mode2(t3.data.begin() + 2 * d, t3.data.begin() + 3 * d);  // token 0 of mode 2
  std::vector<float> tok0(t1.data.begin(), t1.data.begin() + d);
  EXPECT_GT(max_change(mode2, tok0), 1e-4);  // trained and grown with noise
  int prior_moved = 0;
  for (const NamedTensor& a : src.tensors) {
    if (a.name == "prior_tokens") continue;
    const NamedTensor& b = FindTensor(dst.tensors, a.name, a.shape, m.out);
    const bool prior_part = a.name.rfind("prior", 0) == 0;
    if (!prior_part) {
      EXPECT_EQ(max_change(a.data, b.data), 0.0) << a.name;
    }
    prior_moved += prior_part && max_change(a.data, b.data) > 0 ? 1 : 0;
  }
  EXPECT_GT(prior_moved, 0);
  EXPECT_EQ(Infiller::Load(m.out).config().prior_modes, 3);

  // Grown without training (lr 0): mode 0 is the source's prior exactly.
  InfillerTrainOptions g = m;
  g.lr = g.lr_final = 0.0;
  g.max_steps = 1;
  g.val_every = 1;
  g.out = dir + "/grown.pt";
  TrainInfiller(train, val, g);
  const WeightsFileContents grown = ReadWeightsFileNoTorch(g.out);
  const NamedTensor& tg = FindTensor(grown.tensors, "prior_tokens", {2, 3, d}, g.out);
  for (int tok = 0; tok < 2; ++tok)
    for (int64_t k = 0; k < d; ++k) EXPECT_EQ(tg.data[(tok * 3) * d + k], t1.data[tok * d + k]);

  InfillerTrainOptions bad = m;
  bad.prior_samples = 2;
  bad.out = dir + "/bad.pt";
  EXPECT_THROW(TrainInfiller(train, val, bad), Error);
  bad = m;
  bad.init_from.clear();
  bad.out = dir + "/bad2.pt";
  EXPECT_THROW(TrainInfiller(train, val, bad), Error);
  std::filesystem::remove_all(dir);
}

// Selecting by the best prior sample: the weights written are those of the validation whose
// best-of-K error is lowest (marked *best), whatever the loss did; changing the criterion on
// resume starts the selection over; it needs prior samples.
TEST(InfillerTrain, SelectionByTheBestPriorSample) {
  const std::string dir = test::TempDir("infiller_train_select");
  std::vector<MotionClip> train, val;
  InfillerTrainOptions o = OneValidationRun(&train, &val);
  o.seed = 5;
  o.prior_samples = 2;
  o.speed_weight = 5.0;  // a loss that is not the selection's criterion
  o.lr = o.lr_final = 3e-3;
  o.max_steps = 6;
  o.select_best_of_prior_samples = true;
  o.out = dir + "/m.pt";
  std::vector<std::pair<double, bool>> vals;  // best-of-K error, marked best
  const InfillerTrainReport r = TrainInfiller(train, val, o, [&](const std::string& line) {
    const size_t k = line.find("best of 2 prior samples ");
    if (k != std::string::npos) vals.emplace_back(std::stod(line.substr(k + 24)), line.find("*best") != std::string::npos);
  });
  ASSERT_EQ(vals.size(), 6u);
  double lowest = 1e300;
  for (const auto& [v, best] : vals) {
    EXPECT_EQ(best, v < lowest) << v;  // every new low is kept, nothing else
    lowest = std::min(lowest, v);
  }
  EXPECT_NEAR(r.best_val_loss, lowest, 1e-4 * lowest);
  // Resuming with the loss as the criterion starts the selection over.
  InfillerTrainOptions l = o;
  l.select_best_of_prior_samples = false;
  l.max_steps = 7;
  bool restarted = false;
  TrainInfiller(train, val, l, [&](const std::string& line) { restarted |= line.find("selection starts over") != std::string::npos; });
  EXPECT_TRUE(restarted);
  o.prior_samples = 0;
  EXPECT_THROW(TrainInfiller(train, val, o), Error);
}

// The latent diagnosis: one row per kind of z; a single z has no diversity and its best of
// samples is its error; samples differ; the truth's own speed ratio is finite.
TEST(InfillerTrain, LatentDiagnosisRows) {
  std::vector<MotionClip> clips;
  for (int i = 0; i < 3; ++i) clips.push_back(SyntheticClip(120, i));
  const Infiller net(TinyConfig(), 9);
  InfillerTrainOptions o;
  o.seed = 2;
  const LatentDiagnosis d = DiagnoseInfillerLatent(net, clips, o, 20, 3);
  EXPECT_EQ(d.windows, 20);
  ASSERT_EQ(d.rows.size(), 5u);
  EXPECT_EQ(d.rows[0].z, "posterior mean");
  EXPECT_EQ(d.rows[3].z, "prior samples");
  for (int r : {0, 2, 4}) {
    EXPECT_DOUBLE_EQ(d.rows[r].diversity_deg, 0.0) << d.rows[r].z;
    EXPECT_NEAR(d.rows[r].best_occluded_rec, d.rows[r].occluded_rec, 1e-6 * d.rows[r].occluded_rec) << d.rows[r].z;
  }
  for (int r : {1, 3}) {
    EXPECT_GT(d.rows[r].diversity_deg, 0.0) << d.rows[r].z;
    EXPECT_LE(d.rows[r].best_occluded_rec, d.rows[r].occluded_rec * 1.0001) << d.rows[r].z;
  }
  for (const LatentDiagnosisRow& r : d.rows) EXPECT_TRUE(std::isfinite(r.speed_ratio) && r.speed_ratio > 0) << r.z;
  EXPECT_GT(d.prior_sigma, 0.0);
  EXPECT_NE(LatentDiagnosisText(d).find("| prior samples |"), std::string::npos);
  o.inference_mask_prob = 1.0;
  EXPECT_EQ(DiagnoseInfillerLatent(net, clips, o, 10, 2).windows, 10);
  EXPECT_THROW(DiagnoseInfillerLatent(net, clips, o, 10, 1), Error);
}

}  // namespace
}  // namespace glamr::nn

// Stage II of GLAMR: the generative motion infiller (a Transformer CVAE, section 3.1 of the
// paper). Given a body-pose sequence with occluded frames it produces complete sequences:
// N samples from the learned prior, or the prior mean. Only the 69-d body pose theta is
// infilled; root orientation and translation belong to the trajectory predictor.
//
// This header needs only Eigen and the standard library. Inference (Load, Infill) is torch-free
// (library glamr_nn_infer: the network runs in Eigen); the seeded constructor and Save are in
// glamr_nn, with training.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "src/motion/motion_match.h"
#include "src/motion/resample.h"

namespace glamr::nn {

// Network sizes and window layout. The defaults are sized to train on 2 CPU cores in about
// an hour (see models/infiller.md); the authors' sizes are d_model 256, ff 512, latent 128.
struct InfillerConfig {
  int d_model = 128;
  int heads = 4;
  int feedforward = 256;
  int latent = 64;
  int encoder_layers = 2;    // context encoder
  int posterior_layers = 2;  // q(z | X, C)
  int prior_layers = 1;      // p(z | C)
  // Modes of the learned prior: M pairs of tokens attend the context through the same prior
  // layers, each giving a diagonal Gaussian. Inference draws sample i from mode i mod M (the
  // prior mean is mode 0's); 1 is the paper's single Gaussian. A multi-modal prior puts its M
  // samples at M different motions instead of scattering them round the average one (Yuan &
  // Kitani's DLow, ECCV 2020, with the sampler inside the prior; models/infiller.md).
  int prior_modes = 1;
  int decoder_layers = 2;
  int mlp_hidden1 = 256, mlp_hidden2 = 128;  // output MLP before the linear map to the pose
  double dropout = 0.1;
  // Window: `context` frames already infilled, `infill` frames to fill, `lookahead` raw frames.
  int context = 10, infill = 30, lookahead = 10;

  int window() const { return context + infill + lookahead; }
};

// A trained (or freshly initialised) infiller. Movable, not copyable.
class Infiller {
 public:
  // Randomly initialised weights, deterministic in `seed`. Needs LibTorch: defined in glamr_nn
  // (infiller_torch.cc), not in the torch-free glamr_nn_infer.
  explicit Infiller(const InfillerConfig& config = {}, uint64_t seed = 0);
  // A network read elsewhere (Load; the torch side's conversions). Impl: infiller_backend.h.
  struct Impl;
  explicit Infiller(std::unique_ptr<Impl> impl);
  ~Infiller();
  Infiller(Infiller&&) noexcept;
  Infiller& operator=(Infiller&&) noexcept;

  // Reads weights and configuration written by Save, without LibTorch (weights_reader.h), and
  // verifies their checksum; throws naming the file when it is not an infiller checkpoint or is
  // damaged.
  static Infiller Load(const std::string& path);
  // Writes weights, configuration and `metadata` (free text, e.g. JSON) atomically. Needs
  // LibTorch (glamr_nn).
  void Save(const std::string& path, const std::string& metadata = "") const;

  const InfillerConfig& config() const;
  // Metadata stored with the weights ("" for a fresh network).
  const std::string& metadata() const;
  int64_t num_parameters() const;

  Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

struct InfillOptions {
  int num_samples = 1;      // samples drawn from the prior, sample i with seed + i (from mode i mod prior_modes)
  bool prior_mean = false;  // use z = prior mean instead (one result, no randomness)
  uint64_t seed = 0;
  double temperature = 1.0;  // samples: z = mu + temperature * sigma * eps (0 gives the prior mean)
  bool keep_visible = true;  // visible frames are copied from the input (the paper's choice)
  // Rotate each gap's infilled frames so that they meet the kept visible frames on both sides
  // (CorrectGapBoundaries): the network's reconstruction of a visible frame is never exact,
  // and keeping the visible frames would otherwise leave a jump at each end of the gap.
  bool boundary_correction = true;
  // Also infill the time-reversed sequence and blend the two passes across every gap (weight of
  // the reversed pass rising linearly from 0 after the visible frame before the gap to 1 at the
  // visible frame after it; per-joint slerp), so that long gaps are anchored at both ends. A
  // gap at the start takes the reversed pass, one at the end the forward pass. The reversed
  // pass draws its samples with seeds seed + i + kReverseSeedOffset. Doubles the network work;
  // measured in docs/infiller.md (false: the paper's single forward pass).
  bool bidirectional = true;
  // How the two passes meet inside a gap. kLinear: the reversed pass's weight rises linearly
  // across the whole gap; two gaits out of phase then average to a standing pose in the middle
  // of a long gap. kBestMatch: in gaps longer than 2 * blend_frames, the passes switch where
  // they are closest (the frame of the middle half of the gap with the smallest summed joint
  // rotation angle between them), cross-fading over blend_frames frames centred there; shorter
  // gaps blend linearly.
  enum class Blend { kLinear, kBestMatch };
  Blend blend = Blend::kBestMatch;
  int blend_frames = 10;
  // Long gaps: a coarse infiller, trained on the clips at one frame in coarse_step (`glamr train
  // infiller --frame-step`), first fills the sequence subsampled that way, where one window
  // spans coarse_step times as many frames and sees both ends of gaps that the sliding windows
  // would chain across. Its frames inside every gap of at least coarse_min_gap frames become
  // keyframes, and this infiller fills the frames between them. Sample i's keyframes come from
  // the coarse infiller's sample i. Null: off. coarse_step 0: the step its training metadata
  // records (TrainedFrameStep); a given step must match a recorded one. Infill throws when
  // neither gives a step of at least 2, whether or not a gap is long enough.
  const Infiller* coarse = nullptr;
  int coarse_step = 0;
  int coarse_min_gap = 60;
  // Motion matching (src/motion/motion_match.h): the last match_samples of the num_samples
  // samples fill every gap with real library motion (MotionMatchInfill, its best matches in
  // turn) instead of the network's; the network draws the others, with the seeds it would
  // draw num_samples - match_samples samples with (the same up to float rounding: the batch
  // is smaller). Null or 0: off. Not used for the prior mean.
  const MotionMatchDatabase* match = nullptr;
  int match_samples = 0;
  MotionMatchOptions match_options;
};

// The frame step an infiller was trained with (`glamr train infiller --frame-step`, the
// "frame_step" of its training metadata); 0 when its metadata does not record one (weights
// trained before the option, or built in memory).
double TrainedFrameStep(const Infiller& infiller);

inline constexpr uint64_t kReverseSeedOffset = 0x5DEECE66DULL;

// CorrectGapBoundaries (src/motion/resample.h), which infilling applies to every gap.
using glamr::CorrectGapBoundaries;

struct InfillResult {
  std::vector<Eigen::MatrixXd> samples;  // each T x 69 axis-angle body pose
  int windows_run = 0;                   // network windows evaluated (those with occluded frames)
};

// Fills the frames where visible[t] is false. pose_body is T x 69 (axis-angle of joints
// 1..23); occluded rows are ignored whatever they hold. Windows slide by config().infill
// frames; each window's context is the previous window's output. Occlusions at the start or
// the end are extrapolated. Deterministic in options.seed. Throws on mismatched sizes.
InfillResult Infill(const Infiller& infiller, const Eigen::MatrixXd& pose_body, const std::vector<bool>& visible,
                    const InfillOptions& options = {});

}  // namespace glamr::nn

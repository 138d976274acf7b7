// Stage III of GLAMR: the global trajectory predictor (section 3.2 of the paper), a CVAE with
// bidirectional LSTMs that turns an occlusion-free body motion into the person's global root
// trajectory (world pelvis positions and root orientations).
//
// Input per frame: the 69 coordinates of joints 1..23 from forward kinematics of the default
// body's rest skeleton (betas 0) under the body pose, with zero root rotation and the root at
// the origin (TrajInputFeatures). Output per frame: the 11-number egocentric trajectory psi of
// src/motion/ego_trajectory.h, accumulated by EgoToGlobal. The "no ego" variant (paper Table 4)
// instead outputs the global position and 6D orientation directly, in the frame of the
// sequence's first frame (xy = 0, heading 0).
//
// This header needs only Eigen and the standard library. Inference (Load, PredictTrajectory) is
// torch-free (library glamr_nn_infer: the network runs in Eigen); the seeded constructor, Save
// and SetTrajPredThreads are in glamr_nn, with training.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace glamr::nn {

// Network sizes. The defaults are sized to train on one CPU thread in well under an hour
// (models/trajpred.md); the authors use MLPs 512-256, LSTM 128 per direction, latent 128.
struct TrajPredConfig {
  bool ego = true;                           // false: the "no ego" variant (direct global output)
  int mlp_hidden1 = 256, mlp_hidden2 = 128;  // per-frame input MLP of the context encoder
  int lstm_hidden = 64;                      // per direction; two bidirectional layers
  int lstm_layers = 2;
  int posterior_hidden = 128;                // per-frame MLP of q(z | psi, C), then one BiLSTM layer
  int latent = 32;
  int dec_hidden1 = 256, dec_hidden2 = 128;  // per-frame decoder MLP on [z, context]
  // A 70th input per frame: 1 where the body pose was seen, 0 where Stage II infilled it, so
  // that the network can carry speed and direction across gaps from the visible stretches.
  bool visibility_input = false;

  int input_dim() const { return visibility_input ? 70 : 69; }

  int output_dim() const { return ego ? 11 : 9; }
};

// A trained (or freshly initialised) trajectory predictor. Movable, not copyable.
class TrajPredictor {
 public:
  // Randomly initialised weights, deterministic in `seed`. Needs LibTorch: defined in glamr_nn
  // (trajpred_torch.cc), not in the torch-free glamr_nn_infer.
  explicit TrajPredictor(const TrajPredConfig& config = {}, uint64_t seed = 0);
  // A network read elsewhere (Load; the torch side's conversions). Impl: trajpred_backend.h.
  struct Impl;
  explicit TrajPredictor(std::unique_ptr<Impl> impl);
  // A predictor without weights, for callers that need one but never predict (the pipeline
  // without Stage III): PredictTrajectory on it throws. Torch-free.
  static TrajPredictor None();
  ~TrajPredictor();
  TrajPredictor(TrajPredictor&&) noexcept;
  TrajPredictor& operator=(TrajPredictor&&) noexcept;

  // Reads weights and configuration written by Save, without LibTorch (weights_reader.h), and
  // verifies their checksum; throws naming the file when it is not a trajectory-predictor
  // checkpoint or is damaged.
  static TrajPredictor Load(const std::string& path);
  // Writes weights, configuration and `metadata` (free text, e.g. JSON) atomically. Needs
  // LibTorch (glamr_nn).
  void Save(const std::string& path, const std::string& metadata = "") const;

  const TrajPredConfig& config() const;
  const std::string& metadata() const;
  int64_t num_parameters() const;
  bool has_weights() const { return impl_ != nullptr; }

  Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

// The network input of a body motion: pose_body T x 69 (axis-angle of joints 1..23) to
// T x 69 joint positions (metres, model frame, joints 1..23). Throws on a wrong column count.
Eigen::MatrixXd TrajInputFeatures(const Eigen::MatrixXd& pose_body);

struct TrajPredictOptions {
  int num_samples = 1;      // samples from the learned prior; all share one network pass
  bool prior_mean = false;  // z = prior mean instead (one result, no randomness)
  uint64_t seed = 0;
  // Where the trajectory starts: frame 0's xy (metres) and heading (radians, 0 faces +x).
  double start_x = 0, start_y = 0, start_heading = 0;
  // Per-frame visibility of the body pose (T; empty = every frame seen). Used only by a
  // predictor with config().visibility_input; ignored by the others.
  std::vector<bool> visible;
};

struct TrajSample {
  Eigen::MatrixXd ego;          // T x 11 egocentric trajectory (no-ego variant: GlobalToEgo of its output)
  Eigen::MatrixXd trans;        // T x 3 world pelvis position
  Eigen::MatrixXd root_orient;  // T x 3 axis-angle, base orientation included
};

// Predicts the global trajectory of a body motion (pose_body T x 69, T >= 1). Deterministic
// in options.seed. Throws on a wrong column count or num_samples < 1.
std::vector<TrajSample> PredictTrajectory(const TrajPredictor& predictor, const Eigen::MatrixXd& pose_body,
                                          const TrajPredictOptions& options = {});
// The same from precomputed TrajInputFeatures (T x 69; or T x 70 with the visibility column
// already appended, for a predictor with visibility_input, in which case options.visible is
// not used).
std::vector<TrajSample> PredictTrajectoryFromFeatures(const TrajPredictor& predictor, const Eigen::MatrixXd& features,
                                                      const TrajPredictOptions& options = {});

// Sets LibTorch's intra-op thread count (process-wide) for callers that cannot include LibTorch.
void SetTrajPredThreads(int threads);

}  // namespace glamr::nn

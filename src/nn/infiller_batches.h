// The infiller's training data pipeline (infiller_train.cc: random windows of the clips'
// body pose, left-right mirroring, the occlusions of SampleOcclusion) for other infilling
// networks trained on the same data (ConvAE). Internal to src/nn: it exposes torch tensors.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "src/motion/clip.h"
#include "src/nn/infiller_train.h"

namespace glamr::nn {

struct InfillerTrainBatch {
  torch::Tensor pose6d;   // (W, B, 138) 6D body pose, W = options.model.window()
  torch::Tensor visible;  // (B, W) bool, false on the sampled occlusion
};

// Windows of options.model.window() frames from the clips long enough (mirrored with
// probability 1/2 when `mirror`), each with one occlusion drawn as TrainInfiller draws it.
class InfillerBatchSource {
 public:
  InfillerBatchSource(const std::vector<MotionClip>& clips, const InfillerTrainOptions& options, bool mirror);
  ~InfillerBatchSource();
  size_t num_clips() const;
  int64_t num_starts() const;  // distinct window starts
  // `batch` windows, deterministic in `seed`.
  InfillerTrainBatch Make(int batch, uint64_t seed) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace glamr::nn

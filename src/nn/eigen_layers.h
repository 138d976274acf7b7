// Inference-only layers in Eigen (float32, eval mode: no dropout) that compute what LibTorch's
// layers of the same name compute, read from the tensors of a weights file (weights_reader.h).
// Internal to src/nn; torch-free.
//
// A batch of N sequences of length L is one row-major matrix of N * L rows, sample-major
// (row n * L + l), one feature vector a row.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "src/nn/weights_reader.h"

namespace glamr::nn {

using MatF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowF = Eigen::Matrix<float, 1, Eigen::Dynamic>;

// Reads tensors by name (prefix + name) with the shapes the network expects; errors name the file.
class TensorSource {
 public:
  TensorSource(const NamedTensors& tensors, std::string path) : tensors_(tensors), path_(std::move(path)) {}
  MatF Matrix(const std::string& name, int64_t rows, int64_t cols) const;
  RowF Vector(const std::string& name, int64_t n) const;
  // A tensor of any shape with `rows * cols` elements, as a matrix (e.g. tokens (2, 1, d)).
  MatF Reshaped(const std::string& name, const std::vector<int64_t>& shape, int64_t rows, int64_t cols) const;
  const std::string& path() const { return path_; }

 private:
  const NamedTensors& tensors_;
  std::string path_;
};

struct LinearF {
  MatF w;  // out x in
  RowF b;  // out
  void Load(const TensorSource& src, const std::string& prefix, int64_t in, int64_t out);
  MatF Forward(const MatF& x) const;
  int64_t in() const { return w.cols(); }
  int64_t out() const { return w.rows(); }
};

void ReluInPlace(MatF* x);
void GeluInPlace(MatF* x);  // exact (erf) GELU, torch's default

struct LayerNormF {
  RowF g, b;
  float eps = 1e-5f;
  void Load(const TensorSource& src, const std::string& prefix, int64_t d);
  void ForwardInPlace(MatF* x) const;
};

// torch::nn::MultiheadAttention (packed in_proj, no bias_k/v, no add_zero_attn).
struct MultiheadAttentionF {
  MatF in_w;  // 3d x d
  RowF in_b;  // 3d
  LinearF out;
  int heads = 1;
  void Load(const TensorSource& src, const std::string& prefix, int64_t d, int heads);
  // q: N * Lq rows, kv: N * Lk rows; key_ignored: N * Lk flags (true = masked out) or empty.
  MatF Forward(const MatF& q, const MatF& kv, int N, int Lq, int Lk, const std::vector<char>& key_ignored) const;
};

// torch::nn::TransformerEncoderLayer, post-norm, ReLU feed-forward.
struct EncoderLayerF {
  MultiheadAttentionF self_attn;
  LinearF linear1, linear2;
  LayerNormF norm1, norm2;
  void Load(const TensorSource& src, const std::string& prefix, int64_t d, int heads, int64_t ff);
  MatF Forward(const MatF& x, int N, int L, const std::vector<char>& key_ignored) const;
};

// torch::nn::TransformerDecoderLayer, post-norm, ReLU feed-forward; memory_ignored is the
// memory's key-padding mask.
struct DecoderLayerF {
  MultiheadAttentionF self_attn, cross_attn;
  LinearF linear1, linear2;
  LayerNormF norm1, norm2, norm3;
  void Load(const TensorSource& src, const std::string& prefix, int64_t d, int heads, int64_t ff);
  MatF Forward(const MatF& x, int N, int L, const MatF& memory, int Lm, const std::vector<char>& memory_ignored) const;
};

// torch::nn::LSTM, batch-first, bidirectional, `layers` layers; one sequence (T rows) at a time.
struct BiLstmF {
  struct Direction {
    MatF w_ih, w_hh;  // 4H x in, 4H x H (gates i, f, g, o)
    RowF b_ih, b_hh;
  };
  std::vector<Direction> fwd, bwd;  // per layer
  int hidden = 0;
  void Load(const TensorSource& src, const std::string& prefix, int64_t in, int hidden, int layers);
  MatF Forward(const MatF& x) const;  // T x in -> T x 2H
};

}  // namespace glamr::nn

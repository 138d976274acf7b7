#include "src/nn/eigen_layers.h"

#include <cmath>
#include <limits>

#include "src/core/error.h"

namespace glamr::nn {

MatF TensorSource::Matrix(const std::string& name, int64_t rows, int64_t cols) const {
  return Reshaped(name, {rows, cols}, rows, cols);
}

RowF TensorSource::Vector(const std::string& name, int64_t n) const {
  const NamedTensor& t = FindTensor(tensors_, name, {n}, path_);
  return Eigen::Map<const RowF>(t.data.data(), n);
}

MatF TensorSource::Reshaped(const std::string& name, const std::vector<int64_t>& shape, int64_t rows, int64_t cols) const {
  const NamedTensor& t = FindTensor(tensors_, name, shape, path_);
  if (t.numel() != rows * cols) throw MakeError(path_, ": tensor 'net.", name, "' does not have ", rows, " x ", cols, " elements");
  return Eigen::Map<const MatF>(t.data.data(), rows, cols);
}

void LinearF::Load(const TensorSource& src, const std::string& prefix, int64_t in, int64_t out) {
  w = src.Matrix(prefix + ".weight", out, in);
  b = src.Vector(prefix + ".bias", out);
}

MatF LinearF::Forward(const MatF& x) const {
  MatF y = x * w.transpose();
  y.rowwise() += b;
  return y;
}

void ReluInPlace(MatF* x) { *x = x->cwiseMax(0.0f); }

void GeluInPlace(MatF* x) {
  const float r = static_cast<float>(M_SQRT1_2);
  for (Eigen::Index i = 0; i < x->size(); ++i) {
    float& v = x->data()[i];
    v = 0.5f * v * (1.0f + std::erf(v * r));
  }
}

void LayerNormF::Load(const TensorSource& src, const std::string& prefix, int64_t d) {
  g = src.Vector(prefix + ".weight", d);
  b = src.Vector(prefix + ".bias", d);
}

void LayerNormF::ForwardInPlace(MatF* x) const {
  const float n = static_cast<float>(x->cols());
  for (Eigen::Index r = 0; r < x->rows(); ++r) {
    auto row = x->row(r);
    const float mean = row.sum() / n;
    row.array() -= mean;
    const float var = row.squaredNorm() / n;
    row *= 1.0f / std::sqrt(var + eps);
    row = row.cwiseProduct(g) + b;
  }
}

void MultiheadAttentionF::Load(const TensorSource& src, const std::string& prefix, int64_t d, int h) {
  in_w = src.Matrix(prefix + ".in_proj_weight", 3 * d, d);
  in_b = src.Vector(prefix + ".in_proj_bias", 3 * d);
  out.Load(src, prefix + ".out_proj", d, d);
  heads = h;
}

MatF MultiheadAttentionF::Forward(const MatF& q_in, const MatF& kv_in, int N, int Lq, int Lk,
                                  const std::vector<char>& key_ignored) const {
  const int d = static_cast<int>(in_w.cols()), hd = d / heads;
  const float scale = 1.0f / std::sqrt(static_cast<float>(hd));
  MatF q = q_in * in_w.topRows(d).transpose();
  q.rowwise() += in_b.head(d);
  q *= scale;
  MatF kv = kv_in * in_w.bottomRows(2 * d).transpose();
  kv.rowwise() += in_b.tail(2 * d);
  MatF att(static_cast<Eigen::Index>(N) * Lq, d);
  MatF s(Lq, Lk);
  const float neg_inf = -std::numeric_limits<float>::infinity();
  for (int n = 0; n < N; ++n)
    for (int h = 0; h < heads; ++h) {
      const auto Q = q.block(static_cast<Eigen::Index>(n) * Lq, h * hd, Lq, hd);
      const auto K = kv.block(static_cast<Eigen::Index>(n) * Lk, h * hd, Lk, hd);
      const auto V = kv.block(static_cast<Eigen::Index>(n) * Lk, d + h * hd, Lk, hd);
      s.noalias() = Q * K.transpose();
      if (!key_ignored.empty())
        for (int k = 0; k < Lk; ++k)
          if (key_ignored[static_cast<size_t>(n) * Lk + k]) s.col(k).setConstant(neg_inf);
      for (int r = 0; r < Lq; ++r) {
        auto row = s.row(r);
        const float m = row.maxCoeff();
        row = (row.array() - m).exp();
        row /= row.sum();
      }
      att.block(static_cast<Eigen::Index>(n) * Lq, h * hd, Lq, hd).noalias() = s * V;
    }
  return out.Forward(att);
}

void EncoderLayerF::Load(const TensorSource& src, const std::string& p, int64_t d, int heads, int64_t ff) {
  self_attn.Load(src, p + ".self_attn", d, heads);
  linear1.Load(src, p + ".linear1", d, ff);
  linear2.Load(src, p + ".linear2", ff, d);
  norm1.Load(src, p + ".norm1", d);
  norm2.Load(src, p + ".norm2", d);
}

MatF EncoderLayerF::Forward(const MatF& x, int N, int L, const std::vector<char>& key_ignored) const {
  MatF h = x + self_attn.Forward(x, x, N, L, L, key_ignored);
  norm1.ForwardInPlace(&h);
  MatF f = linear1.Forward(h);
  ReluInPlace(&f);
  h += linear2.Forward(f);
  norm2.ForwardInPlace(&h);
  return h;
}

void DecoderLayerF::Load(const TensorSource& src, const std::string& p, int64_t d, int heads, int64_t ff) {
  self_attn.Load(src, p + ".self_attn", d, heads);
  cross_attn.Load(src, p + ".multihead_attn", d, heads);
  linear1.Load(src, p + ".linear1", d, ff);
  linear2.Load(src, p + ".linear2", ff, d);
  norm1.Load(src, p + ".norm1", d);
  norm2.Load(src, p + ".norm2", d);
  norm3.Load(src, p + ".norm3", d);
}

MatF DecoderLayerF::Forward(const MatF& x, int N, int L, const MatF& memory, int Lm, const std::vector<char>& memory_ignored) const {
  MatF h = x + self_attn.Forward(x, x, N, L, L, {});
  norm1.ForwardInPlace(&h);
  h += cross_attn.Forward(h, memory, N, L, Lm, memory_ignored);
  norm2.ForwardInPlace(&h);
  MatF f = linear1.Forward(h);
  ReluInPlace(&f);
  h += linear2.Forward(f);
  norm3.ForwardInPlace(&h);
  return h;
}

void BiLstmF::Load(const TensorSource& src, const std::string& p, int64_t in, int H, int layers) {
  hidden = H;
  fwd.assign(layers, {});
  bwd.assign(layers, {});
  for (int l = 0; l < layers; ++l) {
    const int64_t lin = l == 0 ? in : 2 * H;
    for (int dir = 0; dir < 2; ++dir) {
      Direction& D = dir ? bwd[l] : fwd[l];
      const std::string s = std::to_string(l) + (dir ? "_reverse" : "");
      D.w_ih = src.Matrix(p + ".weight_ih_l" + s, 4 * H, lin);
      D.w_hh = src.Matrix(p + ".weight_hh_l" + s, 4 * H, H);
      D.b_ih = src.Vector(p + ".bias_ih_l" + s, 4 * H);
      D.b_hh = src.Vector(p + ".bias_hh_l" + s, 4 * H);
    }
  }
}

MatF BiLstmF::Forward(const MatF& x_in) const {
  const int H = hidden;
  const Eigen::Index T = x_in.rows();
  MatF x = x_in;
  for (size_t l = 0; l < fwd.size(); ++l) {
    MatF y(T, 2 * H);
    for (int dir = 0; dir < 2; ++dir) {
      const Direction& D = dir ? bwd[l] : fwd[l];
      MatF xw = x * D.w_ih.transpose();
      xw.rowwise() += D.b_ih;
      RowF h = RowF::Zero(H), c = RowF::Zero(H), g(4 * H);
      for (Eigen::Index k = 0; k < T; ++k) {
        const Eigen::Index t = dir ? T - 1 - k : k;
        g.noalias() = h * D.w_hh.transpose();
        g += xw.row(t) + D.b_hh;
        for (int j = 0; j < H; ++j) {
          const float i = 1.0f / (1.0f + std::exp(-g[j]));
          const float f = 1.0f / (1.0f + std::exp(-g[H + j]));
          const float gg = std::tanh(g[2 * H + j]);
          const float o = 1.0f / (1.0f + std::exp(-g[3 * H + j]));
          c[j] = f * c[j] + i * gg;
          h[j] = o * std::tanh(c[j]);
        }
        y.block(t, dir * H, 1, H) = h;
      }
    }
    x = std::move(y);
  }
  return x;
}

}  // namespace glamr::nn

// The procedural default body.
//
// Geometry: a smooth union of round cones and ellipsoids hung on an anthropometric skeleton
// (about 1.70 m), turned into one closed mesh by surface nets on a regular grid and relaxed
// onto the iso-surface. Skin weights come from how close a vertex is to each bone's
// primitives. The joint regressor is solved per joint so that regressed joints equal the
// forward-kinematics joints for every pose (and follow every shape direction), which is what
// a consumer of the SMPL layout assumes of J_regressor.
#include "src/body/default_body.h"

#include <Eigen/Dense>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <numeric>

#include "src/core/cache_dir.h"
#include "src/core/error.h"
#include "src/core/npy.h"

namespace glamr {
namespace {

constexpr double kPelvisHeight = 0.94;  // floor to pelvis joint, metres

// A point given as (lateral x, height above the floor, forward z) in the model frame.
Eigen::Vector3d F(double x, double h, double z) { return {x, h - kPelvisHeight, z}; }

JointMat SkeletonJoints() {
  JointMat J;
  auto set = [&](int j, const Eigen::Vector3d& p) { J.row(j) = p.transpose(); };
  set(0, F(0, 0.94, 0));
  set(3, F(0, 1.05, -0.015));
  set(6, F(0, 1.18, -0.005));
  set(9, F(0, 1.25, 0.0));
  set(12, F(0, 1.47, -0.015));
  set(15, F(0, 1.555, 0.01));
  for (int s : {+1, -1}) {
    const int L = s > 0 ? 0 : 1;  // 0 for left joints (odd SMPL index pairs start with L)
    set(1 + L, F(s * 0.085, 0.86, -0.005));
    set(4 + L, F(s * 0.095, 0.48, 0.005));
    set(7 + L, F(s * 0.100, 0.075, -0.03));
    set(10 + L, F(s * 0.110, 0.02, 0.10));
    set(13 + L, F(s * 0.075, 1.40, -0.01));
    set(16 + L, F(s * 0.185, 1.40, -0.015));
    set(18 + L, F(s * 0.455, 1.40, -0.02));
    set(20 + L, F(s * 0.705, 1.40, -0.015));
    set(22 + L, F(s * 0.790, 1.395, -0.01));
  }
  return J;
}

struct Primitive {
  enum Kind { kCone, kEllipsoid } kind;
  Eigen::Vector3d a, b;  // cone: axis ends; ellipsoid: centre and radii
  double ra = 0, rb = 0;
  int bone = 0;
  bool torso = false;  // torso pieces blend among themselves with a wider radius
  double Sdf(const Eigen::Vector3d& p) const {
    if (kind == kCone) {
      const Eigen::Vector3d ab = b - a;
      const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      return (p - (a + t * ab)).norm() - (ra + t * (rb - ra));
    }
    const Eigen::Vector3d q = p - a;
    const double k0 = q.cwiseQuotient(b).norm();
    const double k1 = q.cwiseQuotient(b.cwiseProduct(b)).norm();
    if (k1 < 1e-12) return -b.minCoeff();
    return k0 * (k0 - 1.0) / k1;
  }
};

std::vector<Primitive> BodyPrimitives() {
  std::vector<Primitive> P;
  auto cone = [&](int bone, Eigen::Vector3d a, Eigen::Vector3d b, double ra, double rb) {
    P.push_back({Primitive::kCone, a, b, ra, rb, bone});
  };
  auto ell = [&](int bone, Eigen::Vector3d c, Eigen::Vector3d r) { P.push_back({Primitive::kEllipsoid, c, r, 0, 0, bone}); };
  auto torso = [&](int bone, Eigen::Vector3d c, Eigen::Vector3d r) {
    P.push_back({Primitive::kEllipsoid, c, r, 0, 0, bone, true});
  };
  // Torso, neck and head.
  torso(0, F(0, 0.91, -0.01), {0.165, 0.10, 0.11});
  torso(3, F(0, 1.06, 0.0), {0.145, 0.12, 0.105});
  torso(6, F(0, 1.18, 0.0), {0.155, 0.11, 0.11});
  torso(9, F(0, 1.30, 0.0), {0.17, 0.12, 0.115});
  cone(9, F(0, 1.43, -0.02), F(0.15, 1.41, -0.02), 0.045, 0.04);
  cone(9, F(0, 1.43, -0.02), F(-0.15, 1.41, -0.02), 0.045, 0.04);
  cone(12, F(0, 1.40, -0.015), F(0, 1.53, 0.0), 0.055, 0.05);
  ell(15, F(0, 1.60, 0.015), {0.078, 0.11, 0.098});
  ell(15, F(0, 1.525, 0.045), {0.055, 0.045, 0.06});
  ell(15, F(0, 1.585, 0.115), {0.014, 0.025, 0.02});
  for (int s : {+1, -1}) {
    const int L = s > 0 ? 0 : 1;
    ell(0, F(s * 0.07, 0.87, -0.06), {0.085, 0.09, 0.075});
    ell(15, F(s * 0.078, 1.59, 0.005), {0.014, 0.03, 0.02});
    // Legs and feet.
    cone(1 + L, F(s * 0.085, 0.88, 0.0), F(s * 0.095, 0.48, 0.005), 0.083, 0.055);
    cone(4 + L, F(s * 0.095, 0.48, 0.005), F(s * 0.10, 0.085, -0.03), 0.052, 0.034);
    ell(4 + L, F(s * 0.097, 0.36, -0.03), {0.045, 0.10, 0.045});
    ell(7 + L, F(s * 0.10, 0.045, 0.03), {0.043, 0.045, 0.10});
    ell(7 + L, F(s * 0.10, 0.04, -0.045), {0.04, 0.04, 0.04});
    ell(10 + L, F(s * 0.11, 0.03, 0.13), {0.045, 0.03, 0.06});
    // Shoulders and arms; palms face down in the rest pose.
    cone(13 + L, F(s * 0.06, 1.40, -0.01), F(s * 0.18, 1.40, -0.015), 0.06, 0.055);
    cone(16 + L, F(s * 0.185, 1.40, -0.015), F(s * 0.455, 1.40, -0.02), 0.050, 0.038);
    cone(18 + L, F(s * 0.455, 1.40, -0.02), F(s * 0.705, 1.40, -0.015), 0.038, 0.026);
    ell(20 + L, F(s * 0.765, 1.395, -0.01), {0.055, 0.019, 0.043});
    cone(20 + L, F(s * 0.735, 1.39, 0.025), F(s * 0.79, 1.385, 0.065), 0.015, 0.012);
    ell(22 + L, F(s * 0.84, 1.393, -0.012), {0.055, 0.016, 0.038});
  }
  return P;
}

constexpr double kBlend = 0.025;       // smooth-union radius, metres
constexpr double kTorsoBlend = 0.09;   // wider between torso pieces: no waist ridges

double SmoothMin(double a, double b, double k = kBlend) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

double Field(const std::vector<Primitive>& prims, const Eigen::Vector3d& p) {
  double torso = 1e9, rest = 1e9;
  for (const Primitive& q : prims) {
    if (q.torso) {
      torso = SmoothMin(torso, q.Sdf(p), kTorsoBlend);
    } else {
      rest = SmoothMin(rest, q.Sdf(p));
    }
  }
  return SmoothMin(torso, rest);
}

Eigen::Vector3d FieldGradient(const std::vector<Primitive>& prims, const Eigen::Vector3d& p) {
  const double e = 1e-4;
  Eigen::Vector3d g;
  for (int a = 0; a < 3; ++a) {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    d[a] = e;
    g[a] = (Field(prims, p + d) - Field(prims, p - d)) / (2 * e);
  }
  return g;
}

struct Mesh {
  RowMatX3d v;
  RowMatX3i f;
};

// Surface nets: one vertex per grid cell that the surface crosses, one quad per crossed grid
// edge. Returns false when the result has an edge not shared by exactly two triangles.
bool SurfaceNets(const std::vector<Primitive>& prims, double step, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                 Mesh* out) {
  const int nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / step)) + 1;
  const int ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / step)) + 1;
  const int nz = static_cast<int>(std::ceil((hi.z() - lo.z()) / step)) + 1;
  const int n[3] = {nx, ny, nz};
  auto pid = [&](int i, int j, int k) { return (static_cast<size_t>(k) * ny + j) * nx + i; };
  auto pos = [&](int i, int j, int k) { return Eigen::Vector3d(lo.x() + i * step, lo.y() + j * step, lo.z() + k * step); };
  std::vector<double> f(static_cast<size_t>(nx) * ny * nz);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) f[pid(i, j, k)] = Field(prims, pos(i, j, k));

  auto cid = [&](int i, int j, int k) { return (static_cast<size_t>(k) * (ny - 1) + j) * (nx - 1) + i; };
  std::vector<int> cell_vertex(static_cast<size_t>(nx - 1) * (ny - 1) * (nz - 1), -1);
  std::vector<Eigen::Vector3d> verts;
  static const int kCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
  static const int kEdge[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3}, {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  for (int k = 0; k < nz - 1; ++k)
    for (int j = 0; j < ny - 1; ++j)
      for (int i = 0; i < nx - 1; ++i) {
        double c[8];
        bool any_in = false, any_out = false;
        for (int q = 0; q < 8; ++q) {
          c[q] = f[pid(i + kCorner[q][0], j + kCorner[q][1], k + kCorner[q][2])];
          (c[q] < 0 ? any_in : any_out) = true;
        }
        if (!(any_in && any_out)) continue;
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        int cnt = 0;
        for (const auto& e : kEdge) {
          const double a = c[e[0]], b = c[e[1]];
          if ((a < 0) == (b < 0)) continue;
          const double t = a / (a - b);
          const Eigen::Vector3d pa = pos(i + kCorner[e[0]][0], j + kCorner[e[0]][1], k + kCorner[e[0]][2]);
          const Eigen::Vector3d pb = pos(i + kCorner[e[1]][0], j + kCorner[e[1]][1], k + kCorner[e[1]][2]);
          sum += pa + t * (pb - pa);
          ++cnt;
        }
        cell_vertex[cid(i, j, k)] = static_cast<int>(verts.size());
        verts.push_back(sum / cnt);
      }

  std::vector<Eigen::Vector3i> tris;
  for (int a = 0; a < 3; ++a) {
    const int u = (a + 1) % 3, w = (a + 2) % 3;
    int idx[3];
    for (idx[2] = 0; idx[2] < nz; ++idx[2])
      for (idx[1] = 0; idx[1] < ny; ++idx[1])
        for (idx[0] = 0; idx[0] < nx; ++idx[0]) {
          if (idx[a] >= n[a] - 1 || idx[u] < 1 || idx[w] < 1 || idx[u] >= n[u] - 1 || idx[w] >= n[w] - 1) continue;
          int nb[3] = {idx[0], idx[1], idx[2]};
          nb[a] += 1;
          const double f0 = f[pid(idx[0], idx[1], idx[2])], f1 = f[pid(nb[0], nb[1], nb[2])];
          if ((f0 < 0) == (f1 < 0)) continue;
          static const int kOff[4][2] = {{-1, -1}, {0, -1}, {0, 0}, {-1, 0}};
          int q[4];
          for (int m = 0; m < 4; ++m) {
            int c[3] = {idx[0], idx[1], idx[2]};
            c[u] += kOff[m][0];
            c[w] += kOff[m][1];
            q[m] = cell_vertex[cid(c[0], c[1], c[2])];
          }
          if (!(f0 < 0)) std::swap(q[1], q[3]);  // inside at the far end: normal points -a
          const double d02 = (verts[q[0]] - verts[q[2]]).squaredNorm();
          const double d13 = (verts[q[1]] - verts[q[3]]).squaredNorm();
          if (d02 <= d13) {
            tris.emplace_back(q[0], q[1], q[2]);
            tris.emplace_back(q[0], q[2], q[3]);
          } else {
            tris.emplace_back(q[0], q[1], q[3]);
            tris.emplace_back(q[1], q[2], q[3]);
          }
        }
  }
  // Closed and manifold: every undirected edge in exactly two triangles.
  std::map<std::pair<int, int>, int> edges;
  for (const auto& t : tris)
    for (int e = 0; e < 3; ++e) {
      int p = t[e], r = t[(e + 1) % 3];
      if (p > r) std::swap(p, r);
      ++edges[{p, r}];
    }
  for (const auto& [e, c] : edges)
    if (c != 2) return false;
  out->v.resize(static_cast<Eigen::Index>(verts.size()), 3);
  for (size_t i = 0; i < verts.size(); ++i) out->v.row(static_cast<Eigen::Index>(i)) = verts[i].transpose();
  out->f.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t i = 0; i < tris.size(); ++i) out->f.row(static_cast<Eigen::Index>(i)) = tris[i].transpose();
  return true;
}

std::vector<std::vector<int>> VertexNeighbours(const Mesh& m) {
  std::vector<std::vector<int>> nb(static_cast<size_t>(m.v.rows()));
  for (Eigen::Index t = 0; t < m.f.rows(); ++t)
    for (int e = 0; e < 3; ++e) {
      const int a = m.f(t, e), b = m.f(t, (e + 1) % 3);
      nb[a].push_back(b);
      nb[b].push_back(a);
    }
  for (auto& v : nb) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
  return nb;
}

// Laplacian steps, each followed by a Newton step back onto the iso-surface.
void Relax(const std::vector<Primitive>& prims, const std::vector<std::vector<int>>& nb, int iterations, RowMatX3d* v) {
  for (int it = 0; it < iterations; ++it) {
    RowMatX3d next = *v;
    for (Eigen::Index i = 0; i < v->rows(); ++i) {
      Eigen::RowVector3d mean = Eigen::RowVector3d::Zero();
      for (int j : nb[i]) mean += v->row(j);
      mean /= static_cast<double>(nb[i].size());
      Eigen::Vector3d p = (0.5 * v->row(i) + 0.5 * mean).transpose();
      for (int newton = 0; newton < 2; ++newton) {
        const Eigen::Vector3d g = FieldGradient(prims, p);
        const double g2 = g.squaredNorm();
        if (g2 > 1e-12) p -= Field(prims, p) * g / g2;
      }
      next.row(i) = p.transpose();
    }
    *v = next;
  }
}

// Keeps the `keep` largest entries of each row and renormalises it to sum 1.
void TruncateRows(Eigen::MatrixXd* w, int keep) {
  for (Eigen::Index i = 0; i < w->rows(); ++i) {
    std::array<std::pair<double, int>, kNumJoints> e;
    for (int j = 0; j < kNumJoints; ++j) e[j] = {(*w)(i, j), j};
    std::partial_sort(e.begin(), e.begin() + keep, e.end(), [](auto a, auto b) { return a.first > b.first; });
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(kNumJoints);
    for (int k = 0; k < keep; ++k)
      if (e[k].first > 1e-4) row[e[k].second] = e[k].first;
    w->row(i) = row / row.sum();
  }
}

Eigen::MatrixXd SkinWeights(const std::vector<Primitive>& prims, const Mesh& m, const std::vector<std::vector<int>>& nb) {
  const double sigma = 0.01;
  const Eigen::Index n = m.v.rows();
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(n, kNumJoints);
  for (Eigen::Index i = 0; i < n; ++i) {
    std::array<double, kNumJoints> d;
    d.fill(1e9);
    for (const Primitive& q : prims) d[q.bone] = std::min(d[q.bone], q.Sdf(m.v.row(i).transpose()));
    const double dmin = *std::min_element(d.begin(), d.end());
    for (int j = 0; j < kNumJoints; ++j) w(i, j) = std::exp(-(d[j] - dmin) / sigma);
  }
  TruncateRows(&w, 4);
  for (int it = 0; it < 3; ++it) {
    Eigen::MatrixXd next = w;
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(kNumJoints);
      for (int j : nb[i]) mean += w.row(j);
      next.row(i) = 0.5 * w.row(i) + 0.5 * mean / static_cast<double>(nb[i].size());
    }
    w = next;
  }
  TruncateRows(&w, 4);
  return w;
}

// Per joint, weights over the nearest vertices with: sum 1; the weighted mean is the joint;
// for each bone k influencing them, sum_i w_i s_ik (v_i - j) = 0 and sum_i w_i s_ik = [k == j]
// (so the regressed joint moves exactly with the joint under any pose); and the same for
// every shape direction. Minimum-norm deviation from uniform weights.
Eigen::MatrixXd SolveRegressor(const RowMatX3d& v, const Eigen::MatrixXd& w, const Eigen::MatrixXd& shapedirs,
                               const JointMat& joints) {
  const Eigen::Index n = v.rows();
  const int nb = static_cast<int>(shapedirs.cols());
  Eigen::MatrixXd reg = Eigen::MatrixXd::Zero(kNumJoints, n);
  for (int j = 0; j < kNumJoints; ++j) {
    const Eigen::Vector3d jp = joints.row(j).transpose();
    std::vector<int> order(static_cast<size_t>(n));
    std::iota(order.begin(), order.end(), 0);
    const int K = static_cast<int>(std::min<Eigen::Index>(n, 800));
    std::partial_sort(order.begin(), order.begin() + K, order.end(), [&](int a, int b) {
      return (v.row(a).transpose() - jp).squaredNorm() < (v.row(b).transpose() - jp).squaredNorm();
    });
    order.resize(static_cast<size_t>(K));
    std::vector<int> bones;
    for (int k = 0; k < kNumJoints; ++k) {
      bool used = false;
      for (int i : order) used = used || w(i, k) > 0;
      if (used) bones.push_back(k);
    }
    const int rows = 1 + static_cast<int>(bones.size()) * (4 + 3 * nb);
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(rows, K);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(rows);
    A.row(0).setOnes();
    b[0] = 1;
    int r = 1;
    for (int k : bones) {
      for (int c = 0; c < K; ++c) {
        const int i = order[c];
        const double s = w(i, k);
        A(r, c) = s;
        for (int a = 0; a < 3; ++a) A(r + 1 + a, c) = s * (v(i, a) - jp[a]);
        for (int bb = 0; bb < nb; ++bb)
          for (int a = 0; a < 3; ++a) A(r + 4 + 3 * bb + a, c) = s * shapedirs(3 * i + a, bb);
      }
      b[r] = k == j ? 1.0 : 0.0;
      r += 4 + 3 * nb;
    }
    // For bone j itself the shape rows must equal the joint's own displacement, which is the
    // weighted mean displacement: move that to the left-hand side.
    {
      const int kj = static_cast<int>(std::find(bones.begin(), bones.end(), j) - bones.begin());
      if (kj == static_cast<int>(bones.size())) throw MakeError("default body: joint ", kSmplJointNames[j], " has no vertices weighted to it");
      const int base = 1 + kj * (4 + 3 * nb) + 4;
      for (int c = 0; c < K; ++c) {
        const int i = order[c];
        for (int bb = 0; bb < nb; ++bb)
          for (int a = 0; a < 3; ++a) A(base + 3 * bb + a, c) -= shapedirs(3 * i + a, bb);
      }
    }
    const Eigen::VectorXd u = Eigen::VectorXd::Constant(K, 1.0 / K);
    // Minimum-norm correction of the uniform weights: sol = u + pinv(A) (b - A u).
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(A);
    cod.setThreshold(1e-10);
    const Eigen::VectorXd sol = u + cod.solve(b - A * u);
    const double resid = (A * sol - b).cwiseAbs().maxCoeff();
    if (!(resid < 1e-6)) throw MakeError("default body: joint regressor for ", kSmplJointNames[j], " is infeasible (residual ", resid, ")");
    for (int c = 0; c < K; ++c) reg(j, order[c]) = sol[c];
  }
  return reg;
}

// Closest point on the segment from joint j to its first child (or j itself for leaves).
Eigen::Vector3d BoneAxisPoint(const JointMat& J, int bone, const Eigen::Vector3d& p) {
  int child = -1;
  for (int c = 0; c < kNumJoints; ++c)
    if (kSmplParents[c] == bone) {
      child = c;
      break;
    }
  if (bone == 0) child = 3;  // the pelvis bone runs up the spine
  const Eigen::Vector3d a = J.row(bone).transpose();
  if (child < 0) return a;
  const Eigen::Vector3d b = J.row(child).transpose();
  const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
  return a + t * (b - a);
}

Eigen::MatrixXd ShapeDirections(const RowMatX3d& v, const Eigen::MatrixXd& w, const JointMat& J) {
  const Eigen::Index n = v.rows();
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(3 * n, 10);
  auto W = [&](Eigen::Index i, std::initializer_list<int> js) {
    double s = 0;
    for (int j : js) s += w(i, j);
    return s;
  };
  const double y_pelvis = J(0, 1), y_neck = J(12, 1), y_hip = J(1, 1), y_ankle = J(7, 1);
  const double x_sh = J(16, 0), x_wr = J(20, 0);
  const Eigen::Vector3d head_c = F(0, 1.58, 0.01);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d p = v.row(i).transpose();
    const double sx = p.x() >= 0 ? 1.0 : -1.0;
    const double w_leg = W(i, {1, 2, 4, 5, 7, 8, 10, 11});
    const double w_arm = W(i, {16, 17, 18, 19, 20, 21, 22, 23});
    const double w_collar = W(i, {13, 14});
    const double w_torso = W(i, {0, 3, 6, 9});
    const double w_head = W(i, {15});
    const double w_ends = W(i, {15, 20, 21, 22, 23, 7, 8, 10, 11});
    Eigen::Vector3d d[10];
    for (auto& x : d) x.setZero();
    // 0 stature: uniform scale about the floor point below the pelvis, +4.5 % per unit.
    d[0] = 0.045 * (p - Eigen::Vector3d(0, -kPelvisHeight, 0));
    // 1 weight: every part 9 % thicker about its bone axis (less on head, hands and feet).
    Eigen::Vector3d axis = Eigen::Vector3d::Zero();
    for (int j = 0; j < kNumJoints; ++j)
      if (w(i, j) > 0) axis += w(i, j) * BoneAxisPoint(J, j, p);
    d[1] = 0.09 * (1.0 - 0.75 * w_ends) * (p - axis);
    // 2 shoulder width: arms and shoulders 2 cm further out each side.
    d[2].x() = 0.02 * sx * (w_arm + w_collar * std::clamp(std::abs(p.x()) / x_sh, 0.0, 1.0));
    // 3 hip width: legs 1.5 cm further out each side, the pelvis widening with them.
    d[3].x() = 0.015 * (sx * w_leg + (p.x() / 0.165) * w(i, 0));
    // 4 leg length: the leg stretches 4 cm between hip and ankle; feet move down with it.
    d[4].y() = -0.04 * w_leg * std::clamp((y_hip - p.y()) / (y_hip - y_ankle), 0.0, 1.0);
    // 5 arm length: the arm stretches 3 cm between shoulder and wrist.
    d[5].x() = 0.03 * sx * w_arm * std::clamp((std::abs(p.x()) - x_sh) / (x_wr - x_sh), 0.0, 1.0);
    // 6 torso length: 3.5 cm between pelvis and neck; head and arms move up with it.
    const double tau_pos = std::clamp((p.y() - y_pelvis) / (y_neck - y_pelvis), 0.0, 1.0);
    const double tau_arm = std::clamp((J(16, 1) - y_pelvis) / (y_neck - y_pelvis), 0.0, 1.0);
    d[6].y() = 0.035 * (w_torso * tau_pos + (w_arm + w_collar) * tau_arm + W(i, {12, 15}));
    // 7 chest depth: the chest 12 % deeper front to back.
    d[7].z() = 0.12 * p.z() * (W(i, {6, 9}) + 0.5 * w_collar);
    // 8 belly: up to 4.5 cm forward around the navel.
    const double g = std::exp(-std::pow((p.y() - F(0, 1.04, 0).y()) / 0.09, 2));
    d[8].z() = 0.045 * g * std::max(p.z(), 0.0) / 0.105 * W(i, {0, 3, 6});
    // 9 head size: the head 8 % larger about its centre.
    d[9] = 0.08 * w_head * (p - head_c);
    for (int k = 0; k < 10; ++k) S.block<3, 1>(3 * i, k) = d[k];
  }
  return S;
}

}  // namespace

const std::vector<std::string>& DefaultShapeNames() {
  static const std::vector<std::string> names = {
      "stature: +4.5% uniform scale about the floor (about +7.7 cm of height)",
      "weight: limbs and torso 9% thicker about their bone axes",
      "shoulder width: shoulders and arms +2 cm outwards on each side",
      "hip width: legs +1.5 cm outwards on each side, pelvis widening with them",
      "leg length: legs +4 cm between hip and ankle",
      "arm length: arms +3 cm between shoulder and wrist",
      "torso length: +3.5 cm between pelvis and neck",
      "chest depth: chest 12% deeper front to back",
      "belly: up to +4.5 cm forward around the navel",
      "head size: head 8% larger"};
  return names;
}

BodyModel BuildDefaultBody(const DefaultBodyOptions& options) {
  const std::vector<Primitive> prims = BodyPrimitives();
  Mesh mesh;
  bool ok = false;
  for (int attempt = 0; attempt < 8 && !ok; ++attempt) {
    // A grid shifted by a fraction of a step avoids the rare ambiguous (saddle) grid face.
    const double shift = options.grid_step_m * 0.37 * attempt;
    const Eigen::Vector3d lo = F(-1.0, -0.05, -0.25) - Eigen::Vector3d::Constant(shift);
    const Eigen::Vector3d hi = F(1.0, 1.78, 0.30);
    ok = SurfaceNets(prims, options.grid_step_m, lo, hi, &mesh);
  }
  if (!ok) throw Error("default body: could not extract a closed mesh; try another grid step");
  const auto nb = VertexNeighbours(mesh);
  Relax(prims, nb, options.smoothing_iterations, &mesh.v);

  BodyModel m;
  m.name = "glamr-default";
  m.v_template = mesh.v;
  m.faces = mesh.f;
  m.parents = kSmplParents;
  m.weights = SkinWeights(prims, mesh, nb);
  const JointMat J = SkeletonJoints();
  m.shapedirs = ShapeDirections(m.v_template, m.weights, J);
  m.posedirs.resize(0, 0);  // no pose blend shapes
  m.j_regressor = SolveRegressor(m.v_template, m.weights, Eigen::MatrixXd(m.shapedirs.rows(), 0), J);
  m.shape_names = DefaultShapeNames();
  return m;
}

// ---------------------------------------------------------------------------------------------
// The on-disk cache of the default body (docs: README, "The default body").

std::string DefaultBodyCacheKey(const DefaultBodyOptions& options) {
  char opts[96];
  std::snprintf(opts, sizeof opts, "grid_step_m=%.17g smoothing_iterations=%d", options.grid_step_m, options.smoothing_iterations);
  // The builder's sources (hashed at configure time), the compiler and Eigen decide the bits of
  // the result as much as the options do.
  return std::string("glamr default body cache 1; glamr ") + GLAMR_VERSION + "; source " + GLAMR_DEFAULT_BODY_SOURCE_SHA256 +
         "; compiler " + __VERSION__ + "; eigen " + std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
         std::to_string(EIGEN_MINOR_VERSION) + "; " + opts;
}

std::string DefaultBodyCachePath(const DefaultBodyOptions& options) {
  const std::string dir = UserCacheDir();
  if (dir.empty()) return "";
  return dir + "/default-body-" + Fnv1aHex(DefaultBodyCacheKey(options)) + ".npz";
}

namespace {

// The cached body, or false when the file is missing, was written for another key, or is not
// a consistent model (then it is rebuilt and rewritten).
bool ReadCachedBody(const std::string& path, const std::string& key, BodyModel* out) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return false;
  try {
    NpzReader r(path);
    if (r.Get("key").AsString() != key) return false;
    BodyModel m;
    m.name = "glamr-default";
    const Eigen::MatrixXd v = r.Get("v_template").ToMatrixXd();
    const NdArray f = r.Get("f");
    if (v.cols() != 3 || f.ndim() != 2 || f.shape[1] != 3 || f.dtype != DType::kInt32) return false;
    m.v_template = v;
    const std::vector<int32_t> fi = f.As<int32_t>();
    m.faces.resize(f.shape[0], 3);
    for (Eigen::Index i = 0; i < m.faces.rows(); ++i)
      for (int k = 0; k < 3; ++k) m.faces(i, k) = fi[static_cast<size_t>(3 * i + k)];
    m.shapedirs = r.Get("shapedirs").ToMatrixXd();
    m.weights = r.Get("weights").ToMatrixXd();
    m.j_regressor = r.Get("J_regressor").ToMatrixXd();
    m.shape_names = DefaultShapeNames();
    if (m.shapedirs.rows() != 3 * v.rows() || m.weights.rows() != v.rows() || m.j_regressor.cols() != v.rows() ||
        !CheckBodyModel(m).empty())  // posedirs stays empty: no pose blend shapes
      return false;
    *out = std::move(m);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

void WriteCachedBody(const std::string& path, const std::string& key, const BodyModel& m) {
  std::vector<int32_t> fi(static_cast<size_t>(3 * m.faces.rows()));
  for (Eigen::Index i = 0; i < m.faces.rows(); ++i)
    for (int k = 0; k < 3; ++k) fi[static_cast<size_t>(3 * i + k)] = m.faces(i, k);
  NpzMap a;
  a["key"] = NdArray::FromString(key);
  a["v_template"] = NdArray::FromMatrix<double>(m.v_template);
  a["f"] = NdArray::From<int32_t>({m.faces.rows(), 3}, fi);
  a["shapedirs"] = NdArray::FromMatrix<double>(m.shapedirs);
  a["weights"] = NdArray::FromMatrix<double>(m.weights);
  a["J_regressor"] = NdArray::FromMatrix<double>(m.j_regressor);
  // A temporary name unique to this process and call, then a rename: a reader sees the old
  // file, no file or the whole new one, and concurrent writers (processes or threads) of the
  // same body just replace each other's identical files.
  static std::atomic<int> serial{0};
  const std::string tmp = path + ".part-" + std::to_string(::getpid()) + "-" + std::to_string(serial++);
  std::error_code ec;
  try {
    std::filesystem::create_directories(std::filesystem::path(path).parent_path());
    NpzWriteOptions o;
    o.compress = false;  // read speed over size (about 5 MB)
    WriteNpz(tmp, a, o);
    std::filesystem::rename(tmp, path);
  } catch (const std::exception&) {
    std::filesystem::remove(tmp, ec);  // an unwritable cache only costs the next process the build
  }
}

}  // namespace

BodyModel LoadOrBuildDefaultBody(const DefaultBodyOptions& options) {
  const std::string path = DefaultBodyCachePath(options);
  if (path.empty()) return BuildDefaultBody(options);
  const std::string key = DefaultBodyCacheKey(options);
  BodyModel m;
  if (ReadCachedBody(path, key, &m)) return m;
  m = BuildDefaultBody(options);
  WriteCachedBody(path, key, m);
  return m;
}

const BodyModel& DefaultBodyModel() {
  static std::once_flag once;
  static BodyModel model;
  std::call_once(once, [] { model = LoadOrBuildDefaultBody(); });
  return model;
}

}  // namespace glamr

#include "src/body/body_io.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>

#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/npy.h"
#include "src/core/validate.h"

namespace glamr {
namespace {

NdArray Need(const NpzReader& r, const std::string& name) {
  if (!r.Has(name)) throw MakeError(r.path(), ": body model has no '", name, "' array (SMPL layout expected)");
  return r.Get(name);
}

void CheckShape(const std::string& path, const std::string& name, const NdArray& a, std::vector<int64_t> want) {
  bool ok = a.ndim() == static_cast<int>(want.size());
  for (size_t i = 0; ok && i < want.size(); ++i) ok = want[i] < 0 || a.shape[i] == want[i];
  if (!ok) {
    std::ostringstream os;
    os << "(";
    for (size_t i = 0; i < want.size(); ++i) os << (i ? ", " : "") << (want[i] < 0 ? std::string("*") : std::to_string(want[i]));
    os << ")";
    throw MakeError(path, ": field '", name, "' has shape ", a.ShapeString(), ", expected ", os.str());
  }
}

// (N, 3, K) array into a 3N x K matrix with row 3 i + c.
Eigen::MatrixXd Flatten3(const NdArray& a) {
  const std::vector<double> d = a.As<double>();
  const int64_t n = a.shape[0], k = a.shape[2];
  Eigen::MatrixXd m(3 * n, k);
  for (int64_t i = 0; i < n; ++i)
    for (int64_t c = 0; c < 3; ++c)
      for (int64_t b = 0; b < k; ++b) m(3 * i + c, b) = d[static_cast<size_t>((i * 3 + c) * k + b)];
  return m;
}

NdArray Unflatten3(const Eigen::MatrixXd& m) {
  const int64_t n = m.rows() / 3, k = m.cols();
  std::vector<double> d(static_cast<size_t>(3 * n * k));
  for (int64_t i = 0; i < n; ++i)
    for (int64_t c = 0; c < 3; ++c)
      for (int64_t b = 0; b < k; ++b) d[static_cast<size_t>((i * 3 + c) * k + b)] = m(3 * i + c, b);
  return NdArray::From<double>({n, 3, k}, d);
}

}  // namespace

BodyModel LoadBodyModelNpz(const std::string& path) {
  NpzReader r(path);
  BodyModel m;
  m.name = path;
  const NdArray vt = Need(r, "v_template");
  CheckShape(path, "v_template", vt, {-1, 3});
  const int64_t n = vt.shape[0];
  m.v_template = vt.ToMatrixXd();
  const NdArray sd = Need(r, "shapedirs");
  CheckShape(path, "shapedirs", sd, {n, 3, -1});
  m.shapedirs = Flatten3(sd);
  if (r.Has("posedirs")) {
    const NdArray pd = r.Get("posedirs");
    CheckShape(path, "posedirs", pd, {n, 3, kNumPoseBlend});
    m.posedirs = Flatten3(pd);
  } else {
    m.posedirs = Eigen::MatrixXd::Zero(3 * n, kNumPoseBlend);
  }
  const NdArray jr = Need(r, "J_regressor");
  CheckShape(path, "J_regressor", jr, {kNumJoints, n});
  m.j_regressor = jr.ToMatrixXd();
  const NdArray w = Need(r, "weights");
  CheckShape(path, "weights", w, {n, kNumJoints});
  m.weights = w.ToMatrixXd();
  const NdArray f = Need(r, "f");
  CheckShape(path, "f", f, {-1, 3});
  if (f.dtype == DType::kFloat32 || f.dtype == DType::kFloat64) {
    // Indices saved as floats are read only when whole: 12.5 was truncated to vertex 12.
    const std::vector<double> fd = f.As<double>();
    for (size_t i = 0; i < fd.size(); ++i)
      if (fd[i] != std::floor(fd[i]))
        throw MakeError(path, ": field 'f': face ", i / 3, " names vertex ", ShortNumber(fd[i]), ", not a whole number");
  }
  const std::vector<int64_t> fi = f.As<int64_t>();
  for (size_t i = 0; i < fi.size(); ++i)
    if (fi[i] < 0 || fi[i] >= n)
      throw MakeError(path, ": field 'f': face ", i / 3, " names vertex ", fi[i], ", outside [0, ", n, ")");
  m.faces.resize(f.shape[0], 3);
  for (int64_t t = 0; t < f.shape[0]; ++t)
    for (int c = 0; c < 3; ++c) m.faces(t, c) = static_cast<int>(fi[static_cast<size_t>(3 * t + c)]);
  if (r.Has("kintree_table")) {
    const NdArray kt = r.Get("kintree_table");
    CheckShape(path, "kintree_table", kt, {2, kNumJoints});
    // SMPL stores the root's parent as -1 or as 2^32 - 1; read as int64 either way.
    const std::vector<int64_t> k = kt.As<int64_t>();
    for (int j = 0; j < kNumJoints; ++j) {
      const int64_t p = k[static_cast<size_t>(j)];
      m.parents[j] = (p < 0 || p >= kNumJoints) ? -1 : static_cast<int>(p);
    }
  }
  const std::vector<std::string> problems = CheckBodyModel(m);
  if (!problems.empty()) throw MakeError(path, ": inconsistent body model: ", problems.front());
  return m;
}

void SaveBodyModelNpz(const BodyModel& m, const std::string& path) {
  NpzMap a;
  a["v_template"] = NdArray::FromMatrix<double>(m.v_template);
  a["shapedirs"] = Unflatten3(m.shapedirs);
  // The file always has (N, 3, 207) posedirs; a body without them writes zeros.
  a["posedirs"] = Unflatten3(m.posedirs.size() ? m.posedirs : Eigen::MatrixXd::Zero(3 * m.v_template.rows(), kNumPoseBlend));
  a["J_regressor"] = NdArray::FromMatrix<double>(m.j_regressor);
  a["weights"] = NdArray::FromMatrix<double>(m.weights);
  std::vector<int32_t> kt(2 * kNumJoints);
  for (int j = 0; j < kNumJoints; ++j) {
    kt[j] = m.parents[j];
    kt[kNumJoints + j] = j;
  }
  a["kintree_table"] = NdArray::From<int32_t>({2, kNumJoints}, kt);
  std::vector<int32_t> f(static_cast<size_t>(m.faces.size()));
  for (Eigen::Index t = 0; t < m.faces.rows(); ++t)
    for (int c = 0; c < 3; ++c) f[static_cast<size_t>(3 * t + c)] = m.faces(t, c);
  a["f"] = NdArray::From<int32_t>({m.faces.rows(), 3}, f);
  WriteNpz(path, a);
}

const BodyModel& BodyModelByName(const std::string& name_or_path) {
  if (name_or_path.empty() || name_or_path == "default") return DefaultBodyModel();
  static std::mutex mu;
  static std::map<std::string, std::unique_ptr<BodyModel>> cache;
  std::lock_guard<std::mutex> lock(mu);
  auto& slot = cache[name_or_path];
  if (!slot) slot = std::make_unique<BodyModel>(LoadBodyModelNpz(name_or_path));
  return *slot;
}

void WriteObj(const std::string& path, const RowMatX3d& v, const RowMatX3i& f) {
  std::string out;
  out.reserve(static_cast<size_t>(v.rows() * 40 + f.rows() * 24));
  char line[128];
  out += "# written by glamr\n";
  for (Eigen::Index i = 0; i < v.rows(); ++i) {
    std::snprintf(line, sizeof(line), "v %.6f %.6f %.6f\n", v(i, 0), v(i, 1), v(i, 2));
    out += line;
  }
  for (Eigen::Index t = 0; t < f.rows(); ++t) {
    std::snprintf(line, sizeof(line), "f %d %d %d\n", f(t, 0) + 1, f(t, 1) + 1, f(t, 2) + 1);
    out += line;
  }
  AtomicWriteFile(path, out);
}

}  // namespace glamr

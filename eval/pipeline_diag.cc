#include "eval/pipeline_diag.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/Geometry>

#include "src/core/error.h"
#include "src/core/npy.h"
#include "src/core/rotation.h"
#include "src/motion/ego_trajectory.h"

namespace glamr::eval {
namespace {

double MeanSpeed(const Eigen::MatrixXd& p, double fps) {
  if (p.rows() < 2) return 0.0;
  double s = 0;
  for (Eigen::Index t = 1; t < p.rows(); ++t) s += (p.row(t).head<2>() - p.row(t - 1).head<2>()).norm();
  return s * fps / (p.rows() - 1);
}

// Mean horizontal speed over the steps t-1 -> t with both frames unseen; NaN when there is none.
double MeanOccludedSpeed(const Eigen::MatrixXd& p, const std::vector<bool>& visible, double fps) {
  double s = 0;
  int n = 0;
  for (Eigen::Index t = 1; t < p.rows() && t < static_cast<Eigen::Index>(visible.size()); ++t)
    if (!visible[t - 1] && !visible[t]) s += (p.row(t).head<2>() - p.row(t - 1).head<2>()).norm(), ++n;
  return n ? s * fps / n : std::nan("");
}

// Mean |(h_t - h_0) - (g_t - g_0)| in degrees, headings unwrapped.
double HeadingError(const std::vector<double>& h, const std::vector<double>& g) {
  double e = 0;
  for (size_t t = 0; t < h.size(); ++t) e += std::abs((h[t] - h[0]) - (g[t] - g[0]));
  return h.empty() ? 0.0 : e / h.size() * 180.0 / M_PI;
}

// Per frame, the pelvis error (mm) with frame 0's xy and heading of the result moved onto the
// truth's.
std::vector<double> AlignedRootErrors(const Eigen::MatrixXd& p, const std::vector<double>& h, const Eigen::MatrixXd& gp,
                                      const std::vector<double>& g) {
  std::vector<double> e(static_cast<size_t>(p.rows()));
  if (p.rows() == 0) return e;
  const Eigen::Matrix2d R = Eigen::Rotation2Dd(g[0] - h[0]).toRotationMatrix();
  for (Eigen::Index t = 0; t < p.rows(); ++t) {
    Eigen::Vector3d q = p.row(t).transpose();
    q.head<2>() = R * (q.head<2>() - p.row(0).head<2>().transpose()) + gp.row(0).head<2>().transpose();
    e[static_cast<size_t>(t)] = 1000.0 * (q - gp.row(t).transpose()).norm();
  }
  return e;
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? std::nan("") : s / static_cast<double>(v.size());
}

}  // namespace

std::vector<double> UnwrappedHeadings(const Eigen::MatrixXd& root_orient) {
  std::vector<double> h(root_orient.rows());
  for (Eigen::Index t = 0; t < root_orient.rows(); ++t) {
    const double a = RootHeading(rot::AxisAngleToQuat<double>(root_orient.row(t).transpose()));
    h[t] = t == 0 ? a : h[t - 1] + rot::WrapAngle(a - h[t - 1]);
  }
  return h;
}

std::vector<TrajectoryDiagnostic> DiagnoseTrajectories(const SequenceTruth& truth, const std::string& result_npz,
                                                       const std::string& method) {
  const NpzMap m = ReadNpz(result_npz);
  auto get = [&](const char* key) {
    const auto it = m.find(key);
    if (it == m.end()) throw MakeError(result_npz, ": no '", key, "' array (not a glamr run result?)");
    const std::vector<Eigen::MatrixXd> v = it->second.ToMatricesXd();
    if (static_cast<int>(v.size()) != truth.num_people || v[0].rows() != truth.num_frames || v[0].cols() != 3)
      throw MakeError(result_npz, ": '", key, "' is ", it->second.ShapeString(), ", expected (", truth.num_people, ", ",
                      truth.num_frames, ", 3)");
    return v;
  };
  const std::vector<Eigen::MatrixXd> ir = get("init_root_world"), io = get("init_root_orient"), fr = get("root_world"),
                                     fo = get("root_orient");
  std::vector<TrajectoryDiagnostic> out;
  for (int i = 0; i < truth.num_people; ++i) {
    const Eigen::MatrixXd& gp = truth.people[i].root_world;
    const std::vector<double> g = UnwrappedHeadings(truth.people[i].root_orient), hi = UnwrappedHeadings(io[i]),
                              hf = UnwrappedHeadings(fo[i]);
    TrajectoryDiagnostic d;
    d.sequence = truth.name;
    d.method = method;
    d.person = i;
    d.init_heading_err_deg = HeadingError(hi, g);
    d.final_heading_err_deg = HeadingError(hf, g);
    d.true_speed_m_s = MeanSpeed(gp, truth.fps);
    d.init_speed_m_s = MeanSpeed(ir[i], truth.fps);
    d.final_speed_m_s = MeanSpeed(fr[i], truth.fps);
    if (i < static_cast<int>(truth.visible.size())) {
      d.true_occluded_speed_m_s = MeanOccludedSpeed(gp, truth.visible[i], truth.fps);
      d.init_occluded_speed_m_s = MeanOccludedSpeed(ir[i], truth.visible[i], truth.fps);
      d.final_occluded_speed_m_s = MeanOccludedSpeed(fr[i], truth.visible[i], truth.fps);
    }
    const std::vector<double> ei = AlignedRootErrors(ir[i], hi, gp, g), ef = AlignedRootErrors(fr[i], hf, gp, g);
    d.init_root_err_mm = ei.empty() ? 0.0 : Mean(ei);
    d.final_root_err_mm = ef.empty() ? 0.0 : Mean(ef);
    // Seen, gap and end frames (every frame seen without visibility).
    std::vector<bool> seen(ef.size(), true);
    if (i < static_cast<int>(truth.visible.size())) {
      if (truth.visible[i].size() != ef.size())
        throw MakeError(truth.name, ": person ", i, "'s visibility has ", truth.visible[i].size(), " frames, ", result_npz, " ",
                        ef.size());
      seen = truth.visible[i];
    }
    const auto first = std::find(seen.begin(), seen.end(), true);
    const long t_first = first - seen.begin(), t_last = seen.rend() - std::find(seen.rbegin(), seen.rend(), true) - 1;
    std::vector<double> on_seen, on_gap, on_end;
    for (size_t t = 0; t < ef.size(); ++t) {
      const long lt = static_cast<long>(t);
      (seen[t] ? on_seen : lt > t_first && lt < t_last ? on_gap : on_end).push_back(ef[t]);
    }
    d.final_root_err_seen_mm = Mean(on_seen);
    d.final_root_err_gap_mm = Mean(on_gap);
    d.final_root_err_end_mm = Mean(on_end);
    out.push_back(d);
  }
  return out;
}

MetricTable DiagnosticTable(const std::vector<TrajectoryDiagnostic>& rows) {
  MetricTable t;
  t.title = "Trajectory diagnostics (initial = Stage III after the heading initialisation, final = after Stage IV)";
  t.columns = {{"init_heading_err", "heading error, initial", "deg", 1, true},
               {"final_heading_err", "heading error, final", "deg", 1, true},
               {"true_speed", "true speed", "m/s", 2, false, false},
               {"init_speed", "speed, initial", "m/s", 2, false, false},
               {"final_speed", "speed, final", "m/s", 2, false, false},
               {"init_speed_ratio", "speed ratio, initial", "", 2, false, false},
               {"true_occluded_speed", "true speed, occluded steps", "m/s", 2, false, false},
               {"init_occluded_speed", "speed, initial, occluded steps", "m/s", 2, false, false},
               {"final_occluded_speed", "speed, final, occluded steps", "m/s", 2, false, false},
               {"init_root_err", "root error, initial", "mm", 0, true},
               {"final_root_err", "root error, final", "mm", 0, true},
               {"final_root_err_seen", "root error, final, seen frames", "mm", 0, true},
               {"final_root_err_gap", "root error, final, gaps between seen frames", "mm", 0, true},
               {"final_root_err_end", "root error, final, unseen ends", "mm", 0, true}};
  auto values = [](const std::vector<const TrajectoryDiagnostic*>& v) {
    // Column order as above; each a mean over the people that have it (the occluded speeds are
    // NaN for a person never unseen).
    constexpr int K = 14;
    std::vector<double> sum(K, 0.0), count(K, 0.0);
    for (const TrajectoryDiagnostic* d : v) {
      const double x[K] = {d->init_heading_err_deg, d->final_heading_err_deg, d->true_speed_m_s, d->init_speed_m_s,
                           d->final_speed_m_s, 0.0, d->true_occluded_speed_m_s, d->init_occluded_speed_m_s,
                           d->final_occluded_speed_m_s, d->init_root_err_mm, d->final_root_err_mm, d->final_root_err_seen_mm,
                           d->final_root_err_gap_mm, d->final_root_err_end_mm};
      for (int k = 0; k < K; ++k)
        if (std::isfinite(x[k])) sum[k] += x[k], count[k] += 1;
    }
    std::vector<double> x(K);
    for (int k = 0; k < K; ++k) x[k] = count[k] > 0 ? sum[k] / count[k] : std::nan("");
    x[5] = x[2] > 1e-9 ? x[3] / x[2] : std::nan("");
    return x;
  };
  // Rows in first-appearance order of (sequence, method), then one overall row per method.
  std::vector<std::pair<std::string, std::string>> order;
  std::map<std::pair<std::string, std::string>, std::vector<const TrajectoryDiagnostic*>> groups;
  for (const TrajectoryDiagnostic& d : rows) {
    auto& g = groups[{d.sequence, d.method}];
    if (g.empty()) order.emplace_back(d.sequence, d.method);
    g.push_back(&d);
  }
  std::vector<std::string> methods;
  std::map<std::string, std::vector<const TrajectoryDiagnostic*>> by_method;
  for (const auto& key : order) {
    t.rows.push_back({key.first, key.second, values(groups[key])});
    auto& m = by_method[key.second];
    if (m.empty()) methods.push_back(key.second);
    m.insert(m.end(), groups[key].begin(), groups[key].end());
  }
  for (const std::string& m : methods) t.rows.push_back({"overall", m, values(by_method[m])});
  return t;
}

}  // namespace glamr::eval

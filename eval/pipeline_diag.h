// Per-sequence diagnostics of GLAMR's world trajectories (docs/evaluation.md, "Diagnostics"):
// where a G-MPJPE regression comes from. For every person of a `glamr run` result, the heading
// and speed of the initial trajectory (Stage III after the heading initialisation, the
// `init_root_*` arrays of result.npz) and of the final one (after Stage IV), against the truth.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "eval/bench_eval.h"
#include "eval/report_table.h"

namespace glamr::eval {

struct TrajectoryDiagnostic {
  std::string sequence, method;
  int person = 0;
  // Mean over frames of |unwrapped heading change since frame 0, result minus truth|, degrees.
  double init_heading_err_deg = 0, final_heading_err_deg = 0;
  // Mean horizontal root speed, m/s.
  double true_speed_m_s = 0, init_speed_m_s = 0, final_speed_m_s = 0;
  // The same over the steps whose two frames are both invisible (the benchmark's visibility):
  // where Stage III reads infilled motion. NaN when the person is never unseen for two frames.
  double true_occluded_speed_m_s = NAN, init_occluded_speed_m_s = NAN, final_occluded_speed_m_s = NAN;
  // Root (pelvis) error after aligning frame 0's xy and heading with the truth (the G-MPJPE
  // alignment of one window spanning the sequence), mm; init and final.
  double init_root_err_mm = 0, final_root_err_mm = 0;
  // The final root error (the same alignment) over three sets of frames by the benchmark's
  // visibility: seen; unseen between two seen frames (a gap); unseen before the first or after
  // the last seen frame (an end). NaN for a set without frames; without visibility every frame
  // counts as seen. Seen frames placed no better than gaps mean that the cameras, not the
  // evidence, absorb the trajectory's error.
  double final_root_err_seen_mm = NAN, final_root_err_gap_mm = NAN, final_root_err_end_mm = NAN;
};

// Diagnostics of one result.npz against a sequence's truth; throws glamr::Error naming the file
// when the result lacks init_root_world / init_root_orient or has the wrong size.
std::vector<TrajectoryDiagnostic> DiagnoseTrajectories(const SequenceTruth& truth, const std::string& result_npz,
                                                       const std::string& method);

// The rows as a metric table (one row per sequence / method, people averaged; plus "overall").
MetricTable DiagnosticTable(const std::vector<TrajectoryDiagnostic>& rows);

// Unwrapped heading of every frame of T x 3 axis-angle root orientations (base included).
std::vector<double> UnwrappedHeadings(const Eigen::MatrixXd& root_orient);

}  // namespace glamr::eval

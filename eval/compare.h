// Regression checks between two evaluations of the same benchmark (`glamr bench --compare`):
// metric by metric deltas of the "overall" rows, and which of them got worse by more than a
// tolerance.
#pragma once

#include <string>
#include <vector>

#include "eval/report_table.h"

namespace glamr::eval {

struct CompareOptions {
  double rel_tolerance = 0.05;  // worse by more than 5 % of the old value ...
  double abs_tolerance = 1e-6;  // ... and by more than this (in the metric's unit)
  std::string sequence = "overall";  // which rows are compared
};

struct MetricDelta {
  std::string table, method, key, title, unit;
  double old_value = 0, new_value = 0;
  double delta = 0;       // new - old
  double rel_delta = 0;   // delta / |old| (NaN when old is 0)
  bool regression = false;  // worse beyond both tolerances (NaN where a value existed: also a regression)
};

// Every (method, column) present in both tables' compared rows. A value that was finite and
// became NaN counts as a regression; NaN -> value does not.
std::vector<MetricDelta> CompareTables(const MetricTable& old_table, const MetricTable& new_table, const CompareOptions& options = {});

// A markdown table of the deltas (regressions marked), and a one-line summary.
std::string DeltasToMarkdown(const std::vector<MetricDelta>& deltas, const CompareOptions& options);
MetricTable DeltasToTable(const std::vector<MetricDelta>& deltas);

}  // namespace glamr::eval

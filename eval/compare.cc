#include "eval/compare.h"

#include <cmath>
#include <cstdio>
#include <limits>

namespace glamr::eval {

std::vector<MetricDelta> CompareTables(const MetricTable& old_table, const MetricTable& new_table, const CompareOptions& o) {
  std::vector<MetricDelta> out;
  for (const MetricRow& nr : new_table.rows) {
    if (nr.sequence != o.sequence) continue;
    const MetricRow* orow = old_table.FindRow(nr.sequence, nr.method);
    if (!orow) continue;
    for (size_t c = 0; c < new_table.columns.size(); ++c) {
      const MetricColumn& col = new_table.columns[c];
      const int oc = old_table.ColumnIndex(col.key);
      if (oc < 0) continue;
      MetricDelta d;
      d.table = new_table.title;
      d.method = nr.method;
      d.key = col.key;
      d.title = col.title;
      d.unit = col.unit;
      d.old_value = orow->values[oc];
      d.new_value = nr.values[c];
      if (std::isnan(d.old_value)) continue;
      d.delta = d.new_value - d.old_value;
      d.rel_delta = d.old_value != 0 ? d.delta / std::abs(d.old_value) : std::numeric_limits<double>::quiet_NaN();
      if (!col.ranked) {
        d.regression = false;
      } else if (std::isnan(d.new_value)) {
        d.regression = true;
      } else {
        const double worse = col.lower_is_better ? d.delta : -d.delta;
        d.regression = worse > o.abs_tolerance && worse > o.rel_tolerance * std::abs(d.old_value);
      }
      out.push_back(d);
    }
  }
  return out;
}

MetricTable DeltasToTable(const std::vector<MetricDelta>& deltas) {
  MetricTable t;
  t.title = "Change against the previous run";
  t.columns = {{"old", "old", "", 2, true}, {"new", "new", "", 2, true}, {"delta", "delta", "", 2, true},
               {"rel_delta_pct", "delta", "%", 1, true}, {"regression", "regression (1 = yes)", "", 0, true}};
  for (const MetricDelta& d : deltas)
    t.rows.push_back({d.method, d.table + ": " + d.title + (d.unit.empty() ? "" : " (" + d.unit + ")"),
                      {d.old_value, d.new_value, d.delta, 100 * d.rel_delta, d.regression ? 1.0 : 0.0}});
  return t;
}

std::string DeltasToMarkdown(const std::vector<MetricDelta>& deltas, const CompareOptions& o) {
  std::string s = "| method | metric | old | new | delta | |\n|---|---|---:|---:|---:|---|\n";
  int regressions = 0;
  char buf[512];
  for (const MetricDelta& d : deltas) {
    regressions += d.regression;
    std::snprintf(buf, sizeof(buf), "| %s | %s%s | %.3f | %.3f | %+.3f (%+.1f%%) | %s |\n", d.method.c_str(), d.title.c_str(),
                  d.unit.empty() ? "" : (" (" + d.unit + ")").c_str(), d.old_value, d.new_value, d.delta, 100 * d.rel_delta,
                  d.regression ? "**worse**" : "");
    s += buf;
  }
  std::snprintf(buf, sizeof(buf), "\n%d of %zu metrics worse by more than %.1f %% (%s rows)\n", regressions, deltas.size(),
                100 * o.rel_tolerance, o.sequence.c_str());
  return s + buf;
}

}  // namespace glamr::eval

#include "src/core/mask.h"

namespace glamr {

std::vector<std::pair<int, int>> FalseRuns(const std::vector<bool>& v, int min_len) {
  std::vector<std::pair<int, int>> runs;
  const int T = static_cast<int>(v.size());
  for (int t = 0; t < T;) {
    if (v[t]) {
      ++t;
      continue;
    }
    int e = t;
    while (e < T && !v[e]) ++e;
    if (e - t >= min_len) runs.emplace_back(t, e);
    t = e;
  }
  return runs;
}

}  // namespace glamr

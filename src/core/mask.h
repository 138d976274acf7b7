// Per-frame boolean masks (visibility and the like).
#pragma once

#include <utility>
#include <vector>

namespace glamr {

// The runs of `false` in v of at least min_len entries, as [begin, end) in order.
std::vector<std::pair<int, int>> FalseRuns(const std::vector<bool>& v, int min_len = 1);

}  // namespace glamr

#include "src/core/mask.h"

#include <gtest/gtest.h>

namespace glamr {
namespace {

using Runs = std::vector<std::pair<int, int>>;

TEST(Mask, FalseRunsAtStartMiddleAndEnd) {
  const std::vector<bool> v = {false, false, true, true, false, true, false, false, false};
  EXPECT_EQ(FalseRuns(v), (Runs{{0, 2}, {4, 5}, {6, 9}}));
  EXPECT_EQ(FalseRuns(v, 2), (Runs{{0, 2}, {6, 9}}));
  EXPECT_EQ(FalseRuns(v, 4), Runs{});
  EXPECT_EQ(FalseRuns(std::vector<bool>(4, true)), Runs{});
  EXPECT_EQ(FalseRuns(std::vector<bool>(3, false)), (Runs{{0, 3}}));
  EXPECT_EQ(FalseRuns({}), Runs{});
}

}  // namespace
}  // namespace glamr

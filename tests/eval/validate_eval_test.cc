// Results with non-finite or absurd values are errors that name the file and field (not "-"
// in the table, nor a FitSimilarity error that names nothing).
#include <gtest/gtest.h>

#include <cmath>

#include "eval/bench_eval.h"
#include "src/core/npy.h"
#include "tests/test_util.h"

namespace glamr::eval {
namespace {

NpzMap Result(int T) {
  NpzMap m;
  m["root_world"] = NdArray::From<double>({1, T, 3}, std::vector<double>(3 * T, 0.5));
  m["root_orient"] = NdArray::From<double>({1, T, 3}, std::vector<double>(3 * T, 0.1));
  m["pose_body"] = NdArray::From<double>({1, T, 69}, std::vector<double>(69 * T, 0.0));
  m["betas_per_frame"] = NdArray::From<double>({1, T, 10}, std::vector<double>(10 * T, 0.0));
  return m;
}

TEST(ValidateResults, HugeOrNaNRootsNameTheFileAndField) {
  const std::string dir = test::TempDir("validate-result");
  const int T = 12;
  WriteNpz(dir + "/ok.npz", Result(T));
  EXPECT_EQ(LoadResultMotion(dir + "/ok.npz", 1, T).size(), 1u);
  for (double bad : {1e300, static_cast<double>(NAN)}) {
    NpzMap m = Result(T);
    std::vector<double> r(3 * T, 0.5);
    r[3 * 7 + 2] = bad;
    m["root_world"] = NdArray::From<double>({1, T, 3}, r);
    WriteNpz(dir + "/bad.npz", m);
    const std::string e = test::ErrorOf([&] { LoadResultMotion(dir + "/bad.npz", 1, T); });
    EXPECT_NE(e.find(dir + "/bad.npz: field 'root_world': element (0, 7, 2) is"), std::string::npos) << e;
  }
  NpzMap m = Result(T);
  std::vector<double> p(69 * T, 0.0);
  p[69 * 3] = INFINITY;
  m["pose_body"] = NdArray::From<double>({1, T, 69}, p);
  WriteNpz(dir + "/pose.npz", m);
  EXPECT_NE(test::ErrorOf([&] { LoadResultMotion(dir + "/pose.npz", 1, T); }).find("field 'pose_body': element (0, 3, 0) is inf"),
            std::string::npos);
}

TEST(ValidateResults, AResultAtAnotherFrameRateIsNamed) {
  const std::string dir = test::TempDir("validate-result-fps");
  const int T = 12;
  NpzMap m = Result(T);
  m["fps"] = NdArray::From<double>({}, {25.0});
  WriteNpz(dir + "/r.npz", m);
  EXPECT_EQ(LoadResultMotion(dir + "/r.npz", 1, T, 25.0).size(), 1u);
  EXPECT_EQ(LoadResultMotion(dir + "/r.npz", 1, T).size(), 1u);  // no rate given: not checked
  const std::string e = test::ErrorOf([&] { LoadResultMotion(dir + "/r.npz", 1, T, 30.0); });
  EXPECT_NE(e.find(dir + "/r.npz: field 'fps' is 25, the sequence's is 30"), std::string::npos) << e;
}

}  // namespace
}  // namespace glamr::eval

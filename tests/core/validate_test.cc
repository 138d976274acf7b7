// The validation layer (src/core/validate.h) and the checks of the core readers built on it:
// npy headers that claim absurd shapes, folders given as files, YAML .nan/.inf, CRC-32.
#include "src/core/validate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "src/core/checksum.h"
#include "src/core/config.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/npy.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

TEST(Validate, ShortNumbersInMessages) {
  EXPECT_EQ(ShortNumber(1e300), "1e+300");
  EXPECT_EQ(ShortNumber(0.5), "0.5");
  EXPECT_EQ(ShortNumber(INFINITY), "inf");
  const std::string e = test::ErrorOf([] { RequireInRange(-1, 0, std::numeric_limits<double>::max(), "f.yaml:3: field 'x'"); });
  EXPECT_NE(e.find("f.yaml:3: field 'x' = -1 is outside [0, 1.79769e+308]"), std::string::npos) << e;
  EXPECT_LT(e.size(), 80u) << e;  // no 300-digit doubles
  EXPECT_NE(test::ErrorOf([] { RequireFinite(NAN, "w"); }).find("w: nan is not a finite number"), std::string::npos);
  EXPECT_EQ(test::ErrorOf([] { RequireInRange(0.5, 0, 1, "w"); }), "");
  EXPECT_NE(test::ErrorOf([] { RequirePositive(0, "rate"); }).find("rate must be positive, got 0"), std::string::npos);
}

TEST(Validate, WholeNumbersAndCounts) {
  EXPECT_EQ(RequireWholeNumber(12, 0, 100, "n"), 12);
  EXPECT_NE(test::ErrorOf([] { RequireWholeNumber(999999999999.0, 0, 2147483647, "t.bvh:14: the frame count"); })
                .find("t.bvh:14: the frame count = 1e+12 is outside [0, 2147483647]"),
            std::string::npos);
  EXPECT_NE(test::ErrorOf([] { RequireWholeNumber(2.5, 0, 10, "n"); }).find("not a whole number"), std::string::npos);
  EXPECT_NE(test::ErrorOf([] { RequireWholeNumber(INFINITY, 0, 10, "n"); }).find("not a finite number"), std::string::npos);
}

TEST(Validate, FirstBadElementNamesRowAndColumn) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(3, 2);
  EXPECT_EQ(test::ErrorOf([&] { RequireAllFinite(m, "m"); }), "");
  m(2, 1) = NAN;
  EXPECT_NE(test::ErrorOf([&] { RequireAllFinite(m, "clip.npz: field 'trans'"); }).find("clip.npz: field 'trans': element (2, 1) is nan"),
            std::string::npos);
  m(2, 1) = 1e300;
  EXPECT_NE(test::ErrorOf([&] { RequireAllFinite(m, "m", 1e7); }).find("element (2, 1) is 1e+300, beyond the plausible magnitude 1e+07"),
            std::string::npos);
  const NdArray a = NdArray::From<double>({2, 2, 2}, {0, 0, 0, 0, 0, 0, INFINITY, 0});
  EXPECT_NE(test::ErrorOf([&] { RequireFiniteArray(a, "x.npz: field 'a'"); }).find("x.npz: field 'a': element (1, 1, 0) is inf"),
            std::string::npos);
  EXPECT_EQ(test::ErrorOf([] { RequireFiniteArray(NdArray::From<int32_t>({2}, {1, 2}), "ints"); }), "");
}

TEST(Validate, AllocationsBeyondMemoryAreErrors) {
  EXPECT_GT(AvailableMemoryBytes(), uint64_t(1) << 28);
  EXPECT_EQ(test::ErrorOf([] { RequireAllocatable(1000, 8, "small"); }), "");
  const std::string e = test::ErrorOf([] { RequireAllocatable(2e18, 8, "t.bvh: frames"); });
  EXPECT_NE(e.find("t.bvh: frames: 2e+18 items of 8 bytes"), std::string::npos) << e;
  EXPECT_NE(e.find("exceed the memory available"), std::string::npos) << e;
}

TEST(Validate, NpyHeaderWithAbsurdShapeIsTruncatedNotBadAlloc) {
  // A valid header that claims 2^62 float64 elements and carries 8 bytes.
  std::vector<uint8_t> bytes = SerializeNpy(NdArray::From<double>({1}, {1.0}));
  std::string header(reinterpret_cast<const char*>(bytes.data() + 10), bytes.size() - 18);
  const size_t p = header.find("(1,)");
  ASSERT_NE(p, std::string::npos) << header;
  header.replace(p, 4, "(4611686018427387904, 4)");
  header.resize(bytes.size() - 18, ' ');
  header.back() = '\n';
  std::memcpy(bytes.data() + 10, header.data(), header.size());
  const std::string e = test::ErrorOf([&] { ParseNpy(bytes, "big.npy"); });
  EXPECT_NE(e.find("big.npy: truncated .npy data"), std::string::npos) << e;
}

TEST(Validate, FolderGivenAsAFile) {
  const std::string dir = test::TempDir("validate-dir");
  EXPECT_NE(test::ErrorOf([&] { ReadFileBytes(dir); }).find(dir + ": is a folder, expected a file"), std::string::npos);
  EXPECT_NE(test::ErrorOf([&] { LoadYamlFile(dir); }).find("is a folder"), std::string::npos);
}

TEST(Validate, YamlNonFiniteNumbersNameLineAndField) {
  const YAML::Node y = LoadYamlString("a: 1.5\nb: .nan\nc: .inf\nd: [1, .nan]\n", "s.yaml");
  EXPECT_EQ(YamlGet<double>(y, "a", 0.0, "s.yaml", ""), 1.5);
  EXPECT_NE(test::ErrorOf([&] { YamlGet<double>(y, "b", 0.0, "s.yaml", ""); }).find("s.yaml:2: field 'b': '.nan' is not a finite number"),
            std::string::npos);
  EXPECT_NE(test::ErrorOf([&] { YamlGet<double>(y, "c", 0.0, "s.yaml", "camera"); }).find("s.yaml:3: field 'camera.c'"), std::string::npos);
  EXPECT_NE(test::ErrorOf([&] { YamlGet<std::vector<double>>(y, "d", {}, "s.yaml", ""); }).find("element 1 is not a finite number"),
            std::string::npos);
}

TEST(Checksum, Crc32OfTheStandardCheckString) {
  const std::string s = "123456789";
  EXPECT_EQ(Crc32Hex(Crc32(s.data(), s.size())), "cbf43926");
  // Continuing in pieces gives the same.
  EXPECT_EQ(Crc32(s.data() + 4, 5, Crc32(s.data(), 4)), Crc32(s.data(), s.size()));
}

}  // namespace
}  // namespace glamr

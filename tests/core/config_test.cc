#include "src/core/config.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "src/core/fs.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

using test::ErrorOf;

TEST(Config, SyntaxErrorNamesFileAndLine) {
  const std::string msg = ErrorOf([] { LoadYamlString("a: 1\nb: [1, 2\nc: 3\n", "spec.yaml"); });
  EXPECT_NE(msg.find("spec.yaml:"), std::string::npos) << msg;
}

TEST(Config, UnknownFieldIsNamedWithLine) {
  const YAML::Node n = LoadYamlString("camera:\n  fov: 60\n  colour: red\n", "s.yaml");
  const std::string msg = ErrorOf([&] { CheckYamlKeys(n["camera"], {"fov", "size"}, "s.yaml", "camera"); });
  EXPECT_NE(msg.find("s.yaml:3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("camera.colour"), std::string::npos) << msg;
  EXPECT_NE(msg.find("fov, size"), std::string::npos) << msg;
}

TEST(Config, IllTypedFieldIsNamed) {
  const YAML::Node n = LoadYamlString("frames: many\nfps: 30\n", "s.yaml");
  EXPECT_EQ(YamlGet<int>(n, "fps", 0, "s.yaml", ""), 30);
  EXPECT_EQ(YamlGet<int>(n, "absent", 7, "s.yaml", ""), 7);
  const std::string msg = ErrorOf([&] { YamlGet<int>(n, "frames", 0, "s.yaml", ""); });
  EXPECT_NE(msg.find("s.yaml:1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'frames'"), std::string::npos) << msg;
}

TEST(Fs, AtomicWriteLeavesNoTemporaryAndReplaces) {
  const std::string dir = test::TempDir("fs");
  AtomicWriteFile(dir + "/sub/a.txt", std::string("one"));
  AtomicWriteFile(dir + "/sub/a.txt", std::string("two"));
  EXPECT_EQ(ReadFileText(dir + "/sub/a.txt"), "two");
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir + "/sub")) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  // A failing writer leaves neither the target nor a temporary behind.
  EXPECT_THROW(AtomicWriteWith(dir + "/sub/b.txt", [](const std::string& tmp) {
                 AtomicWriteFile(tmp + ".x", std::string("partial"));
                 throw Error("writer failed");
               }),
               Error);
  EXPECT_FALSE(std::filesystem::exists(dir + "/sub/b.txt"));
}

TEST(Fs, GzippedAndPlainReadTheSame) {
  const std::string py = test::PythonWithNumpy();
  if (py.empty()) GTEST_SKIP() << "python3 not available to write a gzip file";
  const std::string dir = test::TempDir("gz");
  AtomicWriteFile(dir + "/a.txt", std::string("HIERARCHY\nROOT Hips\n"));
  ASSERT_EQ(test::RunCommand("gzip -k " + dir + "/a.txt", nullptr), 0);
  EXPECT_EQ(ReadMaybeGzipped(dir + "/a.txt.gz"), ReadMaybeGzipped(dir + "/a.txt"));
  // A truncated gzip file is an error, not a silent partial read.
  std::vector<uint8_t> gz = ReadFileBytes(dir + "/a.txt.gz");
  gz.resize(gz.size() - 12);
  AtomicWriteFile(dir + "/cut.gz", gz.data(), gz.size());
  EXPECT_THROW(ReadMaybeGzipped(dir + "/cut.gz"), Error);
}

}  // namespace
}  // namespace glamr

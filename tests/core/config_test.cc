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

// yaml-cpp keeps the first of two equal keys and drops the second silently ("frames: 40" then
// "frames: 50" made 40 frames); a duplicate is an error naming the line, the field and the first.
TEST(Config, DuplicateKeysAreNamedWithBothLines) {
  std::string msg = ErrorOf([] { LoadYamlString("frames: 40\nfps: 30\nframes: 50\n", "s.yaml"); });
  EXPECT_NE(msg.find("s.yaml:3: field 'frames' appears twice in one mapping (first on line 1)"), std::string::npos) << msg;
  msg = ErrorOf([] { LoadYamlString("camera:\n  width: 4\n  height: 4\n  width: 8\n", "s.yaml"); });
  EXPECT_NE(msg.find("s.yaml:4: field 'camera.width' appears twice"), std::string::npos) << msg;
  msg = ErrorOf([] { LoadYamlString("people:\n  - a: 1\n  - a: 1\n    b: [1, {c: 2, c: 3}]\n", "s.yaml"); });
  EXPECT_NE(msg.find("s.yaml:4: field 'people[1].b[1].c' appears twice"), std::string::npos) << msg;
  // Equal keys in different mappings, aliases and a "billion laughs" file are fine (and cheap:
  // the check reads parser events, it does not expand aliases).
  std::string text = "x: &x {k: 1, m: 2}\ny: *x\nc: {k: 3}\na: &a [s, s, s, s, s, s, s, s, s]\n";
  for (char c = 'b'; c <= 'i'; ++c) {
    const std::string p(1, static_cast<char>(c - 1));
    text += std::string(1, c) + "0: &" + std::string(1, c) + " [*" + p + ", *" + p + ", *" + p + ", *" + p + ", *" + p + ", *" + p +
            ", *" + p + ", *" + p + ", *" + p + "]\n";
  }
  const YAML::Node n = LoadYamlString(text, "s.yaml");
  EXPECT_EQ(n["c"]["k"].as<int>(), 3);
  // Only the first document is checked, as only it is read: on ",T" yaml-cpp's parser reports a
  // new document on every call, and a loop over all of them never ended (spec fuzz target).
  EXPECT_TRUE(LoadYamlString(",T", "s.yaml").IsNull());  // what YAML::Load makes of it
  EXPECT_EQ(LoadYamlString("a: 1\n---\na: 2\n", "s.yaml")["a"].as<int>(), 1);
}

// A spec of 4 MB (a list of two million numbers) took 47 s and 1 GB of memory to reject.
TEST(Config, HugeYamlIsRefusedBeforeParsing) {
  std::string text = "start: [";
  while (text.size() < (size_t(1) << 21)) text += "0,";
  text += "0]\n";
  const std::string msg = ErrorOf([&] { LoadYamlString(text, "s.yaml"); });
  EXPECT_NE(msg.find("s.yaml: 2.1 MB of YAML; a spec or configuration file is at most 1 MiB"), std::string::npos) << msg;
  EXPECT_EQ(ErrorOf([&] { LoadYamlString("start: [" + std::string(100000, '1') + "]\n", "s.yaml"); }), "");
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

TEST(Fs, AnEmptyPathIsNamedAndNothingIsWritten) {
  const std::string dir = test::TempDir("fs-empty");
  const std::filesystem::path cwd = std::filesystem::current_path();
  std::filesystem::current_path(dir);
  const std::string msg = ErrorOf([] { AtomicWriteFile("", std::string("x")); });
  std::filesystem::current_path(cwd);
  EXPECT_EQ(msg, "an empty path (an option or argument given as \"\"): nothing can be written there");
  EXPECT_TRUE(std::filesystem::is_empty(dir));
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

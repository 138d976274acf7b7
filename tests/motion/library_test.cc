#include "src/motion/library.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "src/core/error.h"
#include "src/motion/procedural.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

TEST(Library, SplitIsDeterministicSeededAndBalanced) {
  LibrarySplitOptions o;
  o.seed = 7;
  std::map<std::string, int> count;
  int changed = 0;
  for (int i = 0; i < 2000; ++i) {
    const std::string src = "mocap/file_" + std::to_string(i) + ".bvh";
    const std::string s = SplitForSource(src, o);
    EXPECT_EQ(s, SplitForSource(src, o));
    ++count[s];
    LibrarySplitOptions o2 = o;
    o2.seed = 8;
    changed += SplitForSource(src, o2) != s;
  }
  EXPECT_NEAR(count["train"], 1600, 80);
  EXPECT_NEAR(count["val"], 200, 50);
  EXPECT_NEAR(count["test"], 200, 50);
  EXPECT_GT(changed, 300);  // another seed gives another split
  o.val_fraction = 0.7;
  o.test_fraction = 0.6;
  EXPECT_THROW(SplitForSource("a", o), Error);
}

TEST(Library, ClipFileNamesStayInside) {
  EXPECT_EQ(LibraryClipFile("cmu/bvh/07/07_01"), "cmu/bvh/07/07_01.npz");
  EXPECT_EQ(LibraryClipFile("/abs/../x y"), "abs/__/x_y.npz");
}

TEST(Library, WriteReadRoundTrip) {
  const std::string dir = test::TempDir("motionlib");
  std::vector<LibraryEntry> entries;
  LibrarySplitOptions o;
  o.seed = 3;
  for (int s = 0; s < 4; ++s) {
    ProceduralMotionOptions po;
    po.seed = s;
    po.duration_s = 1.0;
    po.name = "proc/clip" + std::to_string(s);
    MotionClip c = ProceduralMotion(po);
    c.source = "proc/file" + std::to_string(s / 2);  // two clips per source file
    entries.push_back(WriteLibraryClip(dir, c, o));
  }
  WriteLibraryIndex(dir, entries, o.seed);
  EXPECT_EQ(entries[0].split, entries[1].split);
  EXPECT_EQ(entries[2].split, entries[3].split);
  const std::vector<LibraryEntry> back = ReadLibraryIndex(dir);
  ASSERT_EQ(back.size(), 4u);
  for (size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].file, entries[i].file);
    EXPECT_EQ(back[i].split, entries[i].split);
    EXPECT_EQ(back[i].frames, 30);
    EXPECT_EQ(back[i].licence, "CC0");
  }
  const std::vector<MotionClip> all = LoadLibrarySplit(dir, "all");
  ASSERT_EQ(all.size(), 4u);
  EXPECT_EQ(all[2].name, "proc/clip2");
  size_t n = 0;
  for (const char* s : {"train", "val", "test"}) n += LoadLibrarySplit(dir, s).size();
  EXPECT_EQ(n, 4u);
  EXPECT_THROW(LoadLibrarySplit(dir, "bogus"), Error);
  // A '+'-joined selector is the union of its splits, in index order.
  const size_t n_train = LoadLibrarySplit(dir, "train").size(), n_val = LoadLibrarySplit(dir, "val").size();
  const std::vector<MotionClip> tv = LoadLibrarySplit(dir, "train+val"), vt = LoadLibrarySplit(dir, "val+train");
  EXPECT_EQ(tv.size(), n_train + n_val);
  ASSERT_EQ(vt.size(), tv.size());
  for (size_t i = 0; i < tv.size(); ++i) EXPECT_EQ(vt[i].name, tv[i].name);
  EXPECT_EQ(LoadLibrarySplit(dir, "train+val+test").size(), 4u);
  for (const char* bad : {"train+", "+val", "train+train", "train+bogus", "", "all+train"}) {
    try {
      LoadLibrarySplit(dir, bad);
      ADD_FAILURE() << "split '" << bad << "' was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(dir), std::string::npos) << e.what();
    }
  }
}

TEST(Library, SourceKeysNameTheCaptureFiles) {
  EXPECT_EQ(LibrarySourceKeys("mocap/cmu/bvh/06/06_02.bvh.gz"), std::vector<std::string>{"cmu/bvh/06/06_02"});
  EXPECT_EQ(LibrarySourceKeys("cmu/bvh/06/06_02.bvh"), std::vector<std::string>{"cmu/bvh/06/06_02"});
  EXPECT_EQ(LibrarySourceKeys("mocap/cmu/asf-amc/49/49_01.amc"), std::vector<std::string>{"cmu/asf-amc/49/49_01"});
  EXPECT_EQ(LibrarySourceKeys("cmu/bvh/06/06_03.bvh + cmu/asf-amc/49/49_01.amc + cmu/bvh/06/06_03.bvh (test split)"),
            (std::vector<std::string>{"cmu/bvh/06/06_03", "cmu/asf-amc/49/49_01"}));
  EXPECT_EQ(LibrarySourceKeys("amass/ACCAD/s1/walk_poses.npz"), std::vector<std::string>{"amass/ACCAD/s1/walk_poses"});
  EXPECT_TRUE(LibrarySourceKeys("").empty());
  // Folders that merely share a file name stay apart.
  EXPECT_NE(LibrarySourceKeys("mocap/cmu/daz/indian/04.bvh"), LibrarySourceKeys("mocap/cmu/daz/martial/04.bvh"));
}

TEST(Library, SplitSelectorsOverlap) {
  EXPECT_TRUE(LibrarySplitsOverlap("train+val", "val"));
  EXPECT_TRUE(LibrarySplitsOverlap("all", "test"));
  EXPECT_TRUE(LibrarySplitsOverlap("test", "val+test"));
  EXPECT_FALSE(LibrarySplitsOverlap("train+val", "test"));
  EXPECT_FALSE(LibrarySplitsOverlap("train", "val"));
  EXPECT_EQ(LibrarySplitSet("all").size(), 3u);
  EXPECT_THROW(LibrarySplitSet("train,val"), Error);
}

TEST(Library, MalformedIndexNamesFileAndField) {
  const std::string dir = test::TempDir("motionlib-bad");
  EXPECT_THROW(ReadLibraryIndex(dir), Error);
  std::ofstream(dir + "/index.json") << R"({"clips": [{"file": "a.npz", "name": "a", "source": "s", "licence": "CC0",
    "skeleton": "smpl", "split": "train", "frames": "many", "fps": 30}]})";
  try {
    ReadLibraryIndex(dir);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("index.json: clips[0]: field 'frames'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace glamr

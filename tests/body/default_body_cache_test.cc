// The default body's on-disk cache: keyed, exact, robust to bad files, safe for concurrent
// processes, and off when asked.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "src/body/default_body.h"
#include "src/core/cache_dir.h"
#include "src/core/npy.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

namespace fs = std::filesystem;

// A coarse grid: the same code path at a fraction of the default build's cost.
DefaultBodyOptions Coarse() {
  DefaultBodyOptions o;
  o.grid_step_m = 0.04;
  o.smoothing_iterations = 1;
  return o;
}

void ExpectSameBody(const BodyModel& a, const BodyModel& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_TRUE(a.v_template == b.v_template);
  EXPECT_TRUE(a.faces == b.faces);
  EXPECT_TRUE(a.shapedirs == b.shapedirs);
  EXPECT_TRUE(a.posedirs == b.posedirs);
  EXPECT_TRUE(a.weights == b.weights);
  EXPECT_TRUE(a.j_regressor == b.j_regressor);
  EXPECT_EQ(a.parents, b.parents);
  EXPECT_EQ(a.shape_names, b.shape_names);
}

// Sets an environment variable for the scope of a test.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) had_ = true, old_ = old;
    if (value) setenv(name, value, 1);
    else unsetenv(name);
  }
  ~ScopedEnv() {
    if (had_) setenv(name_.c_str(), old_.c_str(), 1);
    else unsetenv(name_.c_str());
  }

 private:
  std::string name_, old_;
  bool had_ = false;
};

TEST(CacheDir, PrecedenceAndOptOut) {
  ScopedEnv off("GLAMR_CACHE", nullptr);
  ScopedEnv dir("GLAMR_CACHE_DIR", nullptr);
  ScopedEnv xdg("XDG_CACHE_HOME", "/x/cache");
  ScopedEnv home("HOME", "/home/someone");
  EXPECT_EQ(UserCacheDir(), "/x/cache/glamr");
  {
    ScopedEnv rel("XDG_CACHE_HOME", "relative");  // the XDG spec ignores relative paths
    EXPECT_EQ(UserCacheDir(), "/home/someone/.cache/glamr");
  }
  {
    ScopedEnv none("XDG_CACHE_HOME", nullptr);
    EXPECT_EQ(UserCacheDir(), "/home/someone/.cache/glamr");
  }
  {
    ScopedEnv own("GLAMR_CACHE_DIR", "/tmp/mine");
    EXPECT_EQ(UserCacheDir(), "/tmp/mine");
    ScopedEnv no("GLAMR_CACHE", "0");
    EXPECT_EQ(UserCacheDir(), "");
  }
  EXPECT_EQ(Fnv1aHex(""), "cbf29ce484222325");  // the FNV-1a 64 offset basis
  EXPECT_NE(Fnv1aHex("a"), Fnv1aHex("b"));
}

TEST(DefaultBodyCache, KeyNamesEverythingThatDecidesTheBody) {
  DefaultBodyOptions a = Coarse(), b = Coarse();
  b.smoothing_iterations = 2;
  EXPECT_NE(DefaultBodyCacheKey(a), DefaultBodyCacheKey(b));
  b = Coarse();
  b.grid_step_m = 0.0400001;
  EXPECT_NE(DefaultBodyCacheKey(a), DefaultBodyCacheKey(b));
  EXPECT_NE(DefaultBodyCacheKey(a).find(std::string("glamr ") + GLAMR_VERSION), std::string::npos);
  ScopedEnv dir("GLAMR_CACHE_DIR", "/tmp/somewhere");
  ScopedEnv on("GLAMR_CACHE", nullptr);
  EXPECT_NE(DefaultBodyCachePath(a), DefaultBodyCachePath(b));
  EXPECT_EQ(fs::path(DefaultBodyCachePath(a)).parent_path(), "/tmp/somewhere");
}

TEST(DefaultBodyCache, WritesOnceThenReadsTheSameBody) {
  const std::string dir = test::TempDir("body_cache");
  ScopedEnv d("GLAMR_CACHE_DIR", dir.c_str());
  ScopedEnv on("GLAMR_CACHE", nullptr);
  const std::string path = DefaultBodyCachePath(Coarse());
  ASSERT_FALSE(fs::exists(path));
  const BodyModel built = BuildDefaultBody(Coarse());
  ExpectSameBody(LoadOrBuildDefaultBody(Coarse()), built);  // builds and writes
  ASSERT_TRUE(fs::exists(path));
  const auto written = fs::last_write_time(path);
  ExpectSameBody(LoadOrBuildDefaultBody(Coarse()), built);  // reads
  EXPECT_EQ(fs::last_write_time(path), written) << "a valid cache file must not be rewritten";
  int leftovers = 0;
  for (const auto& e : fs::directory_iterator(dir)) leftovers += e.path() != fs::path(path);
  EXPECT_EQ(leftovers, 0) << "temporary files left in the cache folder";
}

TEST(DefaultBodyCache, BadOrStaleFilesAreRebuilt) {
  const std::string dir = test::TempDir("body_cache_bad");
  ScopedEnv d("GLAMR_CACHE_DIR", dir.c_str());
  ScopedEnv on("GLAMR_CACHE", nullptr);
  const std::string path = DefaultBodyCachePath(Coarse());
  const BodyModel built = BuildDefaultBody(Coarse());
  // Truncated file.
  fs::create_directories(dir);
  { std::ofstream(path, std::ios::binary) << "PK\x03\x04 truncated"; }
  ExpectSameBody(LoadOrBuildDefaultBody(Coarse()), built);
  NpzMap good = ReadNpz(path);  // rewritten whole
  EXPECT_EQ(good.at("key").AsString(), DefaultBodyCacheKey(Coarse()));
  // Another key at the same path (e.g. a hash collision): not used.
  NpzMap stale = good;
  stale["key"] = NdArray::FromString("another body");
  stale["v_template"] = NdArray::FromMatrix<double>(Eigen::MatrixXd(good.at("v_template").ToMatrixXd().array() + 1.0));
  WriteNpz(path, stale);
  ExpectSameBody(LoadOrBuildDefaultBody(Coarse()), built);
  EXPECT_EQ(ReadNpz(path).at("key").AsString(), DefaultBodyCacheKey(Coarse()));
  // Right key, inconsistent arrays (weights of another size): not used.
  NpzMap broken = good;
  broken["weights"] = NdArray::FromMatrix<double>(Eigen::MatrixXd::Ones(3, 24));
  WriteNpz(path, broken);
  ExpectSameBody(LoadOrBuildDefaultBody(Coarse()), built);
}

TEST(DefaultBodyCache, OptOutWritesNothing) {
  const std::string dir = test::TempDir("body_cache_off");
  ScopedEnv d("GLAMR_CACHE_DIR", dir.c_str());
  ScopedEnv off("GLAMR_CACHE", "off");
  EXPECT_EQ(DefaultBodyCachePath(Coarse()), "");
  ExpectSameBody(LoadOrBuildDefaultBody(Coarse()), BuildDefaultBody(Coarse()));
  EXPECT_TRUE(!fs::exists(dir) || fs::is_empty(dir));
}

TEST(DefaultBodyCache, ConcurrentProcessesAgree) {
  const std::string dir = test::TempDir("body_cache_race");
  ScopedEnv d("GLAMR_CACHE_DIR", dir.c_str());
  ScopedEnv on("GLAMR_CACHE", nullptr);
  const BodyModel built = BuildDefaultBody(Coarse());
  // Four processes build and write (or read) the same body at once; each checks what it got.
  std::vector<pid_t> kids;
  for (int k = 0; k < 4; ++k) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      for (int round = 0; round < 3; ++round) {
        const BodyModel m = LoadOrBuildDefaultBody(Coarse());
        if (!(m.v_template == built.v_template && m.j_regressor == built.j_regressor && m.faces == built.faces)) _exit(3);
      }
      _exit(0);
    }
    kids.push_back(pid);
  }
  for (pid_t pid : kids) {
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "a process got a different body";
  }
  ExpectSameBody(LoadOrBuildDefaultBody(Coarse()), built);
  const auto files = std::distance(fs::directory_iterator(dir), fs::directory_iterator());
  EXPECT_EQ(files, 1) << "one cache file and no temporary files";
}

}  // namespace
}  // namespace glamr

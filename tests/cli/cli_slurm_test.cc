// scripts/slurm/glamr-slurm on a real single-node Slurm cluster started by the test
// (scripts/slurm/local-cluster.sh: munged, slurmctld, slurmd, a generated slurm.conf): a
// 4-task array builds a benchmark byte-identical to one local `glamr synth`; with one task
// killed mid-sequence, the script resubmits it and the result is still identical.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "src/core/fs.h"
#include "tests/test_util.h"

namespace glamr {
namespace {
namespace fs = std::filesystem;

constexpr const char* kSpec = R"YAML(
frames: 40
fps: 30
seed: 21
sequences: 8
people:
  - motion: procedural
    start: [0, 0]
    heading_deg: 90
camera:
  type: static
  width: 160
  height: 120
  focal_px: 150
  position: [6.0, 0, 1.6]
  look_at: [0, 0, 0.9]
crop:
  width: 96
  height: 96
  magnitude_px: 6
  period_frames: 20
ground: checker
)YAML";

std::string Source(const std::string& rel) { return std::string(GLAMR_SOURCE_DIR) + "/" + rel; }

bool Wait(const std::function<bool()>& done, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return done();
}

bool AnyPartial(const std::string& dir, const std::string& prefix) {
  if (!fs::is_directory(dir)) return false;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind(prefix + ".partial-", 0) == 0) return true;
  return false;
}

class CliSlurm : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string missing;
    for (const char* p : {"munged", "slurmctld", "slurmd", "sbatch", "squeue", "scancel", "sinfo"})
      if (test::FindProgram(nullptr, {p}).empty()) missing += std::string(missing.empty() ? "" : ", ") + p;
    GLAMR_REQUIRE_TOOL(std::string(missing.empty() ? "found" : ""), "slurm-wlm and munge (" + missing + " missing)");
    if (::geteuid() != 0) GTEST_SKIP() << "starting slurmd needs root";
    dir_ = test::TempDir("cli-slurm");
    std::string log;
    const int rc = test::RunCommand(Source("scripts/slurm/local-cluster.sh") + " start " + dir_ + "/cluster 2>&1", &log);
    ASSERT_EQ(rc, 0) << log;
    started_ = true;
    env_ = "SLURM_CONF=" + dir_ + "/cluster/slurm.conf ";
  }
  void TearDown() override {
    if (started_) test::RunCommand(Source("scripts/slurm/local-cluster.sh") + " stop " + dir_ + "/cluster", nullptr);
  }
  std::string Slurm(const std::string& args) const {
    return env_ + Source("scripts/slurm/glamr-slurm") + " --tasks 4 --poll 0.5 --glamr " + test::GlamrBinary() + " " + args;
  }
  std::string dir_, env_;
  bool started_ = false;
};

TEST_F(CliSlurm, ArrayOfFourTasksBuildsTheLocalBenchmarkAndResumesAKilledTask) {
  AtomicWriteFile(dir_ + "/spec.yaml", std::string(kSpec));
  std::string log;
  ASSERT_EQ(test::RunCommand(test::GlamrBinary() + " synth " + dir_ + "/spec.yaml --out " + dir_ + "/local --quiet 2>&1", &log), 0)
      << log;

  ASSERT_EQ(test::RunCommand(Slurm("synth " + dir_ + "/spec.yaml --out " + dir_ + "/array") + " 2>&1", &log), 0) << log;
  EXPECT_NE(log.find("submitted job array"), std::string::npos) << log;
  EXPECT_NE(log.find("done, 8 complete sequences"), std::string::npos) << log;
  std::string diff;
  EXPECT_EQ(test::RunCommand("diff -r " + dir_ + "/local " + dir_ + "/array 2>&1", &diff), 0) << diff;
  for (int t = 0; t < 4; ++t) EXPECT_TRUE(fs::exists(dir_ + "/array.slurm/synth-task-" + std::to_string(t) + ".ok")) << t;

  // Task 1 builds sequences 1 and 5: cancel it while sequence 5 is being written.
  const std::string out = dir_ + "/killed";
  ASSERT_EQ(std::system(("(" + Slurm("synth " + dir_ + "/spec.yaml --out " + out) + " > " + out + ".log 2>&1; echo $? > " + out +
                         ".rc) &").c_str()),
            0);
  ASSERT_TRUE(Wait([&] { return fs::exists(out + "/seq_0001/COMPLETE") && AnyPartial(out, "seq_0005"); }, 300))
      << ReadFileText(out + ".log");
  const std::string jobid_file = out + ".slurm/synth-attempt-1.jobid";
  ASSERT_TRUE(fs::exists(jobid_file));
  std::string jobid = ReadFileText(jobid_file);
  jobid.erase(jobid.find_last_not_of(" \n") + 1);
  ASSERT_EQ(test::RunCommand(env_ + "scancel " + jobid + "_1 2>&1", &log), 0) << log;
  ASSERT_TRUE(Wait([&] { return fs::exists(out + ".rc"); }, 400)) << ReadFileText(out + ".log");
  const std::string script_log = ReadFileText(out + ".log");
  EXPECT_EQ(ReadFileText(out + ".rc"), "0\n") << script_log;
  EXPECT_NE(script_log.find("resubmitting 1 failed task(s): 1"), std::string::npos) << script_log;
  EXPECT_TRUE(fs::exists(out + ".slurm/synth-attempt-2.jobid")) << script_log;
  EXPECT_EQ(test::RunCommand("diff -r " + dir_ + "/local " + out + " 2>&1", &diff), 0) << diff;
}

TEST(CliSlurmScript, DryRunWritesTheArrayScriptAndBadInputIsAnError) {
  const std::string dir = test::TempDir("cli-slurm-dry");
  const std::string script = Source("scripts/slurm/glamr-slurm");
  AtomicWriteFile(dir + "/spec.yaml", std::string(kSpec));
  std::string log;
  ASSERT_EQ(test::RunCommand(script + " --dry-run --tasks 3 --glamr " + test::GlamrBinary() + " synth " + dir +
                                 "/spec.yaml --out " + dir + "/bench --seed 4 2>&1",
                             &log),
            0)
      << log;
  EXPECT_NE(log.find("--array=0,1,2"), std::string::npos) << log;
  const std::string job = ReadFileText(dir + "/bench.slurm/synth.sbatch");
  EXPECT_NE(job.find("--shard $I/$N"), std::string::npos) << job;
  EXPECT_NE(job.find("--seed 4"), std::string::npos) << job;
  EXPECT_NE(job.find("N=3"), std::string::npos) << job;
  EXPECT_NE(test::RunCommand(script + " --tasks 0 synth " + dir + "/spec.yaml --out " + dir + "/b 2>&1", &log), 0);
  EXPECT_NE(log.find("--tasks '0'"), std::string::npos) << log;
  EXPECT_NE(test::RunCommand(script + " --glamr " + test::GlamrBinary() + " synth " + dir + "/nothing.yaml --out " + dir +
                                 "/b 2>&1",
                             &log),
            0);
  EXPECT_NE(log.find("does not exist"), std::string::npos) << log;
}

}  // namespace
}  // namespace glamr

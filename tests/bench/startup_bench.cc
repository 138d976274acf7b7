// Fixed costs of the glamr processes: every subcommand's --help (found by walking the help
// listings, so new subcommands are measured without changes here) and a few small real jobs,
// each run R times, all commands interleaved, with median wall and CPU (user + sys of the
// child) times.
//
//   build/bench/startup_bench [--repeats R] [--glamr PATH] [--baseline PATH] [--seq SEQ_DIR]
//
// --baseline runs a second binary (e.g. an older build) interleaved with the first, for a
// ratio on the same load. Without --seq, `glamr run` is measured on a 300-frame sequence that
// the bench synthesises once (untimed) from scenes/dynamic-h36m.yaml.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "tests/help_text.h"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

struct Timing {
  double wall_s = 0, cpu_s = 0;
  int status = 0;
};

// Runs argv with stdout/stderr to /dev/null (or captured into *out); wall and child CPU time.
Timing RunTimed(const std::vector<std::string>& argv, std::string* out = nullptr) {
  int pipefd[2] = {-1, -1};
  if (out && pipe(pipefd) != 0) std::exit(2);
  const auto t0 = Clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    if (out) {
      dup2(pipefd[1], 1);
      close(pipefd[0]);
    } else {
      freopen("/dev/null", "w", stdout);
    }
    freopen("/dev/null", "w", stderr);
    std::vector<char*> a;
    for (const std::string& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    execv(a[0], a.data());
    _exit(127);
  }
  if (out) {
    close(pipefd[1]);
    char buf[4096];
    ssize_t n;
    while ((n = read(pipefd[0], buf, sizeof buf)) > 0) out->append(buf, static_cast<size_t>(n));
    close(pipefd[0]);
  }
  int status = 0;
  rusage ru{};
  wait4(pid, &status, 0, &ru);
  Timing t;
  t.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  t.cpu_s = ru.ru_utime.tv_sec + 1e-6 * ru.ru_utime.tv_usec + ru.ru_stime.tv_sec + 1e-6 * ru.ru_stime.tv_usec;
  t.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return t;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

std::string LoadAverage() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 10;
  std::string glamr = std::string(GLAMR_BINARY_DIR) + "/glamr", baseline, seq;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--repeats") repeats = std::max(1, std::atoi(argv[i + 1]));
    else if (a == "--glamr") glamr = argv[i + 1];
    else if (a == "--baseline") baseline = argv[i + 1];
    else if (a == "--seq") seq = argv[i + 1];
    else {
      std::fprintf(stderr, "usage: startup_bench [--repeats R] [--glamr PATH] [--baseline PATH] [--seq SEQ_DIR]\n");
      return 2;
    }
  }
  if ((argc - 1) % 2 != 0) {
    std::fprintf(stderr, "usage: startup_bench [--repeats R] [--glamr PATH] [--baseline PATH] [--seq SEQ_DIR]\n");
    return 2;
  }
  const fs::path tmp = fs::temp_directory_path() / ("glamr-startup-bench-" + std::to_string(getpid()));
  fs::create_directories(tmp);
  if (seq.empty()) {
    std::printf("startup_bench: synthesising a 300-frame sequence (untimed) ...\n");
    std::fflush(stdout);
    const Timing s = RunTimed({glamr, "synth", std::string(GLAMR_SOURCE_DIR) + "/scenes/dynamic-h36m.yaml", "--sequences", "1",
                               "--out", (tmp / "bench").string()});
    if (s.status != 0) {
      std::fprintf(stderr, "startup_bench: glamr synth failed (exit %d)\n", s.status);
      return 1;
    }
    seq = (tmp / "bench" / "seq_0000").string();
  }

  // The commands: --version, every (sub)command's --help, then the real jobs.
  std::vector<std::vector<std::string>> jobs = {{"--version"}, {"--help"}};
  std::string help;
  RunTimed({glamr, "--help"}, &help);
  for (const std::string& c : glamr::test::HelpSubcommands(help)) {
    jobs.push_back({c, "--help"});
    std::string sub_help;
    RunTimed({glamr, c, "--help"}, &sub_help);
    for (const std::string& s : glamr::test::HelpSubcommands(sub_help)) jobs.push_back({c, s, "--help"});
  }
  const std::string clip = std::string(GLAMR_SOURCE_DIR) + "/scenes/motion/cmu-walk-turns-a.npz";
  jobs.push_back({"motion", "stats", clip});
  jobs.push_back({"body", "info", "default"});
  jobs.push_back({"run", seq, "--out", (tmp / "run").string()});
  jobs.push_back({"render", "motion", clip, "--out", (tmp / "motion.mp4").string(), "--max-frames", "10"});

  std::vector<std::string> binaries = {glamr};
  if (!baseline.empty()) binaries.push_back(baseline);
  // times[binary][job] -> (wall, cpu) samples; runs interleaved job by job, binary by binary.
  std::vector<std::vector<std::vector<Timing>>> times(binaries.size(), std::vector<std::vector<Timing>>(jobs.size()));
  const std::string load_before = LoadAverage();
  for (int r = 0; r < repeats; ++r)
    for (size_t j = 0; j < jobs.size(); ++j)
      for (size_t b = 0; b < binaries.size(); ++b) {
        std::vector<std::string> a = {binaries[b]};
        a.insert(a.end(), jobs[j].begin(), jobs[j].end());
        times[b][j].push_back(RunTimed(a));
      }
  std::printf("startup_bench: %s%s%s, %d runs each, interleaved; load average before %s, after %s\n", glamr.c_str(),
              baseline.empty() ? "" : " vs baseline ", baseline.c_str(), repeats, load_before.c_str(), LoadAverage().c_str());
  std::printf("%-58s %10s %10s", "command", "wall ms", "cpu ms");
  if (!baseline.empty()) std::printf(" %12s %12s %7s", "base wall ms", "base cpu ms", "speedup");
  std::printf("\n");
  int failures = 0;
  for (size_t j = 0; j < jobs.size(); ++j) {
    std::string name = "glamr";
    for (const std::string& s : jobs[j]) name += " " + (s.size() > 24 ? "..." + s.substr(s.size() - 21) : s);
    std::vector<double> w[2], c[2];
    std::string bad;
    for (size_t b = 0; b < binaries.size(); ++b)
      for (const Timing& t : times[b][j]) {
        w[b].push_back(1e3 * t.wall_s), c[b].push_back(1e3 * t.cpu_s);
        if (t.status != 0) bad = " (exit " + std::to_string(t.status) + ")";
      }
    failures += !bad.empty();
    std::printf("%-58s %10.1f %10.1f", name.c_str(), Median(w[0]), Median(c[0]));
    if (!baseline.empty()) std::printf(" %12.1f %12.1f %6.1fx", Median(w[1]), Median(c[1]), Median(w[1]) / Median(w[0]));
    std::printf("%s\n", bad.c_str());
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
  return failures ? 1 : 0;
}

#include "src/core/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace glamr {

Progress::Progress(std::string label, int64_t total, bool quiet)
    : label_(std::move(label)), total_(std::max<int64_t>(total, 1)), quiet_(quiet), tty_(::isatty(2) != 0) {
  start_ = last_draw_ = std::chrono::steady_clock::now();
}

Progress::~Progress() { Finish(); }

void Progress::Advance(int64_t steps) { Set(done_ + steps); }

void Progress::Set(int64_t done) {
  done_ = std::min(done, total_);
  Draw(false);
}

void Progress::Finish() {
  if (finished_) return;
  finished_ = true;
  Draw(true);
  if (!quiet_ && tty_) std::fputc('\n', stderr);
}

void Progress::Draw(bool force) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double frac = static_cast<double>(done_) / static_cast<double>(total_);
  const double eta = done_ > 0 ? elapsed * (1.0 - frac) / frac : 0.0;
  if (tty_) {
    if (!force && now - last_draw_ < std::chrono::milliseconds(100)) return;
    last_draw_ = now;
    const int width = 30, filled = static_cast<int>(frac * width);
    std::string bar(static_cast<size_t>(filled), '#');
    bar.append(static_cast<size_t>(width - filled), '.');
    std::fprintf(stderr, "\r%s [%s] %lld/%lld %3.0f%% %.1fs elapsed, %.1fs left ", label_.c_str(), bar.c_str(),
                 static_cast<long long>(done_), static_cast<long long>(total_), 100.0 * frac, elapsed, eta);
  } else {
    const int decile = static_cast<int>(frac * 10.0);
    if (!force && decile == last_decile_) return;
    if (force && done_ == last_printed_) return;  // this state was printed already
    last_decile_ = decile;
    last_printed_ = done_;
    std::fprintf(stderr, "%s: %lld/%lld (%.0f%%), %.1fs elapsed\n", label_.c_str(), static_cast<long long>(done_),
                 static_cast<long long>(total_), 100.0 * frac, elapsed);
  }
  std::fflush(stderr);
}

}  // namespace glamr

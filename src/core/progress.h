// A progress bar on stderr: redrawn in place on a terminal, a line every 10 % otherwise.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace glamr {

class Progress {
 public:
  // `total` steps; quiet prints nothing at all.
  Progress(std::string label, int64_t total, bool quiet = false);
  ~Progress();
  void Advance(int64_t steps = 1);
  void Set(int64_t done);
  void Finish();  // prints the final state once; called by the destructor too

 private:
  void Draw(bool force);
  std::string label_;
  int64_t total_, done_ = 0;
  bool quiet_, tty_, finished_ = false;
  int last_decile_ = -1;
  int64_t last_printed_ = -1;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace glamr

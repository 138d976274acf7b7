#include "src/core/validate.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace glamr {

std::string ShortNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

void RequireFinite(double v, const std::string& what) {
  if (!std::isfinite(v)) throw MakeError(what, ": ", ShortNumber(v), " is not a finite number");
}

void RequireInRange(double v, double lo, double hi, const std::string& what) {
  RequireFinite(v, what);
  if (v < lo || v > hi)
    throw MakeError(what, " = ", ShortNumber(v), " is outside [", ShortNumber(lo), ", ", ShortNumber(hi), "]");
}

void RequirePositive(double v, const std::string& what) {
  RequireFinite(v, what);
  if (!(v > 0)) throw MakeError(what, " must be positive, got ", ShortNumber(v));
}

int64_t RequireWholeNumber(double v, int64_t lo, int64_t hi, const std::string& what) {
  RequireFinite(v, what);
  if (v != std::floor(v)) throw MakeError(what, ": ", ShortNumber(v), " is not a whole number");
  if (v < static_cast<double>(lo) || v > static_cast<double>(hi))
    throw MakeError(what, " = ", ShortNumber(v), " is outside [", lo, ", ", hi, "]");
  return static_cast<int64_t>(v);
}

std::string FirstBadElement(const double* data, int64_t rows, int64_t cols, double max_abs) {
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t c = 0; c < cols; ++c) {
      const double x = data[r * cols + c];
      if (!std::isfinite(x))
        return "element (" + std::to_string(r) + ", " + std::to_string(c) + ") is " + ShortNumber(x) +
               "; every value must be finite";
      if (std::abs(x) > max_abs)
        return "element (" + std::to_string(r) + ", " + std::to_string(c) + ") is " + ShortNumber(x) +
               ", beyond the plausible magnitude " + ShortNumber(max_abs);
    }
  return "";
}

void RequireFiniteArray(const NdArray& a, const std::string& what, double max_abs) {
  if (a.dtype == DType::kUnicode || a.dtype == DType::kBool) return;
  const std::vector<double> v = a.As<double>();
  for (size_t i = 0; i < v.size(); ++i) {
    const double x = v[i];
    if (std::isfinite(x) && std::abs(x) <= max_abs) continue;
    // The element's index in the array's own dimensions.
    std::string idx;
    size_t rest = i;
    for (int d = a.ndim() - 1; d >= 0; --d) {
      const size_t n = static_cast<size_t>(a.shape[d]);
      idx = std::to_string(rest % n) + (idx.empty() ? "" : ", ") + idx;
      rest /= n;
    }
    if (!std::isfinite(x))
      throw MakeError(what, ": element (", idx, ") is ", ShortNumber(x), "; every value must be finite");
    throw MakeError(what, ": element (", idx, ") is ", ShortNumber(x), ", beyond the plausible magnitude ",
                    ShortNumber(max_abs));
  }
}

uint64_t AvailableMemoryBytes() {
  static const uint64_t bytes = [] {
    uint64_t b = 0;
    std::ifstream in("/proc/meminfo");
    std::string key;
    uint64_t kb = 0;
    std::string unit;
    while (in >> key >> kb >> unit) {
      if (key == "MemAvailable:") {
        b = kb * 1024;
        break;
      }
    }
    if (b == 0) {
      const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
      if (pages > 0 && page > 0) b = static_cast<uint64_t>(pages) * static_cast<uint64_t>(page);
    }
    return std::max<uint64_t>(b, uint64_t(256) << 20);
  }();
  return bytes;
}

void RequireAllocatable(double count, double bytes_each, const std::string& what) {
  const double total = count * bytes_each;
  const double have = static_cast<double>(AvailableMemoryBytes());
  if (!(total <= have))
    throw MakeError(what, ": ", ShortNumber(count), " items of ", ShortNumber(bytes_each), " bytes (",
                    ShortNumber(total / 1e9), " GB) exceed the memory available (", ShortNumber(have / 1e9), " GB)");
}

void Warn(const std::string& message) { std::fprintf(stderr, "glamr: warning: %s\n", message.c_str()); }

}  // namespace glamr

// Checks of numbers that come in from files and options: finite, inside a plausible range,
// sizes that memory can hold. Every reader and the pipeline's entry points call these, so that
// bad input ends in a glamr::Error naming the file, line or field (never NaN outputs with exit
// code 0). Messages print numbers short ("1e+300", not 300 digits).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <string>

#include "src/core/error.h"
#include "src/core/ndarray.h"

namespace glamr {

// Largest magnitude accepted for a length in metres (positions, translations): 10,000 km is
// far beyond any capture; 1e300 and the like are corrupt data.
constexpr double kMaxAbsMetres = 1e7;
// Largest magnitude accepted for a raw channel value of a mocap file (degrees, or lengths in the
// file's units: millimetres, centimetres, inches).
constexpr double kMaxAbsMocapValue = 1e9;

// A number for a message: "%.6g" ("1e+300", "0.5", "inf", "nan").
std::string ShortNumber(double v);

// Throws "<what>: <v> is not finite" / "<what> = <v> is outside [lo, hi]".
void RequireFinite(double v, const std::string& what);
void RequireInRange(double v, double lo, double hi, const std::string& what);
// v > 0 and finite (a rate, a focal length, a frame time).
void RequirePositive(double v, const std::string& what);

// `v` must be a whole number in [lo, hi]; returns it. For counts read as doubles from text
// ("Frames: 2e9", "Frames: 999999999999").
int64_t RequireWholeNumber(double v, int64_t lo, int64_t hi, const std::string& what);

// Where the first non-finite element or the first one of magnitude above `max_abs` is, as
// "element (r, c) is nan"; "" when every element is fine.
std::string FirstBadElement(const double* data, int64_t rows, int64_t cols, double max_abs);

// Every element finite and |x| <= max_abs; throws "<what>: element (r, c) is inf; every value
// must be finite" (or "... is 1e+300, beyond the plausible magnitude 1e+07").
template <class Derived>
void RequireAllFinite(const Eigen::DenseBase<Derived>& m, const std::string& what, double max_abs = INFINITY) {
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> r = m.derived().template cast<double>();
  const std::string bad = FirstBadElement(r.data(), r.rows(), r.cols(), max_abs);
  if (!bad.empty()) throw MakeError(what, ": ", bad);
}

// The same for every element of a numeric array (any dtype; integers are always finite but
// still range-checked). The position is printed with the array's own indices.
void RequireFiniteArray(const NdArray& a, const std::string& what, double max_abs = INFINITY);

// Bytes the process can still allocate: MemAvailable of /proc/meminfo (or physical memory),
// at least 256 MiB.
uint64_t AvailableMemoryBytes();

// `count` items of `bytes_each` bytes must fit in memory (overflow-safe); throws
// "<what>: N items of B bytes (X GB) exceed the memory available (Y GB)".
void RequireAllocatable(double count, double bytes_each, const std::string& what);

// Prints "glamr: warning: <message>" to stderr (for real-world quirks read with a repair).
void Warn(const std::string& message);

}  // namespace glamr

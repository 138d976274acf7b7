#include "src/cli/cli_checks.h"

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>

namespace glamr::cli {
namespace {

// Parses the whole of `s` as a finite number.
bool ParseNumber(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(*v);
}

std::string Short(double x) {
  std::ostringstream o;
  o.precision(6);
  o << x;
  return o.str();
}

}  // namespace

CLI::Validator Positive() {
  return CLI::Validator(
      [](std::string& in) {
        double v = 0;
        if (!ParseNumber(in, &v)) return "'" + in + "' is not a number";
        return v > 0 ? std::string() : "must be > 0, got " + in;
      },
      "POSITIVE");
}

CLI::Validator NonNegative() {
  return CLI::Validator(
      [](std::string& in) {
        double v = 0;
        if (!ParseNumber(in, &v)) return "'" + in + "' is not a number";
        return v >= 0 ? std::string() : "must be >= 0, got " + in;
      },
      "NONNEGATIVE");
}

CLI::Validator InRange(double lo, double hi) {
  const std::string range = "[" + Short(lo) + ", " + Short(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& in) {
        double v = 0;
        if (!ParseNumber(in, &v)) return "'" + in + "' is not a number";
        return v >= lo && v <= hi ? std::string() : "must be in " + range + ", got " + in;
      },
      "in " + range);
}

}  // namespace glamr::cli

// Short range checks for CLI11 options. CLI11's own PositiveNumber and NonNegativeNumber print
// their bounds with std::to_string, so a bad value is answered with the largest double in
// about 300 digits; these say the rule instead ("must be > 0, got 0").
#pragma once

#include <CLI/CLI.hpp>

namespace glamr::cli {

// The value is a number > 0.
CLI::Validator Positive();
// The value is a number >= 0.
CLI::Validator NonNegative();
// The value is a number in [lo, hi]; bounds are printed with at most 6 significant digits.
CLI::Validator InRange(double lo, double hi);

}  // namespace glamr::cli

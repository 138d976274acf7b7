// Checks of command-line values shared by every subcommand: CLI11 validators whose messages
// print short numbers and say what the option needs ("--threads: must be at least 1, got 0").
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace glamr::cli {

// A whole number >= lo (counts: --sequences, --threads, --window).
CLI::Validator AtLeast(long long lo);
// A finite number > 0 (durations, scales).
CLI::Validator PositiveValue();
// A finite number >= 0.
CLI::Validator NonNegativeValue();
// A finite number in [0, 1] (split fractions, rates).
CLI::Validator FractionValidator();
// A finite number in [lo, hi].
CLI::Validator Between(double lo, double hi);

// When argv names a command that does not exist ("glamr frobnicate", "glamr motion frob"),
// a message naming it and the commands that do; "" otherwise.
std::string UnknownCommandMessage(const CLI::App& app, int argc, const char* const* argv);

}  // namespace glamr::cli

#include "src/cli/options.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "src/core/validate.h"

namespace glamr::cli {
namespace {

// The value as a finite double, or an error message.
bool ParseNumber(const std::string& s, double* v, std::string* err) {
  char* end = nullptr;
  errno = 0;
  *v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size()) {
    *err = "'" + s + "' is not a number";
    return false;
  }
  if (!std::isfinite(*v)) {
    *err = "'" + s + "' is not a finite number";
    return false;
  }
  return true;
}

}  // namespace

CLI::Validator AtLeast(long long lo) {
  return CLI::Validator(
      [lo](std::string& s) -> std::string {
        double v = 0;
        std::string err;
        if (!ParseNumber(s, &v, &err)) return err;
        if (v != std::floor(v)) return "must be a whole number, got " + s;
        if (v < static_cast<double>(lo)) return "must be at least " + std::to_string(lo) + ", got " + s;
        return "";
      },
      "INT>=" + std::to_string(lo));
}

CLI::Validator Between(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        double v = 0;
        std::string err;
        if (!ParseNumber(s, &v, &err)) return err;
        if (v < lo || v > hi) return "must be in [" + ShortNumber(lo) + ", " + ShortNumber(hi) + "], got " + s;
        return "";
      },
      "in [" + ShortNumber(lo) + ", " + ShortNumber(hi) + "]");
}

CLI::Validator PositiveValue() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        double v = 0;
        std::string err;
        if (!ParseNumber(s, &v, &err)) return err;
        if (!(v > 0)) return "must be positive, got " + s;
        return "";
      },
      "POSITIVE");
}

CLI::Validator NonNegativeValue() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        double v = 0;
        std::string err;
        if (!ParseNumber(s, &v, &err)) return err;
        if (v < 0) return "must be >= 0, got " + s;
        return "";
      },
      "NONNEGATIVE");
}

CLI::Validator FractionValidator() { return Between(0, 1); }

std::string UnknownCommandMessage(const CLI::App& app, int argc, const char* const* argv) {
  const CLI::App* cur = &app;
  std::string path = "glamr";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.empty() || a[0] == '-') return "";  // options: CLI11 reports those
    const std::vector<const CLI::App*> subs = cur->get_subcommands([](const CLI::App*) { return true; });
    if (subs.empty()) return "";
    const CLI::App* next = nullptr;
    for (const CLI::App* s : subs)
      if (s->check_name(a)) next = s;
    if (!next) {
      // Only where a subcommand is expected: an app without positionals of its own.
      if (!cur->get_options([](const CLI::Option* o) { return o->get_positional(); }).empty()) return "";
      std::string names;
      for (const CLI::App* s : subs) names += (names.empty() ? "" : ", ") + s->get_name();
      return path + ": unknown command '" + a + "' (commands: " + names + "; see " + path + " --help)";
    }
    cur = next;
    path += " " + next->get_name();
  }
  return "";
}

}  // namespace glamr::cli

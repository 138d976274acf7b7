// The `glamr` command line: parses arguments, calls the stages, writes files.
//
// Compiled into every executable of src/cli (see its CMakeLists.txt). In the launcher
// (build/glamr, GLAMR_CLI_LAUNCHER) a command line that does not reach one of the launcher's
// own commands is handed, unchanged, to the helper executable that serves it, so that
// `glamr --version` or `glamr motion stats` never load LibTorch, OpenCV or Ceres.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "src/cli/options.h"
#include "src/cli/registry.h"
#include "src/core/error.h"

#ifdef GLAMR_CLI_LAUNCHER
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>

namespace {

// True when the launcher handles argv itself: `--version`, or a path of subcommand names that
// ends at one of its commands without subcommands (options and values after it are that
// command's). Group listings (`glamr motion --help`) and everything else go to a helper, which
// has the full tree.
bool HandledHere(CLI::App& app, int argc, char** argv) {
  if (argc == 2 && std::string(argv[1]) == "--version") return true;
  // Named subcommands only: CLI11 keeps option groups as unnamed ones.
  auto named = [](CLI::App* s) { return !s->get_name().empty(); };
  CLI::App* cur = &app;
  for (int i = 1; i < argc; ++i) {
    const std::string tok = argv[i];
    if (tok.empty() || tok[0] == '-') return false;
    CLI::App* sub = nullptr;
    for (CLI::App* s : cur->get_subcommands(named))
      if (s->check_name(tok)) sub = s;
    if (!sub) return false;
    cur = sub;
    if (cur->get_subcommands(named).empty()) return true;
  }
  return false;
}

// The helper serving argv's first word: its route in GLAMR_CLI_ROUTES ("cmd=helper,..."), else
// glamr-full.
std::string HelperFor(int argc, char** argv) {
  std::string first;
  for (int i = 1; i < argc && first.empty(); ++i)
    if (argv[i][0] != '-') first = argv[i];
  const std::string routes = GLAMR_CLI_ROUTES;
  for (size_t p = 0; p < routes.size();) {
    size_t q = routes.find(',', p);
    if (q == std::string::npos) q = routes.size();
    const std::string route = routes.substr(p, q - p);
    const size_t eq = route.find('=');
    if (eq != std::string::npos && route.substr(0, eq) == first) return route.substr(eq + 1);
    p = q + 1;
  }
  return "glamr-full";
}

int ExecHelper(int argc, char** argv) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::filesystem::path helper = (ec ? std::filesystem::path(argv[0]) : self).parent_path() / GLAMR_CLI_LIBEXEC / HelperFor(argc, argv);
  std::fflush(stdout);
  execv(helper.c_str(), argv);
  std::fprintf(stderr, "glamr: error: cannot run %s: %s (it is built with the glamr target)\n", helper.c_str(), std::strerror(errno));
  return 127;
}

}  // namespace
#endif

int main(int argc, char** argv) {
  CLI::App app{"GLAMR-Bench: occlusion benchmarks for global human mesh recovery, the GLAMR pipeline, metrics and renders"};
  app.set_version_flag("--version", std::string("glamr ") + GLAMR_VERSION);
  app.require_subcommand(1);
  glamr::cli::RegisterAll(app);
#ifdef GLAMR_CLI_LAUNCHER
  if (!HandledHere(app, argc, argv)) return ExecHelper(argc, argv);
#endif
  const std::string unknown = glamr::cli::UnknownCommandMessage(app, argc, argv);
  if (!unknown.empty()) {
    std::fprintf(stderr, "glamr: error: %s\n", unknown.c_str());
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const glamr::Error& e) {
    std::fprintf(stderr, "glamr: error: %s\n", e.what());
    return 1;
  } catch (const std::filesystem::filesystem_error& e) {
    // "PATH: what went wrong" like every other error, not the library's "filesystem error: ...".
    std::string what = e.code().message();
    if (e.code() == std::errc::not_a_directory) what += " (a file stands where a folder is needed)";
    // `--out ""` reached the file system as an empty path: ": Invalid argument" said nothing.
    const std::string path = e.path1().empty() ? "an empty path (an option or argument given as \"\")" : e.path1().string();
    std::fprintf(stderr, "glamr: error: %s: %s\n", path.c_str(), what.c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "glamr: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

// The `glamr` command line: parses arguments, calls the stages, writes files.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "src/cli/options.h"
#include "src/cli/registry.h"
#include "src/core/error.h"

int main(int argc, char** argv) {
  CLI::App app{"GLAMR-Bench: occlusion benchmarks for global human mesh recovery, the GLAMR pipeline, metrics and renders"};
  app.set_version_flag("--version", std::string("glamr ") + GLAMR_VERSION);
  app.require_subcommand(1);
  glamr::cli::RegisterAll(app);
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
  } catch (const std::exception& e) {
    std::fprintf(stderr, "glamr: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

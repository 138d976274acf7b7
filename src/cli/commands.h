// Each module of the CLI adds its subcommands to the app; main() only dispatches.
#pragma once

#include <CLI/CLI.hpp>

namespace glamr::cli {

void RegisterBodyCommands(CLI::App& app);

}  // namespace glamr::cli

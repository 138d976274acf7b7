// Parent subcommands shared by several cmd_*.cc files (e.g. `glamr train infiller` and
// `glamr train trajpred`): whichever file registers first creates the group.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace glamr::cli {

// The subcommand `name` of `app`, created with `description` when it does not exist yet.
// The group itself requires one of its subcommands.
CLI::App* GetOrAddGroup(CLI::App& app, const std::string& name, const std::string& description);

}  // namespace glamr::cli

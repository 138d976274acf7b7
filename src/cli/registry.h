// Subcommand registration: each cmd_*.cc defines a static CommandRegistrar, so adding a
// subcommand never touches main.cc. `order` sorts the help listing.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <vector>

namespace glamr::cli {

using RegisterFn = std::function<void(CLI::App&)>;

struct CommandRegistrar {
  CommandRegistrar(int order, RegisterFn fn);
};

// Calls every registered function in order.
void RegisterAll(CLI::App& app);

}  // namespace glamr::cli

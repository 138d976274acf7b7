// Reading CLI11 help texts, shared by the launcher tests and tests/bench/startup_bench.cc.
#pragma once

#include <sstream>
#include <string>
#include <vector>

namespace glamr::test {

// The names listed under "Subcommands:" in a CLI11 help text (lines indented by exactly two
// spaces; the list ends at the next unindented line).
inline std::vector<std::string> HelpSubcommands(const std::string& help) {
  std::vector<std::string> names;
  std::istringstream in(help);
  std::string line;
  bool in_list = false;
  while (std::getline(in, line)) {
    if (line.rfind("Subcommands:", 0) == 0) {
      in_list = true;
    } else if (in_list && line.size() > 2 && line[0] == ' ' && line[1] == ' ' && line[2] != ' ') {
      names.push_back(line.substr(2, line.find(' ', 2) - 2));
    } else if (in_list && !line.empty() && line[0] != ' ') {
      in_list = false;
    }
  }
  return names;
}

}  // namespace glamr::test

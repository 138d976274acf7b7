// --match-motions / --match-split: the motion library of a config's matching blocks, given on
// the command line (glamr run, bench and eval), so that scenes/glamr-run-matched.yaml works with
// any library without editing it.
#pragma once

#include <CLI/CLI.hpp>

#include "src/cli/steps.h"

namespace glamr::cli {

inline void AddMatchOverrides(CLI::App* app, RunOverrides* o) {
  app->add_option("--match-motions", o->match_motions,
                  "Motion library (glamr motion import) of the config's infill_match and trajectory_match blocks, instead of "
                  "the one it names");
  app->add_option("--match-split", o->match_split,
                  "Its split (train, val, test, a '+'-joined list such as train+val, or all) instead of the config's");
}

}  // namespace glamr::cli

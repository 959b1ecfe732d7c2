// `stereocell table`: the work table registered once per cell from a pair
// with the calibration board lying flat on it -> table.yaml (its plane and
// a frame at the board), which objects, run and clean take with --table.
#pragma once

#include <CLI/CLI.hpp>

namespace stereocell::cli {

void SetupTable(CLI::App* app);

}  // namespace stereocell::cli

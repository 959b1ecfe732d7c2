// `stereocell cloud`: the metric coloured point cloud of a pair (or of a
// saved disparity map) in the left rectified frame, millimetres.
#pragma once

#include <CLI/CLI.hpp>

namespace stereocell::cli {

void SetupCloud(CLI::App* app);

}  // namespace stereocell::cli

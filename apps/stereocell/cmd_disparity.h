// `stereocell disparity`: dense disparity of one rectified pair (or of a
// raw pair with --rig) -> disp.pfm and a colour-mapped disp.png.
#pragma once

#include <CLI/CLI.hpp>

namespace stereocell::cli {

void SetupDisparity(CLI::App* app);

}  // namespace stereocell::cli

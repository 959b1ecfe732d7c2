// `stereocell demo`: the main job on a synthetic rig with known answers.
#pragma once

#include <CLI/CLI.hpp>

namespace stereocell::cli {

void SetupDemo(CLI::App* app);

}  // namespace stereocell::cli

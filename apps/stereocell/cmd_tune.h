// `stereocell tune`: trackbars over the matcher's settings with the live
// disparity, saved as a --matcher-config file.
#pragma once

#include <CLI/CLI.hpp>

namespace stereocell::cli {

void SetupTune(CLI::App* app);

}  // namespace stereocell::cli

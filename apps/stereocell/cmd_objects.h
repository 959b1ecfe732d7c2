// `stereocell objects`: the objects on the stage (class, height, position)
// from a stereo pair, and `stereocell eval objects` against a truth file.
#pragma once

#include <CLI/CLI.hpp>

namespace stereocell::cli {

void SetupObjects(CLI::App* app);
void SetupEval(CLI::App* app);

}  // namespace stereocell::cli

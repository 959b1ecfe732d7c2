// `stereocell bench`: matchers side by side on Middlebury scenes.
#pragma once

#include <CLI/CLI.hpp>

namespace stereocell::cli {

void SetupBench(CLI::App* app);

}  // namespace stereocell::cli

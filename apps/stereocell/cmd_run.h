// `stereocell run`: the whole chain from a stereo pair to the assembly
// plan in one process -> a folder of every artifact and run.json.
#pragma once

#include <CLI/CLI.hpp>

namespace stereocell::cli {

void SetupRun(CLI::App* app);

}  // namespace stereocell::cli

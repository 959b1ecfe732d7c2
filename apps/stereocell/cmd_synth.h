// `stereocell synth stage|boards`: ground-truth stereo scenes.
#pragma once

#include <CLI/CLI.hpp>

namespace stereocell::cli {

void SetupSynth(CLI::App* app);

}  // namespace stereocell::cli

// `stereocell cubes`: the cube model of a cleaned cloud -> cubes.json and
// cubes.xyz (cube centres).
#pragma once

#include <CLI/CLI.hpp>

namespace stereocell::cli {

void SetupCubes(CLI::App* app);

}  // namespace stereocell::cli

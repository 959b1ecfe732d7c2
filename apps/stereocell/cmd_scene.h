// `stereocell scene`: the stage model from objects.json -> scene.json,
// stage.ply (solids), stage.xyz (points), pick.json and a top view.
#pragma once

#include <CLI/CLI.hpp>

namespace stereocell::cli {

void SetupScene(CLI::App* app);

}  // namespace stereocell::cli

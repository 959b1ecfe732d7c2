// `stereocell cubes`: the cube model of a cleaned cloud, repaired ->
// cubes.json, .xyz, .ply/.obj, .png; `stereocell assemble`: the plan to
// build it -> plan.json, plan.png.
#pragma once

#include "stereocell/cubes/repair.h"

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include <string>

namespace stereocell::cli {

void SetupCubes(CLI::App* app);
void SetupAssemble(CLI::App* app);

// The repair flags (--no-repair, --gap-neighbours, --gap-max-cells,
// --min-part-cubes, --no-bridges, --no-support, --max-overhang), shared
// by `cubes` and `run`.
void AddRepairFlags(CLI::App* command,
                    cubes::RepairOptions* options,
                    bool* no_repair);

// "i,j" -> a floor cell; throws InvalidConfiguration.
cv::Vec2i ParseEntry(const std::string& text);

}  // namespace stereocell::cli

// `stereocell capture`: chessboard pairs for calibration from two cameras,
// a side-by-side device or two video files.
#pragma once

#include <CLI/CLI.hpp>

namespace stereocell::cli {

void SetupCapture(CLI::App* app);

}  // namespace stereocell::cli

// `stereocell clean`: a cloud made ready for the stage and cube models
// (downsampling, outliers, the table plane and frame, crop).
#pragma once

#include <CLI/CLI.hpp>

namespace stereocell::cli {

void SetupClean(CLI::App* app);

}  // namespace stereocell::cli

// `stereocell serve`: the local viewer of a run folder in the browser.
#pragma once

#include <CLI/CLI.hpp>

namespace stereocell::cli {

void SetupServe(CLI::App* app);

}  // namespace stereocell::cli

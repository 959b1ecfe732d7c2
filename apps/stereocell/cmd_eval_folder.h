// `stereocell eval folder`: the objects of every pair in a folder, one
// table and a contact sheet of the overlays, to see at a glance what was
// found on a set of real scenes.
#pragma once

#include <CLI/CLI.hpp>

namespace stereocell::cli {

// Adds `folder` under the `eval` command.
void SetupEvalFolder(CLI::App* eval);

}  // namespace stereocell::cli

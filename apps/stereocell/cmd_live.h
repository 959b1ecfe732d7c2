// `stereocell live`: the objects on the table kept up to date over a
// sequence of stereo pairs, one JSON line a frame (frames.jsonl) and the
// latest scene rewritten atomically (scene.json), for a robot program to
// follow.
#pragma once

#include <CLI/CLI.hpp>

namespace stereocell::cli {

void SetupLive(CLI::App* app);

}  // namespace stereocell::cli

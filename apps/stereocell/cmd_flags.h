// `stereocell flags`: every command's flags, read off the command line
// itself, as the Markdown table of docs/FLAGS.md or as JSON (for the test
// that holds the commands to one vocabulary). Not listed in --help.
#pragma once

#include <CLI/CLI.hpp>

namespace stereocell::cli {

// Adds the command; `root` is walked when it runs, so call it last.
void SetupFlags(CLI::App* root);

}  // namespace stereocell::cli

// Runs the stereocell CLI as a subprocess and captures what it printed.
#pragma once

#include <string>
#include <vector>

namespace stereocell::testing {

struct CliResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
  // stderr split into non-empty lines.
  std::vector<std::string> err_lines() const;
};

// Runs `build/stereocell <args>` through /bin/sh; each argument is
// single-quoted, so globs reach the CLI unexpanded.
CliResult RunCli(const std::vector<std::string>& args);

}  // namespace stereocell::testing

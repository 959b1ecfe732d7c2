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

// The same for any program (a path, or a name looked up on PATH).
CliResult RunProgram(const std::string& program,
                     const std::vector<std::string>& args);

// `stereocell synth stage -o out --width w --height h --objects n
// --quiet`: a rendered stage with its rig and truth; true on success.
bool SynthStage(const std::string& out, int width, int height, int objects = 5);

// SynthStage into `stage`, then `stereocell run` on it (its rig) into
// `run`; true when both succeed.
bool SynthRun(const std::string& stage,
              const std::string& run,
              int width,
              int height,
              int objects = 5);

// One bad invocation: its arguments, the exit code it must give and a text
// its single error line must contain.
struct RejectedRun {
  std::vector<std::string> args;
  int exit_code = 3;
  std::string names;
};

// Runs `stereocell <command> <run.args> <extra_args>` for every run and
// expects the exit code, exactly one error line naming what it must, and
// none of `must_not_exist` on disk afterwards.
void ExpectRejected(const std::string& command,
                    const std::vector<RejectedRun>& runs,
                    const std::vector<std::string>& extra_args,
                    const std::vector<std::string>& must_not_exist);

}  // namespace stereocell::testing

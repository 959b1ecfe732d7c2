#include "tests/testing/cli_runner.h"

#include <gtest/gtest.h>

#include "tests/testing/testing.h"
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

namespace stereocell::testing {
namespace {

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

std::vector<std::string> CliResult::err_lines() const {
  std::vector<std::string> lines;
  std::istringstream s(err);
  std::string line;
  while (std::getline(s, line)) {
    if (!line.empty()) lines.push_back(line);
  }
  return lines;
}

CliResult RunCli(const std::vector<std::string>& args) {
  return RunProgram(CliPath(), args);
}

CliResult RunProgram(const std::string& program,
                     const std::vector<std::string>& args) {
  TempDir capture;
  std::string command = Quote(program);
  for (const auto& a : args) command.append(" ").append(Quote(a));
  command.append(" >").append(Quote(capture / "out"));
  command.append(" 2>").append(Quote(capture / "err"));
  command.append(" </dev/null");
  CliResult result;
  const int status = std::system(command.c_str());
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  result.out = Slurp(capture / "out");
  result.err = Slurp(capture / "err");
  return result;
}

bool SynthStage(const std::string& out, int width, int height, int objects) {
  return RunCli({"synth",
                 "stage",
                 "-o",
                 out,
                 "--width",
                 std::to_string(width),
                 "--height",
                 std::to_string(height),
                 "--objects",
                 std::to_string(objects),
                 "--quiet"})
             .exit_code == 0;
}

bool SynthRun(const std::string& stage,
              const std::string& run,
              int width,
              int height,
              int objects) {
  return SynthStage(stage, width, height, objects) &&
         RunCli({"run",
                 stage + "/left.png",
                 stage + "/right.png",
                 "--rig",
                 stage + "/rig.yaml",
                 "-o",
                 run,
                 "--quiet"})
                 .exit_code == 0;
}

void ExpectRejected(const std::string& command,
                    const std::vector<RejectedRun>& runs,
                    const std::vector<std::string>& extra_args,
                    const std::vector<std::string>& must_not_exist) {
  for (const RejectedRun& run : runs) {
    std::vector<std::string> args = {command};
    args.insert(args.end(), run.args.begin(), run.args.end());
    args.insert(args.end(), extra_args.begin(), extra_args.end());
    const CliResult r = RunCli(args);
    EXPECT_EQ(r.exit_code, run.exit_code) << r.err;
    EXPECT_EQ(r.err_lines().size(), 1u) << r.err;
    EXPECT_NE(r.err.find(run.names), std::string::npos) << r.err;
    for (const std::string& path : must_not_exist) {
      EXPECT_FALSE(std::filesystem::exists(path)) << path << ": " << r.err;
    }
  }
}

}  // namespace stereocell::testing

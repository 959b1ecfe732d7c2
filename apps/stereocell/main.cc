// stereocell: one binary, one subcommand per stage (CLI11).
//
// Exit codes: 0 ok, 1 failure, 2 usage, 3 bad input or I/O. Errors are one
// line on stderr: "stereocell <command>: error: <message>".
#include "stereocell/core/error.h"
#include "stereocell/core/process_memory.h"

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include "apps/stereocell/cmd_bench.h"
#include "apps/stereocell/cmd_calibrate.h"
#include "apps/stereocell/cmd_capture.h"
#include "apps/stereocell/cmd_clean.h"
#include "apps/stereocell/cmd_cloud.h"
#include "apps/stereocell/cmd_cubes.h"
#include "apps/stereocell/cmd_demo.h"
#include "apps/stereocell/cmd_disparity.h"
#include "apps/stereocell/cmd_flags.h"
#include "apps/stereocell/cmd_live.h"
#include "apps/stereocell/cmd_objects.h"
#include "apps/stereocell/cmd_rectify.h"
#include "apps/stereocell/cmd_run.h"
#include "apps/stereocell/cmd_scene.h"
#include "apps/stereocell/cmd_serve.h"
#include "apps/stereocell/cmd_synth.h"
#include "apps/stereocell/cmd_table.h"
#include "apps/stereocell/cmd_tune.h"
#include <cstdio>
#include <string>

namespace {

// The chosen subcommand's name, for the error line.
std::string CommandName(const CLI::App& app) {
  std::string name;
  const CLI::App* level = &app;
  while (!level->get_subcommands().empty()) {
    level = level->get_subcommands().front();
    name += (name.empty() ? "" : " ") + level->get_name();
  }
  return name;
}

int Fail(const CLI::App& app, std::string message, int code) {
  // One line, whatever the message holds.
  for (char& c : message) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!message.empty() && message.back() == ' ') message.pop_back();
  const std::string name = CommandName(app);
  std::fprintf(stderr,
               "stereocell%s%s: error: %s\n",
               name.empty() ? "" : " ",
               name.c_str(),
               message.c_str());
  return code;
}

// Drops the "[file.cc:123] " prefix of internal checks unless verbose.
std::string UserMessage(const std::string& what, bool verbose) {
  if (verbose || what.empty() || what[0] != '[') return what;
  const auto end = what.find("] ");
  return end == std::string::npos ? what : what.substr(end + 2);
}

int Run(int argc, char** argv) {
  CLI::App app{
      "stereocell: from a calibrated stereo rig over a work table to a 3D "
      "model of the table.\nUnits: millimetres and pixels. Run "
      "'stereocell <command> --help' for a command's options."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "stereocell 0.1.0");
  stereocell::cli::SetupCalibrate(&app);
  stereocell::cli::SetupRectify(&app);
  stereocell::cli::SetupSynth(&app);
  stereocell::cli::SetupDemo(&app);
  stereocell::cli::SetupBench(&app);
  stereocell::cli::SetupDisparity(&app);
  stereocell::cli::SetupCloud(&app);
  stereocell::cli::SetupClean(&app);
  stereocell::cli::SetupTable(&app);
  stereocell::cli::SetupObjects(&app);
  stereocell::cli::SetupEval(&app);
  stereocell::cli::SetupScene(&app);
  stereocell::cli::SetupCubes(&app);
  stereocell::cli::SetupAssemble(&app);
  stereocell::cli::SetupRun(&app);
  stereocell::cli::SetupLive(&app);
  stereocell::cli::SetupServe(&app);
  stereocell::cli::SetupCapture(&app);
  stereocell::cli::SetupTune(&app);
  stereocell::cli::SetupFlags(&app);  // last: it lists the others
  bool verbose = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    verbose |= arg == "-v" || arg == "--verbose";
  }
  cv::setNumThreads(-1);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    const std::string name = CommandName(app);
    return Fail(app,
                std::string(e.what()) + " (run 'stereocell " +
                    (name.empty() ? "" : name + " ") + "--help' for usage)",
                static_cast<int>(stereocell::ExitCode::kUsage));
  } catch (const stereocell::Error& e) {
    return Fail(app,
                UserMessage(e.what(), verbose),
                static_cast<int>(stereocell::ExitCodeFor(e)));
  } catch (const cv::Exception& e) {
    return Fail(app,
                "OpenCV: " + e.err + " (in " + e.func + ")",
                static_cast<int>(stereocell::ExitCode::kFailure));
  } catch (const std::exception& e) {
    return Fail(
        app, e.what(), static_cast<int>(stereocell::ExitCode::kFailure));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Every command allocates large images and volumes over and over: kept
  // in the process instead of faulted in afresh (see KeepFreedMemory).
  stereocell::KeepFreedMemory();
  try {
    return Run(argc, argv);
  } catch (...) {
    // Only reached if setting up the command line itself failed.
    std::fputs("stereocell: error: unexpected internal error\n", stderr);
    return static_cast<int>(stereocell::ExitCode::kFailure);
  }
}

// `stereocell calibrate`: stereo calibration from chessboard pairs.
#pragma once

#include <CLI/CLI.hpp>

#include "apps/stereocell/cli_common.h"
#include <string>

namespace stereocell::cli {

struct CalibrateArgs {
  std::string left_glob;
  std::string right_glob;
  std::string board = "9x6";  // inner corners (squares for ChArUco)
  double square_mm = 0;
  BoardTypeFlags board_type;
  std::string out = "rig.yaml";
  std::string ros_dir;
  std::string detector = "auto";
  bool swap = false;
  double max_rms_px = 1.0;
  double alpha = 0.0;
  bool no_uncertainty = false;
  CommonFlags common;
};

// Registers the subcommand; `run` is called when it is chosen.
void SetupCalibrate(CLI::App* app);

// Runs the command; throws stereocell::Error on failure.
void RunCalibrate(const CalibrateArgs& args);

}  // namespace stereocell::cli

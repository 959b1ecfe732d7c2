// `stereocell rectify`: undistort + rectify one pair with a rig.
#pragma once

#include <CLI/CLI.hpp>

#include "apps/stereocell/cli_common.h"
#include <string>

namespace stereocell::cli {

struct RectifyArgs {
  std::string left;
  std::string right;
  std::string rig;
  std::string out_dir = "rectified";
  std::string board;   // optional COLSxROWS for the corner check
  double alpha = 0.0;  // used only when the rig has no rectification
  CommonFlags common;
};

void SetupRectify(CLI::App* app);
void RunRectify(const RectifyArgs& args);

}  // namespace stereocell::cli

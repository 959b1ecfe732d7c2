// ROS camera_info YAML (camera_calibration_parsers format), one file per
// camera, so a rig drops into a ROS stereo_image_proc pipeline.
#pragma once

#include "stereocell/core/stereo_rig.h"

#include <string>

namespace stereocell::io {

enum class RigSide { kLeft, kRight };

// The camera_info YAML text of one side of the rig. Uses the rectification
// (R1/P1 or R2/P2) when the rig has one, identity and [K|0] otherwise.
std::string RosCameraInfoYaml(const StereoRig& rig, RigSide side);

}  // namespace stereocell::io

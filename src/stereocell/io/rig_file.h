// Reading a rig from any file the project accepts.
#pragma once

#include "stereocell/core/stereo_rig.h"

#include <string>

namespace stereocell::io {

// A Middlebury calib.txt (by its ".txt" extension) as an already-rectified
// rig, otherwise a rig.yaml. Throws InvalidInput / IoError naming the file.
StereoRig ReadAnyRig(const std::string& path);

}  // namespace stereocell::io

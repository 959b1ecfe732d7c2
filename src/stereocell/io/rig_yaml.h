// rig.yaml: the project's rig file, read and written with cv::FileStorage.
//
// It keeps the key names of OpenCV's stereo_calib sample, so OpenCV users
// can load it directly:
//   version       1 (int)            units  "mm"
//   image_width, image_height        pixels
//   M1, D1 / M2, D2                  left / right camera matrix, distortion
//   R, T                             right_from_left rotation, translation (mm)
//   R1, R2, P1, P2, Q                rectification (optional, all or none)
//   roi1, roi2                       valid rectified rectangles [x y w h]
//   source                           free text, where the rig came from
#pragma once

#include "stereocell/core/stereo_rig.h"

#include <string>

namespace stereocell::io {

// The rig file version this build writes and the newest it reads.
inline constexpr int kRigFileVersion = 1;

// Reads and validates a rig file; throws InvalidInput naming the file and
// the key at fault.
StereoRig ReadRigYaml(const std::string& path);

// Writes a rig file atomically (after rig.Check()).
void WriteRigYaml(const std::string& path, const StereoRig& rig);

}  // namespace stereocell::io

// The real top-down rig (../shared/data/topdown-box-rig) through the CLI:
// calibrated, one pair rectified, and the printed board's pose from its
// own corners in the rectified left image (solvePnP, no stereo in it), an
// independent reference for what stereo measures of that pair.
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace stereocell::testing {

struct BoardPose {
  cv::Matx33d rotation;      // rect_left_from_board
  cv::Vec3d translation_mm;  // the board's first inner corner
};

// Runs `stereocell calibrate` on `data` into out_dir/rig.yaml and
// `stereocell rectify` on pair `nn` ("01".."20") into out_dir/rect, then
// finds the 8x5 board (15 mm squares). Returns false with `error` set
// when a step fails.
bool TopDownBoardPose(const std::string& data,
                      const std::string& out_dir,
                      const std::string& nn,
                      BoardPose* pose,
                      std::string* error);

}  // namespace stereocell::testing

// A picture for people: the rectified pair side by side with horizontal
// epipolar lines and the valid rectangles.
#pragma once

#include "stereocell/core/stereo_rig.h"

#include <opencv2/core.hpp>

namespace stereocell::rectify {

// BGR image of width 2W: left | right, a line every `line_spacing_px`
// rows, the valid ROIs in green.
cv::Mat SideBySidePreview(const cv::Mat& left_rect,
                          const cv::Mat& right_rect,
                          const Rectification& rectification,
                          int line_spacing_px = 32);

}  // namespace stereocell::rectify

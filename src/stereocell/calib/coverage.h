// How well a set of chessboard views covers a camera's image and pose
// space, in the spirit of ROS camera_calibration's X / Y / size / skew bars.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace stereocell::calib {

struct Coverage {
  // Each in [0, 1]: the spread of the views' board centre (x, y), apparent
  // size and skew, relative to the spread ROS asks for (0.7, 0.7, 0.4, 0.5).
  double x = 0, y = 0, size = 0, skew = 0;
  // Share of an 8x6 grid of image cells that hold at least one corner.
  double cells = 0;
};

// Coverage of `views` (each the detected inner corners of a cols x rows
// board) in an image of `image_size`.
Coverage ComputeCoverage(const std::vector<std::vector<cv::Point2f>>& views,
                         int cols,
                         int rows,
                         cv::Size image_size);

// "x [######....] 0.61" style bars, one line each.
std::string CoverageBars(const Coverage& coverage);

}  // namespace stereocell::calib

// A check that a rectified pair really is rectified: the vertical offset
// of matched points, which should be ~0 everywhere.
#pragma once

#include "stereocell/calib/board.h"

#include <opencv2/core.hpp>

#include <optional>
#include <string>

namespace stereocell::rectify {

struct VerticalDisparity {
  std::string method;        // "chessboard", "features" or "none"
  int matches = 0;           // matched points measured
  int rejected = 0;          // feature matches dropped as wrong
  double mean_abs_px = 0;    // mean |y_left - y_right|
  double median_abs_px = 0;  // median |y_left - y_right|
  double max_abs_px = 0;
};

// With a board, detects it in both rectified images and compares the
// corners; otherwise matches ORB features (ratio test, mutual best),
// refines each match to a sub-pixel by patch correlation, and keeps matches
// with |dy| < 8 px and disparity > -2 px, drops those whose dy is more than
// max(1 px, 4 robust sigmas) from the median dy, then reports the statistics of
// |dy|. `method` is "none" when nothing matched.
VerticalDisparity MeasureVerticalDisparity(
    const cv::Mat& left_rect,
    const cv::Mat& right_rect,
    const std::optional<calib::BoardSpec>& board);

// Statistics of |y_left - y_right| over corresponding points.
VerticalDisparity VerticalDisparityOf(const std::vector<cv::Point2f>& left,
                                      const std::vector<cv::Point2f>& right,
                                      const std::string& method);

}  // namespace stereocell::rectify

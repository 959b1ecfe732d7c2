// Metric point clouds from disparity.
//
// Frame: the left rectified camera (rect_left), millimetres, z forward.
// The cloud is kept organised: point (x, y) comes from disparity pixel
// (x, y), so grid neighbours are free for later filters.
#pragma once

#include "stereocell/core/point_set.h"

#include <opencv2/core.hpp>

#include <string>

namespace stereocell::cloud {

struct OrganizedCloud {
  cv::Mat points;   // CV_32FC3, mm in rect_left; NaN where no disparity
  cv::Mat colours;  // CV_8UC3 BGR, the left rectified image
  std::string frame = "rect_left";

  // Number of finite points.
  int CountValid() const;
};

// Reprojects a disparity map (CV_32F, NaN invalid) with the 4x4 Q of the
// rectification: (X, Y, Z, W) = Q (x, y, d, 1). Invalid or non-positive
// disparities and points beyond max_depth_mm never become points.
OrganizedCloud Reproject(const cv::Mat& disparity,
                         const cv::Matx44d& disparity_to_depth,
                         const cv::Mat& left_colour,
                         double max_depth_mm = 1e7);

// The finite points of `cloud` as a flat list in row-major pixel order
// (colours as R, G, B), only where `keep` (CV_8U, may be empty) is nonzero.
PointSet Flatten(const OrganizedCloud& cloud, const cv::Mat& keep = cv::Mat());

}  // namespace stereocell::cloud

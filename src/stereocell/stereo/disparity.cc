#include "stereocell/stereo/disparity.h"

#include "stereocell/core/error.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace stereocell::stereo {

void CheckStereoInput(const cv::Mat& left,
                      const cv::Mat& right,
                      const DisparityRange& range) {
  if (left.empty() || right.empty()) {
    throw InvalidInput("stereo input image is empty");
  }
  if (left.size() != right.size() || left.type() != right.type()) {
    throw InvalidInput(
        "left and right images differ in size or type (" +
        std::to_string(left.cols) + "x" + std::to_string(left.rows) + " vs " +
        std::to_string(right.cols) + "x" + std::to_string(right.rows) + ")");
  }
  if (left.depth() != CV_8U || (left.channels() != 1 && left.channels() != 3)) {
    throw InvalidInput("stereo input must be 8-bit gray or colour");
  }
  if (range.num_disparities < 1) {
    throw InvalidConfiguration("num_disparities must be positive");
  }
  if (range.num_disparities + std::max(0, range.min_disparity) >= left.cols) {
    throw InvalidConfiguration("the disparity range (" +
                               std::to_string(range.min_disparity) + " + " +
                               std::to_string(range.num_disparities) +
                               ") is not narrower than the image (" +
                               std::to_string(left.cols) + " px)");
  }
}

cv::Mat ColourizeDisparity(const cv::Mat& disparity, double max_disparity) {
  STEREOCELL_CHECK(disparity.type() == CV_32FC1);
  cv::Mat scaled(disparity.size(), CV_8U), invalid(disparity.size(), CV_8U);
  for (int y = 0; y < disparity.rows; ++y) {
    for (int x = 0; x < disparity.cols; ++x) {
      const float d = disparity.at<float>(y, x);
      const bool bad = !std::isfinite(d);
      invalid.at<uchar>(y, x) = bad ? 255 : 0;
      scaled.at<uchar>(y, x) = cv::saturate_cast<uchar>(
          bad ? 0.0 : 255.0 * d / std::max(1.0, max_disparity));
    }
  }
  cv::Mat colour;
  cv::applyColorMap(scaled, colour, cv::COLORMAP_TURBO);
  colour.setTo(cv::Scalar(0, 0, 0), invalid);
  return colour;
}

}  // namespace stereocell::stereo

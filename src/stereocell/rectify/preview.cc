#include "stereocell/rectify/preview.h"

#include <opencv2/imgproc.hpp>

namespace stereocell::rectify {

cv::Mat SideBySidePreview(const cv::Mat& left_rect,
                          const cv::Mat& right_rect,
                          const Rectification& rectification,
                          int line_spacing_px) {
  cv::Mat left, right;
  if (left_rect.channels() == 1) {
    cv::cvtColor(left_rect, left, cv::COLOR_GRAY2BGR);
    cv::cvtColor(right_rect, right, cv::COLOR_GRAY2BGR);
  } else {
    left = left_rect.clone();
    right = right_rect.clone();
  }
  cv::rectangle(left, rectification.valid_roi_left, cv::Scalar(0, 200, 0), 1);
  cv::rectangle(right, rectification.valid_roi_right, cv::Scalar(0, 200, 0), 1);
  cv::Mat out;
  cv::hconcat(left, right, out);
  for (int y = line_spacing_px / 2; y < out.rows; y += line_spacing_px) {
    const cv::Scalar colour = (y / line_spacing_px) % 2 == 0
                                  ? cv::Scalar(0, 0, 255)
                                  : cv::Scalar(255, 128, 0);
    cv::line(out,
             cv::Point(0, y),
             cv::Point(out.cols - 1, y),
             colour,
             1,
             cv::LINE_AA);
  }
  return out;
}

}  // namespace stereocell::rectify

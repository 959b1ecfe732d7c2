#include "stereocell/objects/masks.h"

#include <opencv2/imgproc.hpp>

#include <cstdint>
#include <vector>

namespace stereocell::objects {

cv::Mat FillHoles(const cv::Mat& mask) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(
      mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::Mat out = cv::Mat::zeros(mask.size(), CV_8U);
  cv::drawContours(out, contours, -1, cv::Scalar(255), cv::FILLED);
  return out;
}

cv::Mat Touching(const cv::Mat& grow, const cv::Mat& seed, int connectivity) {
  cv::Mat labels;
  const int n =
      cv::connectedComponents(grow | seed, labels, connectivity, CV_32S);
  std::vector<uint8_t> keep(static_cast<std::size_t>(n), 0);
  for (int y = 0; y < seed.rows; ++y) {
    const uchar* m = seed.ptr<uchar>(y);
    const int* lb = labels.ptr<int>(y);
    for (int x = 0; x < seed.cols; ++x) {
      if (m[x]) keep[static_cast<std::size_t>(lb[x])] = 1;
    }
  }
  keep[0] = 0;
  cv::Mat out = cv::Mat::zeros(seed.size(), CV_8U);
  for (int y = 0; y < seed.rows; ++y) {
    const int* lb = labels.ptr<int>(y);
    uchar* m = out.ptr<uchar>(y);
    for (int x = 0; x < seed.cols; ++x) {
      if (keep[static_cast<std::size_t>(lb[x])]) m[x] = 255;
    }
  }
  return out;
}

}  // namespace stereocell::objects

// OpenCV's semi-global block matcher (cv::StereoSGBM) behind the project's
// disparity contract (float px, NaN invalid), with the guards OpenCV lacks
// (MODE_SGBM_3WAY terminates the process on images narrower than the
// range) and left padding so the leftmost num_disparities columns get
// estimates from the part of the range that exists.
#pragma once

#include "stereocell/stereo/disparity.h"

#include <opencv2/core.hpp>

#include <string>

namespace stereocell::stereo {

struct OpenCvSgbmOptions {
  DisparityRange range;
  int block_size = 5;         // odd, 1..11
  int p1 = 0, p2 = 0;         // 0 = OpenCV's usual 8/32 * cn * b^2
  int uniqueness_ratio = 10;  // percent
  int speckle_window = 100;   // 0 disables speckle removal
  int speckle_range = 32;
  int disp12_max_diff = 1;  // -1 disables the left-right check
  int pre_filter_cap = 63;
  bool gray = false;      // match on gray instead of colour
  bool pad_left = true;   // replicate-pad by num_disparities
  bool three_way = true;  // MODE_SGBM_3WAY (else MODE_SGBM)

  bool Check(std::string* error) const;
};

// Computes the left disparity map.
cv::Mat ComputeOpenCvSgbm(const OpenCvSgbmOptions& options,
                          const cv::Mat& left,
                          const cv::Mat& right);

}  // namespace stereocell::stereo

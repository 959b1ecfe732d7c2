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

// Named configurations:
// - "opencv-sgbm3way": OpenCV's usual settings (colour, block 3, P1 = 8 cn
//   b^2, P2 = 32 cn b^2, uniqueness 10, speckle 100/32, disp12MaxDiff 1),
//   no padding: what users get today.
// - "opencv-sgbm": the same settings with MODE_SGBM (5 directions).
// - "opencv-sgbm3way-tuned": the best OpenCV configuration measured on the
//   Middlebury eval3 training set: grey, block 5, P1 = 2 * 25, P2 = 32 * 25,
//   uniqueness 0, no left-right check, no speckle filter, preFilterCap 23,
//   padded on the left by num_disparities.
// Throws InvalidConfiguration for an unknown name.
OpenCvSgbmOptions OpenCvPreset(const std::string& name, DisparityRange range);

// Computes the left disparity map.
cv::Mat ComputeOpenCvSgbm(const OpenCvSgbmOptions& options,
                          const cv::Mat& left,
                          const cv::Mat& right);

}  // namespace stereocell::stereo

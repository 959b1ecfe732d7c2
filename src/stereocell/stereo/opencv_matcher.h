// OpenCV's block matcher (cv::StereoBM) and semi-global block matcher
// (cv::StereoSGBM, modes SGBM, 3WAY, HH, HH4) behind the project's
// disparity contract (float px, NaN invalid), with the guards OpenCV lacks
// (MODE_SGBM_3WAY terminates the process on images narrower than the
// range), optional left padding so the leftmost num_disparities columns
// get estimates from the part of the range that exists, and the optional
// WLS post-filter of opencv-contrib (cv::ximgproc::DisparityWLSFilter,
// left and right matchers).
#pragma once

#include "stereocell/stereo/disparity.h"

#include <opencv2/core.hpp>

#include <string>

namespace stereocell::stereo {

enum class OpenCvSgbmMode { kSgbm, kSgbm3Way, kHH, kHH4 };

// The WLS post-filter (Min et al. 2014) as opencv-contrib applies it,
// guided by the left image; defaults of OpenCV's sample.
struct OpenCvWlsOptions {
  bool enabled = false;
  double lambda = 8000;  // smoothness
  double sigma = 1.5;    // colour sensitivity
};

struct OpenCvSgbmOptions {
  DisparityRange range;
  int block_size = 5;         // odd, 1..11
  int p1 = 0, p2 = 0;         // 0 = OpenCV's usual 8/32 * cn * b^2
  int uniqueness_ratio = 10;  // percent
  int speckle_window = 100;   // 0 disables speckle removal
  int speckle_range = 32;
  int disp12_max_diff = 1;  // -1 disables the left-right check
  int pre_filter_cap = 63;
  bool gray = false;     // match on gray instead of colour
  bool pad_left = true;  // replicate-pad by num_disparities
  OpenCvSgbmMode mode = OpenCvSgbmMode::kSgbm3Way;
  OpenCvWlsOptions wls;

  bool Check(std::string* error) const;
};

// cv::StereoBM with the settings of OpenCV's stereo_match sample (block 9,
// prefilter cap 31, texture threshold 10, uniqueness 15, speckle 100/32,
// disp12MaxDiff 1); it matches grey images (colour is converted).
struct OpenCvBmOptions {
  DisparityRange range;
  int block_size = 9;  // odd, 5..255
  int pre_filter_cap = 31;
  int texture_threshold = 10;
  int uniqueness_ratio = 15;
  int speckle_window = 100;
  int speckle_range = 32;
  int disp12_max_diff = 1;
  bool pad_left = false;
  OpenCvWlsOptions wls;

  bool Check(std::string* error) const;
};

// Named configurations:
// - "opencv-sgbm3way": OpenCV's usual settings (colour, block 3, P1 = 8 cn
//   b^2, P2 = 32 cn b^2, uniqueness 10, speckle 100/32, disp12MaxDiff 1),
//   no padding: what users get today.
// - "opencv-sgbm", "opencv-hh", "opencv-hh4": the same settings with
//   MODE_SGBM (5 directions), MODE_HH (8 directions, full volume) and
//   MODE_HH4 (4 directions).
// - "opencv-sgbm3way-tuned": the best OpenCV configuration measured on the
//   Middlebury eval3 training set: grey, block 5, P1 = 2 * 25, P2 = 32 * 25,
//   uniqueness 0, no left-right check, no speckle filter, preFilterCap 23,
//   padded on the left by num_disparities; WLS (if enabled) lambda 4000,
//   sigma 0.6.
// Throws InvalidConfiguration for an unknown name.
OpenCvSgbmOptions OpenCvPreset(const std::string& name, DisparityRange range);

// True for the names OpenCvPreset knows.
bool IsOpenCvSgbmPreset(const std::string& name);

// Compute the left disparity map; `confidence` (may be null): CV_8U, 255
// where valid and 0 elsewhere, or with WLS the filter's confidence map.
cv::Mat ComputeOpenCvBm(const OpenCvBmOptions& options,
                        const cv::Mat& left,
                        const cv::Mat& right,
                        cv::Mat* confidence = nullptr);
cv::Mat ComputeOpenCvSgbm(const OpenCvSgbmOptions& options,
                          const cv::Mat& left,
                          const cv::Mat& right,
                          cv::Mat* confidence = nullptr);

}  // namespace stereocell::stereo

// Stereo rectification: the rotations and projections that make epipolar
// lines horizontal (OpenCV stereoRectify, CALIB_ZERO_DISPARITY, so
// doffs = 0), the undistort+rectify maps, and their application to images
// and points.
#pragma once

#include "stereocell/core/stereo_rig.h"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace stereocell::rectify {

struct RectifyOptions {
  // OpenCV's free scaling: 0 keeps only valid pixels (no black borders),
  // 1 keeps every source pixel; -1 lets OpenCV choose.
  double alpha = 0.0;
  bool Check(std::string* error) const;
};

// A copy of `rig` with its rectification (R1 R2 P1 P2 Q and the valid
// ROIs) computed from the calibration.
StereoRig WithRectification(const RectifyOptions& options,
                            const StereoRig& rig);

// Undistort+rectify lookup maps of both cameras (CV_32FC1 x and y maps:
// exact interpolation positions, no fixed-point rounding).
struct RectifyMaps {
  cv::Size image_size;
  cv::Mat left_x, left_y, right_x, right_y;
};
// Requires rig.has_rectification.
RectifyMaps BuildRectifyMaps(const StereoRig& rig);

struct RectifiedPair {
  cv::Mat left;
  cv::Mat right;
};

// Throws InvalidInput unless both images have `rig_size`; names the files.
void CheckPairSize(cv::Size rig_size,
                   const cv::Mat& left,
                   const cv::Mat& right,
                   const std::string& left_name,
                   const std::string& right_name);

// Remaps a pair (bilinear). Throws InvalidInput when the images are not the
// rig's size or differ from each other; `left_name` / `right_name` are used
// in the message.
RectifiedPair RectifyPair(const RectifyMaps& maps,
                          const cv::Mat& left,
                          const cv::Mat& right,
                          const std::string& left_name = "left image",
                          const std::string& right_name = "right image");

enum class Side { kLeft, kRight };

// Maps distorted pixel positions of one camera to its rectified image.
std::vector<cv::Point2f> RectifyPoints(const StereoRig& rig,
                                       Side side,
                                       const std::vector<cv::Point2f>& points);

}  // namespace stereocell::rectify

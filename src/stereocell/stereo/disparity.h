// The dense disparity map, as every matcher returns it.
//
// Encoding: CV_32FC1, pixels of the LEFT rectified image; d = x_left -
// x_right >= 0 in pixels; NaN marks "no estimate" (occluded, textureless,
// rejected by a consistency check, or outside the searched range).
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace stereocell::stereo {

// The disparities searched: [min_disparity, min_disparity + num).
struct DisparityRange {
  int min_disparity = 0;
  int num_disparities = 128;
};

// Throws InvalidInput unless left and right are non-empty 8-bit images of
// one size and type with 1 or 3 channels, and InvalidConfiguration unless
// the range is positive and narrower than the image.
void CheckStereoInput(const cv::Mat& left,
                      const cv::Mat& right,
                      const DisparityRange& range);

// A colour picture of a disparity map for people (turbo colour map over
// [0, max_disparity], invalid pixels black).
cv::Mat ColourizeDisparity(const cv::Mat& disparity, double max_disparity);

}  // namespace stereocell::stereo

// stereocell's own semi-global matcher (Hirschmueller 2008) on census
// costs: census transform, Hamming cost, aggregation along 4 or 8 paths
// with P1 and an intensity-adaptive P2, winner-takes-all with sub-pixel
// refinement, a uniqueness test, a left-right check from the same cost
// volume, and speckle removal.
//
// This first version is the plain scalar implementation: the reference that
// faster kernels must reproduce exactly. Memory: the cost volume (W*H*D
// bytes) and the aggregated sum (W*H*D * 2 bytes); each path keeps only two
// rows of its own costs.
#pragma once

#include "stereocell/stereo/disparity.h"

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>

namespace stereocell::stereo {

struct SgmOptions {
  DisparityRange range{0, 64};
  int census_width = 9;   // odd, census window (at most 9 x 7 = 63 bits)
  int census_height = 7;  // odd
  int p1 = 10;            // penalty for a 1 px disparity change
  int p2 = 120;           // penalty for larger jumps, before adaptation
  // P2 is divided by (1 + |I(p) - I(p - r)| / p2_intensity_scale) but never
  // below p1 + 1; 0 disables the adaptation.
  int p2_intensity_scale = 16;
  int paths = 8;             // 4 or 8
  double uniqueness = 0.95;  // best <= uniqueness * second best (non-adjacent)
  int lr_max_diff = 1;       // px; -1 disables the left-right check
  int speckle_window = 100;  // px; 0 disables speckle removal
  double speckle_range = 2.0;  // px
  bool subpixel = true;

  bool Check(std::string* error) const;
};

// Census signature of every pixel of an 8-bit gray image: bit k set when
// the k-th window pixel (row-major, centre skipped) is darker than the
// centre; the window is clamped at the borders.
cv::Mat CensusTransform(const cv::Mat& gray, int width, int height);

// Aggregated costs S(y, x, d) for all paths (CV_16U, W*H rows of D), for
// tests; `cost` is the W*H*D Hamming volume (CV_8U, rows y*W + x).
cv::Mat AggregateCosts(const cv::Mat& cost,
                       const cv::Mat& gray_left,
                       const SgmOptions& options);

// The W*H x D Hamming cost volume (CV_8U): cost of left pixel (x, y) at
// disparity d; a disparity whose right pixel falls outside the image costs
// kOutsideCost.
cv::Mat CostVolume(const cv::Mat& census_left,
                   const cv::Mat& census_right,
                   const DisparityRange& range);
inline constexpr uint8_t kOutsideCost = 64;

// The left disparity map (CV_32F, NaN invalid).
cv::Mat ComputeSgm(const SgmOptions& options,
                   const cv::Mat& left,
                   const cv::Mat& right);

}  // namespace stereocell::stereo

// stereocell's own semi-global matcher (Hirschmueller 2008) on census
// costs: census transform, Hamming cost, aggregation along 4 or 8 paths
// with P1 and an intensity-adaptive P2, winner-takes-all with sub-pixel
// refinement, a uniqueness test, a left-right check from the same cost
// volume, and speckle removal.
//
// ComputeSgm runs the fast kernels of sgm_kernels.h: AVX2 where the CPU has
// it (the cost rows with AVX-512 BITALG where it has that too; set
// STEREOCELL_NO_AVX512 to keep to AVX2), two aggregation sweeps (top-down and
// bottom-up) on two threads whose rows meet in one W*H*D volume of 16-bit sums;
// the winner is taken per row as soon as both sweeps have passed it. Costs
// (W*H*D bytes) are computed once, by whichever sweep reaches a row first. Peak
// memory is W*H*D * 3 bytes plus a few rows: 1280 x 960 x 256 disparities,
// about 1 GB (measured by a test). ComputeSgmReference is the plain scalar
// implementation (cost volume W*H*D bytes plus sum volume W*H*D * 2 bytes)
// that the fast path must reproduce exactly.
#pragma once

#include "stereocell/stereo/disparity.h"
#include "stereocell/stereo/disparity_refine.h"

#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <string>

namespace stereocell::stereo {

struct SgmOptions {
  DisparityRange range{0, 64};
  int census_width = 9;   // odd, census window of at most 63 bits
  int census_height = 7;  // odd
  int p1 = 10;            // penalty for a 1 px disparity change
  int p2 = 60;            // penalty for larger jumps, before adaptation
  // P2 is divided by (1 + |I(p) - I(p - r)| / p2_intensity_scale) but never
  // below p1 + 1; 0 disables the adaptation.
  int p2_intensity_scale = 16;
  int paths = 8;             // 4 or 8
  double uniqueness = 0.95;  // best <= uniqueness * second best (non-adjacent)
  int lr_max_diff = 1;       // px; -1 disables the left-right check
  int speckle_window = 100;  // px; 0 disables speckle removal
  double speckle_range = 2.0;  // px
  bool subpixel = true;
  // After the checks: holes filled from the background side and a median
  // (dense output); fill_holes = false and median_size = 0 keep the
  // rejected pixels NaN.
  DisparityRefineOptions refine;  // its `threads` is set from threads below
  bool use_simd = true;  // false: portable kernels (same result, slower)
  // Every step's threads (census, aggregation, speckles, fill, median); 0 =
  // all cores; the aggregation uses at most 2.
  int threads = 0;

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

// A matcher that keeps its sum volume between calls (as cv::StereoSGBM
// keeps its buffers), so that repeated calls on one image size touch no
// fresh memory. Not for concurrent calls on one object.
class SgmMatcher {
 public:
  explicit SgmMatcher(const SgmOptions& options);  // throws on bad options
  ~SgmMatcher();
  SgmMatcher(const SgmMatcher&) = delete;
  SgmMatcher& operator=(const SgmMatcher&) = delete;

  // The left disparity map (CV_32F, NaN invalid). `confidence` (may be
  // null) receives CV_8U: 0 where the value was not measured (rejected by
  // a check, then filled, or NaN), else 255 (S2 - S1) / S2 with S1 the
  // winner's aggregated cost and S2 the best non-adjacent one's.
  cv::Mat Compute(const cv::Mat& left,
                  const cv::Mat& right,
                  cv::Mat* confidence = nullptr);
  const SgmOptions& options() const { return options_; }

 private:
  struct Workspace;
  SgmOptions options_;
  std::unique_ptr<Workspace> workspace_;
};

// The left disparity map (CV_32F, NaN invalid), from a temporary matcher.
cv::Mat ComputeSgm(const SgmOptions& options,
                   const cv::Mat& left,
                   const cv::Mat& right);

// The same map from the scalar reference implementation: for tests and
// benchmarks of the fast kernels.
cv::Mat ComputeSgmReference(const SgmOptions& options,
                            const cv::Mat& left,
                            const cv::Mat& right);

// Aggregated sums S as AggregateCosts(CostVolume(...)) returns them, but
// from the fast sweeps (census from CensusTransform): for tests.
cv::Mat AggregateCensusFast(const cv::Mat& census_left,
                            const cv::Mat& census_right,
                            const cv::Mat& gray_left,
                            const SgmOptions& options);

}  // namespace stereocell::stereo

// Middlebury-style disparity metrics against ground truth.
#pragma once

#include <opencv2/core.hpp>

namespace stereocell::eval {

struct DisparityScore {
  int evaluated = 0;             // pixels with ground truth in the mask
  double bad_pct = 0;            // |d - gt| > threshold, invalid counted bad
  double bad_valid_pct = 0;      // the same among pixels with an estimate
  double coverage_pct = 0;       // share of evaluated pixels with an estimate
  double mean_abs_error_px = 0;  // over pixels with an estimate
};

// Scores `estimate` (CV_32F, NaN invalid) against `truth` (CV_32F,
// non-finite = unknown) on pixels where `mask` (CV_8U, may be empty) is
// nonzero.
DisparityScore ScoreDisparity(const cv::Mat& estimate,
                              const cv::Mat& truth,
                              const cv::Mat& mask,
                              double threshold_px);

// Median |Z - Z_true| in mm over the pixels of `mask` (may be empty) where
// both disparities are valid, with Z = f B / (d + doffs); NaN when no
// pixel qualifies.
double MedianDepthErrorMm(const cv::Mat& estimate,
                          const cv::Mat& truth,
                          const cv::Mat& mask,
                          double focal_px,
                          double baseline_mm,
                          double doffs_px);

}  // namespace stereocell::eval

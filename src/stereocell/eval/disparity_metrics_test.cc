#include "stereocell/eval/disparity_metrics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace stereocell::eval {
namespace {

TEST(DisparityMetrics, CountsInvalidAsBadAndHonoursMaskAndUnknown) {
  cv::Mat truth(2, 5, CV_32F, cv::Scalar(10.0f));
  truth.at<float>(1, 4) = INFINITY;  // unknown: not evaluated
  cv::Mat estimate = truth.clone();
  estimate.at<float>(0, 0) = 12.5f;  // bad (2.5 > 2)
  estimate.at<float>(0, 1) = 11.9f;  // good (1.9)
  estimate.at<float>(0, 2) = NAN;    // invalid: bad in the dense figure
  estimate.at<float>(1, 0) = 30.0f;  // masked out below
  cv::Mat mask(2, 5, CV_8U, cv::Scalar(255));
  mask.at<uchar>(1, 0) = 0;
  const DisparityScore s = ScoreDisparity(estimate, truth, mask, 2.0);
  EXPECT_EQ(s.evaluated, 8);
  EXPECT_DOUBLE_EQ(s.bad_pct, 100.0 * 2 / 8);
  EXPECT_DOUBLE_EQ(s.coverage_pct, 100.0 * 7 / 8);
  EXPECT_DOUBLE_EQ(s.bad_valid_pct, 100.0 * 1 / 7);
  EXPECT_NEAR(s.mean_abs_error_px, (2.5 + 1.9) / 7, 1e-6);
  // Exactly at the threshold is not bad.
  estimate.at<float>(0, 0) = 12.0f;
  EXPECT_DOUBLE_EQ(ScoreDisparity(estimate, truth, mask, 2.0).bad_pct,
                   100.0 / 8);
}

}  // namespace
}  // namespace stereocell::eval

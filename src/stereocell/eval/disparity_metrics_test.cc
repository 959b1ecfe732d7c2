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

// Depth error from its definition on a tiny map: f B = 1000 * 100.
TEST(DisparityMetrics, MedianDepthErrorFollowsTheFormula) {
  cv::Mat truth = (cv::Mat_<float>(1, 4) << 9, 19, 49, NAN);
  cv::Mat estimate = (cv::Mat_<float>(1, 4) << 9, 20, NAN, 5);
  // doffs 1: Z_true = 10000, 5000, 2000; estimates 10000, 100000/21.
  const double e = MedianDepthErrorMm(estimate, truth, cv::Mat(), 1000, 100, 1);
  // errors {0, 5000 - 4761.90...}: the median of two is the upper one.
  EXPECT_NEAR(e, 5000.0 - 100000.0 / 21.0, 1e-9);
  cv::Mat mask = (cv::Mat_<uchar>(1, 4) << 255, 0, 255, 255);
  EXPECT_EQ(MedianDepthErrorMm(estimate, truth, mask, 1000, 100, 1), 0.0);
  EXPECT_TRUE(std::isnan(MedianDepthErrorMm(
      estimate, truth, cv::Mat(1, 4, CV_8U, cv::Scalar(0)), 1000, 100, 1)));
}

}  // namespace
}  // namespace stereocell::eval

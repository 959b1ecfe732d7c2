#include "stereocell/stereo/opencv_matcher.h"

#include "stereocell/core/error.h"
#include "stereocell/eval/disparity_metrics.h"
#include "stereocell/io/pfm.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "tests/testing/testing.h"
#include <cmath>
#include <filesystem>

namespace stereocell::stereo {
namespace {

TEST(OpenCvSgbm, MiddleburyTeddyAgainstGroundTruth) {
  STEREOCELL_REQUIRE_DATA(dir, "middlebury/eval3-trainingQ/Teddy");
  const cv::Mat left = cv::imread(dir + "/im0.png");
  const cv::Mat right = cv::imread(dir + "/im1.png");
  const cv::Mat truth = io::ReadPfm(dir + "/disp0GT.pfm");
  const cv::Mat nonocc =
      cv::imread(dir + "/mask0nocc.png", cv::IMREAD_GRAYSCALE);
  const cv::Mat mask = nonocc == 255;
  OpenCvSgbmOptions options;
  options.range.num_disparities = 64;  // calib.txt ndisp
  const cv::Mat padded = ComputeOpenCvSgbm(options, left, right);
  options.pad_left = false;
  const cv::Mat plain = ComputeOpenCvSgbm(options, left, right);
  const auto with_pad = eval::ScoreDisparity(padded, truth, mask, 2.0);
  const auto without = eval::ScoreDisparity(plain, truth, mask, 2.0);
  RecordProperty("bad2_padded_pct", std::to_string(with_pad.bad_pct));
  RecordProperty("bad2_plain_pct", std::to_string(without.bad_pct));
  // The default 3-way SGBM is a decent matcher on Teddy: among its valid
  // pixels few are wrong, and padding fills the left band.
  EXPECT_LT(with_pad.bad_valid_pct, 15.0);
  EXPECT_LT(with_pad.bad_pct, without.bad_pct);
  EXPECT_GT(with_pad.coverage_pct, without.coverage_pct);
  // Without padding the leftmost num_disparities columns are empty.
  EXPECT_EQ(cv::countNonZero(plain(cv::Rect(0, 0, 60, plain.rows)) ==
                             plain(cv::Rect(0, 0, 60, plain.rows))),
            0);
}

TEST(OpenCvSgbm, ShiftedRandomImageGivesTheShift) {
  cv::Mat right(101, 203, CV_8U);
  cv::RNG rng(3);
  rng.fill(right, cv::RNG::UNIFORM, 0, 255);
  // left(x) = right(x - 7): disparity 7 everywhere it is defined.
  cv::Mat left(right.size(), CV_8U, cv::Scalar(0));
  right(cv::Rect(0, 0, right.cols - 7, right.rows))
      .copyTo(left(cv::Rect(7, 0, right.cols - 7, right.rows)));
  OpenCvSgbmOptions options;
  options.range.num_disparities = 16;
  const cv::Mat d = ComputeOpenCvSgbm(options, left, right);
  int good = 0, valid = 0;
  for (int y = 5; y < d.rows - 5; ++y)
    for (int x = 20; x < d.cols - 5; ++x) {
      const float v = d.at<float>(y, x);
      if (!std::isfinite(v)) continue;
      ++valid;
      good += std::abs(v - 7.0f) < 0.25f;
    }
  EXPECT_GT(valid, 0.9 * (d.rows - 10) * (d.cols - 25));
  EXPECT_GT(good, 0.98 * valid);
}

TEST(OpenCvSgbm, NegativeMinimumDisparityKeepsTheSign) {
  cv::Mat right(101, 203, CV_8U);
  cv::RNG rng(5);
  rng.fill(right, cv::RNG::UNIFORM, 0, 255);
  // left(x) = right(x + 5): disparity -5.
  cv::Mat left(right.size(), CV_8U, cv::Scalar(0));
  right(cv::Rect(5, 0, right.cols - 5, right.rows))
      .copyTo(left(cv::Rect(0, 0, right.cols - 5, right.rows)));
  for (const bool pad : {false, true}) {
    OpenCvSgbmOptions options;
    options.range = {-16, 32};
    options.pad_left = pad;
    const cv::Mat d = ComputeOpenCvSgbm(options, left, right);
    int good = 0, valid = 0;
    for (int y = 5; y < d.rows - 5; ++y)
      for (int x = 5; x < d.cols - 25; ++x) {
        const float v = d.at<float>(y, x);
        if (!std::isfinite(v)) continue;
        ++valid;
        good += std::abs(v + 5.0f) < 0.25f;
      }
    EXPECT_GT(valid, 0.8 * (d.rows - 10) * (d.cols - 30)) << pad;
    EXPECT_GT(good, 0.98 * valid) << pad;
  }
}

TEST(OpenCvSgbm, GuardsWhatOpenCvWouldCrashOn) {
  OpenCvSgbmOptions options;
  options.range.num_disparities = 64;
  const cv::Mat narrow(40, 63, CV_8U, cv::Scalar(1));
  EXPECT_THROW(ComputeOpenCvSgbm(options, narrow, narrow),
               InvalidConfiguration);
  EXPECT_THROW(ComputeOpenCvSgbm(options, cv::Mat(), cv::Mat()), InvalidInput);
  const cv::Mat a(100, 200, CV_8U), b(100, 201, CV_8U);
  EXPECT_THROW(ComputeOpenCvSgbm(options, a, b), InvalidInput);
  options.block_size = 4;
  EXPECT_THROW(ComputeOpenCvSgbm(options, a, a), InvalidConfiguration);
}

}  // namespace
}  // namespace stereocell::stereo

#include "stereocell/stereo/speckle.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace stereocell::stereo {
namespace {

constexpr short kInvalid = -16;

// Plateaus and ramps with speckles and holes: random discs of random
// fixed-point disparities, noise on top, some pixels invalid.
cv::Mat RandomMap(int w, int h, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat d(h, w, CV_16S, cv::Scalar(200));
  for (int k = 0; k < w * h / 40 + 3; ++k) {
    const cv::Point c(rng.uniform(0, w), rng.uniform(0, h));
    cv::circle(d, c, rng.uniform(0, 9), cv::Scalar(rng.uniform(0, 1200)), -1);
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      short& v = d.at<short>(y, x);
      v = static_cast<short>(v + rng.uniform(-20, 21));
      if (rng.uniform(0, 9) == 0) v = kInvalid;
    }
  return d;
}

cv::Mat OpenCvs(const cv::Mat& input, int max_size, int max_diff) {
  cv::Mat expected = input.clone();
  cv::filterSpeckles(expected, kInvalid, max_size, max_diff);
  return expected;
}

TEST(Speckle, EqualsOpenCvsFilterSpecklesOnRandomMaps) {
  int maps = 0, removed = 0;
  for (const cv::Size size : {cv::Size(1, 1),
                              cv::Size(7, 70),
                              cv::Size(131, 67),
                              cv::Size(300, 257),
                              cv::Size(718, 496)})
    for (int max_size : {1, 20, 100})
      for (int max_diff : {0, 16, 32})
        for (int threads : {1, 2}) {
          const cv::Mat input = RandomMap(size.width, size.height, 11 + maps);
          const cv::Mat expected = OpenCvs(input, max_size, max_diff);
          cv::Mat ours = input.clone();
          FilterSpeckles(&ours, kInvalid, max_size, max_diff, threads);
          ASSERT_EQ(cv::countNonZero(ours != expected), 0)
              << size << " max_size " << max_size << " max_diff " << max_diff
              << " threads " << threads;
          removed += cv::countNonZero(input != expected);
          ++maps;
        }
  EXPECT_EQ(maps, 5 * 3 * 3 * 2);
  EXPECT_GT(removed, 10000);  // the maps have speckles to remove
}

// A region of 120 pixels, 60 on either side of the halves' seam: each half
// sees a speckle of 60, the whole map a region to keep; and one of 80 (40
// and 40), a speckle either way.
TEST(Speckle, ARegionAcrossTheSeamIsJudgedWhole) {
  cv::Mat d(100, 50, CV_16S, cv::Scalar(kInvalid));
  d(cv::Rect(10, 50 - 30, 2, 60)).setTo(500);  // rows 20..79, seam at 50
  d(cv::Rect(30, 50 - 20, 2, 40)).setTo(700);
  const cv::Mat expected = OpenCvs(d, 100, 16);
  ASSERT_EQ(cv::countNonZero(expected == 500), 120);
  ASSERT_EQ(cv::countNonZero(expected == 700), 0);
  cv::Mat ours = d.clone();
  FilterSpeckles(&ours, kInvalid, 100, 16, 2);
  EXPECT_EQ(cv::countNonZero(ours != expected), 0);
}

}  // namespace
}  // namespace stereocell::stereo

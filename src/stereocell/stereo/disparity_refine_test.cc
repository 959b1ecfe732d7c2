#include "stereocell/stereo/disparity_refine.h"

#include "stereocell/core/error.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace stereocell::stereo {
namespace {

// A random map of disparities in [0, 60) with random NaN runs of length 1
// to max_run (some at the borders), and `empty_rows` rows all NaN.
cv::Mat RandomHoles(int w,
                    int h,
                    uint64_t seed,
                    int max_run,
                    const std::vector<int>& empty_rows = {}) {
  cv::RNG rng(seed);
  cv::Mat d(h, w, CV_32F);
  rng.fill(d, cv::RNG::UNIFORM, 0.0, 60.0);
  const int runs = w * h / 8;
  for (int i = 0; i < runs; ++i) {
    const int y = rng.uniform(0, h), x = rng.uniform(0, w),
              len = rng.uniform(1, max_run + 1);
    for (int k = 0; k < len && x + k < w; ++k) d.at<float>(y, x + k) = NAN;
  }
  for (int y = 0; y < h; y += 17) d.at<float>(y, 0) = NAN;
  for (int y = 3; y < h; y += 13) d.at<float>(y, w - 1) = NAN;
  for (int y : empty_rows) d.row(y).setTo(NAN);
  return d;
}

bool SameOrBothNan(float a, float b) {
  return (std::isnan(a) && std::isnan(b)) || a == b;
}

// Background-side fill of one pixel of a row from its definition: walk
// left and right to the first valid pixel.
float NaiveRowFill(const cv::Mat& d, int x, int y) {
  float left = NAN, right = NAN;
  for (int xx = x - 1; xx >= 0; --xx)
    if (!std::isnan(d.at<float>(y, xx))) {
      left = d.at<float>(y, xx);
      break;
    }
  for (int xx = x + 1; xx < d.cols; ++xx)
    if (!std::isnan(d.at<float>(y, xx))) {
      right = d.at<float>(y, xx);
      break;
    }
  if (std::isnan(left)) return right;
  if (std::isnan(right)) return left;
  return std::min(left, right);
}

bool RowHasValid(const cv::Mat& d, int y) {
  for (int x = 0; x < d.cols; ++x)
    if (!std::isnan(d.at<float>(y, x))) return true;
  return false;
}

float NaiveFill(const cv::Mat& d, int x, int y) {
  if (!std::isnan(d.at<float>(y, x))) return d.at<float>(y, x);
  if (RowHasValid(d, y)) return NaiveRowFill(d, x, y);
  float above = NAN, below = NAN;
  for (int yy = y - 1; yy >= 0; --yy)
    if (RowHasValid(d, yy)) {
      above = NaiveFill(d, x, yy);
      break;
    }
  for (int yy = y + 1; yy < d.rows; ++yy)
    if (RowHasValid(d, yy)) {
      below = NaiveFill(d, x, yy);
      break;
    }
  if (std::isnan(above)) return below;
  if (std::isnan(below)) return above;
  return std::min(above, below);
}

TEST(DisparityRefine, ScanlineFillEqualsItsDefinitionOnRandomMaps) {
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const cv::Mat d = RandomHoles(131, 97, seed, 12, {0, 1, 40, 96});
    const cv::Mat f = FillDisparityHoles(d);
    ASSERT_EQ(f.type(), CV_32FC1);
    ASSERT_EQ(f.size(), d.size());
    for (int y = 0; y < d.rows; ++y)
      for (int x = 0; x < d.cols; ++x) {
        ASSERT_FALSE(std::isnan(f.at<float>(y, x))) << x << "," << y;
        ASSERT_EQ(f.at<float>(y, x), NaiveFill(d, x, y)) << x << "," << y;
      }
  }
}

TEST(DisparityRefine, ScanlineFillOnePixelRunsAtTheBorders) {
  cv::Mat d = (cv::Mat_<float>(2, 5) << NAN,
               5,
               NAN,
               2,
               NAN,  //
               4,
               NAN,
               9,
               NAN,
               NAN);
  const cv::Mat f = FillDisparityHoles(d);
  const cv::Mat expected = (cv::Mat_<float>(2, 5) << 5,
                            5,
                            2,
                            2,
                            2,  //
                            4,
                            4,
                            9,
                            9,
                            9);
  EXPECT_EQ(cv::norm(f, expected, cv::NORM_INF), 0.0);
}

TEST(DisparityRefine, FillsLeaveAnAllNanMapNan) {
  const cv::Mat d(7, 9, CV_32F, cv::Scalar(NAN));
  for (const cv::Mat& f :
       {FillDisparityHoles(d), FillDisparityHolesEightDirections(d)}) {
    for (int y = 0; y < d.rows; ++y)
      for (int x = 0; x < d.cols; ++x)
        EXPECT_TRUE(std::isnan(f.at<float>(y, x)));
  }
}

TEST(DisparityRefine, FillsOneValidPixelEverywhere) {
  cv::Mat d(6, 8, CV_32F, cv::Scalar(NAN));
  d.at<float>(4, 2) = 7.5f;
  for (const cv::Mat& f :
       {FillDisparityHoles(d), FillDisparityHolesEightDirections(d)}) {
    EXPECT_EQ(
        cv::norm(f, cv::Mat(d.size(), CV_32F, cv::Scalar(7.5)), cv::NORM_INF),
        0.0);
  }
}

// The eight-direction fill from its definition: walk each ray to its first
// valid pixel, sort, take the second smallest (or the only one).
float NaiveEightDirections(const cv::Mat& d, int x, int y, int max_ray = 0) {
  const int dirs[8][2] = {
      {1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {-1, 1}, {1, -1}, {-1, -1}};
  std::vector<float> c;
  for (const auto& r : dirs) {
    for (int t = 1; max_ray == 0 || t <= max_ray; ++t) {
      const int xx = x + t * r[0], yy = y + t * r[1];
      if (xx < 0 || xx >= d.cols || yy < 0 || yy >= d.rows) break;
      if (!std::isnan(d.at<float>(yy, xx))) {
        c.push_back(d.at<float>(yy, xx));
        break;
      }
    }
  }
  if (c.empty()) return NAN;
  std::sort(c.begin(), c.end());
  return c.size() > 1 ? c[1] : c[0];
}

TEST(DisparityRefine, EightDirectionFillEqualsItsDefinitionOnRandomMaps) {
  for (uint64_t seed = 4; seed <= 6; ++seed) {
    const cv::Mat d = RandomHoles(131, 97, seed, 20, {10, 11, 50});
    cv::Mat expected = d.clone();
    for (int y = 0; y < d.rows; ++y)
      for (int x = 0; x < d.cols; ++x)
        if (std::isnan(d.at<float>(y, x)))
          expected.at<float>(y, x) = NaiveEightDirections(d, x, y);
    // Pixels no ray reached: the scanline fill of what the rays gave.
    expected = FillDisparityHoles(expected);
    const cv::Mat f = FillDisparityHolesEightDirections(d);
    for (int y = 0; y < d.rows; ++y)
      for (int x = 0; x < d.cols; ++x) {
        ASSERT_FALSE(std::isnan(f.at<float>(y, x))) << x << "," << y;
        ASSERT_EQ(f.at<float>(y, x), expected.at<float>(y, x)) << x << "," << y;
      }
  }
}

TEST(DisparityRefine, LimitedRaysEqualTheDefinitionAndLeaveWideHoles) {
  for (int max_ray : {1, 3, 7}) {
    const cv::Mat d = RandomHoles(131, 97, 30 + max_ray, 20, {10, 11, 50});
    const cv::Mat f = FillDisparityHolesEightDirections(d, max_ray);
    int left_nan = 0;
    for (int y = 0; y < d.rows; ++y)
      for (int x = 0; x < d.cols; ++x) {
        const float expected = std::isnan(d.at<float>(y, x))
                                   ? NaiveEightDirections(d, x, y, max_ray)
                                   : d.at<float>(y, x);
        ASSERT_TRUE(SameOrBothNan(f.at<float>(y, x), expected))
            << max_ray << ": " << x << "," << y;
        left_nan += std::isnan(f.at<float>(y, x));
      }
    if (max_ray == 1) {
      EXPECT_GT(left_nan, 0);  // runs up to 20 px wide
    }
  }
}

TEST(DisparityRefine, EightDirectionFillTakesTheSecondLowestRay) {
  // Centre hole; rays hit 1 (left), 9 (right), 3 (up), 5 (down); the
  // diagonals leave the 3x3 image at the corners, which are valid 8.
  cv::Mat d = (cv::Mat_<float>(3, 3) << 8,
               3,
               8,  //
               1,
               NAN,
               9,  //
               8,
               5,
               8);
  EXPECT_EQ(FillDisparityHolesEightDirections(d).at<float>(1, 1), 3.0f);
}

// Median over the valid pixels of the clipped window, from its definition
// with nth_element on a fresh copy.
float NaiveMedian(const cv::Mat& d, int x, int y, int size) {
  if (std::isnan(d.at<float>(y, x))) return NAN;
  std::vector<float> v;
  for (int dy = -size / 2; dy <= size / 2; ++dy)
    for (int dx = -size / 2; dx <= size / 2; ++dx) {
      const int xx = x + dx, yy = y + dy;
      if (xx < 0 || yy < 0 || xx >= d.cols || yy >= d.rows) continue;
      if (!std::isnan(d.at<float>(yy, xx))) v.push_back(d.at<float>(yy, xx));
    }
  const std::size_t k = v.size();
  std::vector<float> a = v;
  std::nth_element(a.begin(), a.begin() + k / 2, a.end());
  const float upper = a[k / 2];
  if (k % 2 == 1) return upper;
  std::vector<float> b = v;
  std::nth_element(b.begin(), b.begin() + (k / 2 - 1), b.end());
  return 0.5f * (b[k / 2 - 1] + upper);
}

// Mostly valid: most windows are whole (the fast path), a few hold NaN.
cv::Mat SparseHoles(int w, int h, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat d(h, w, CV_32F);
  rng.fill(d, cv::RNG::UNIFORM, 0.0, 60.0);
  for (int i = 0; i < w * h / 200; ++i) {
    d.at<float>(rng.uniform(0, h), rng.uniform(0, w)) = NAN;
  }
  return d;
}

// 263 rows: the filter runs in bands (one a thread, 64 rows or more each):
// one band on 1 thread, three on 3.
TEST(DisparityRefine, MedianEqualsNaiveNthElementOnRandomMaps) {
  for (int rows : {97, 263})
    for (int threads : {0, 1, 3})
      for (int size : {3, 5, -3, -5, 0}) {
        cv::Mat d = size > 0 ? RandomHoles(131, rows, 10 + size, 4, {30})
                             : SparseHoles(131, rows, 20 - size);
        if (size == 0) {  // no hole at all
          d.setTo(7.5f, d != d);
          size = 5;
        }
        size = std::abs(size);
        const cv::Mat m = MedianFilterDisparity(d, size, threads);
        ASSERT_EQ(m.type(), CV_32FC1);
        for (int y = 0; y < d.rows; ++y)
          for (int x = 0; x < d.cols; ++x)
            ASSERT_TRUE(
                SameOrBothNan(m.at<float>(y, x), NaiveMedian(d, x, y, size)))
                << rows << " rows, " << threads << " threads, " << size << ": "
                << x << "," << y << " " << m.at<float>(y, x);
      }
}

TEST(DisparityRefine, MedianRemovesAnOutlierAndKeepsHoles) {
  cv::Mat d(9, 11, CV_32F, cv::Scalar(4.0));
  d.at<float>(4, 5) = 40.0f;
  d.at<float>(2, 2) = NAN;
  const cv::Mat m = MedianFilterDisparity(d, 3);
  EXPECT_EQ(m.at<float>(4, 5), 4.0f);
  EXPECT_TRUE(std::isnan(m.at<float>(2, 2)));
  const cv::Mat all_nan(5, 5, CV_32F, cv::Scalar(NAN));
  const cv::Mat n = MedianFilterDisparity(all_nan, 5);
  EXPECT_EQ(cv::countNonZero(n == n), 0);  // NaN != NaN everywhere
}

TEST(DisparityRefine, RefineIsFillThenMedian) {
  const cv::Mat d = RandomHoles(64, 41, 20, 6);
  DisparityRefineOptions options;
  const cv::Mat expected =
      MedianFilterDisparity(FillDisparityHolesEightDirections(d), 5);
  EXPECT_EQ(cv::norm(RefineDisparity(d, options), expected, cv::NORM_INF), 0.0);
  options.fill_method = FillMethod::kScanline;
  options.median_size = 0;
  EXPECT_EQ(
      cv::norm(
          RefineDisparity(d, options), FillDisparityHoles(d), cv::NORM_INF),
      0.0);
  options.fill_holes = false;
  const cv::Mat same = RefineDisparity(d, options);
  EXPECT_NE(same.data, d.data);  // a copy, never the input
  for (int y = 0; y < d.rows; ++y)
    for (int x = 0; x < d.cols; ++x)
      ASSERT_TRUE(SameOrBothNan(same.at<float>(y, x), d.at<float>(y, x)));
}

TEST(DisparityRefine, CheckNamesFieldValueAndRule) {
  DisparityRefineOptions options;
  std::string error;
  EXPECT_TRUE(options.Check(&error));
  options.median_size = 4;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("DisparityRefineOptions::median_size = 4"),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("median_size == 0, 3 or 5"), std::string::npos);
  EXPECT_THROW(RefineDisparity(cv::Mat(3, 3, CV_32F, cv::Scalar(1)), options),
               InvalidConfiguration);
  options.median_size = 5;
  options.threads = -1;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("DisparityRefineOptions::threads = -1"),
            std::string::npos)
      << error;
}

}  // namespace
}  // namespace stereocell::stereo

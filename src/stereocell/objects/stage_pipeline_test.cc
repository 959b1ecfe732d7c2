// The stage's dense disparity with its matcher kept between calls (the
// live cell) against one made for each call: the same maps, bit for bit;
// matched over the tops' rows only, as over the whole pair there.
#include "stereocell/objects/stage_pipeline.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <random>

namespace stereocell::objects {
namespace {

// A random-texture pair: the right image the left shifted by `shift` px.
std::pair<cv::Mat, cv::Mat> ShiftedPair(cv::Size size,
                                        int shift,
                                        unsigned seed) {
  cv::Mat noise(size.height, size.width + shift, CV_8U);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(noise, noise, {5, 5}, 1.2);
  const cv::Mat left = noise(cv::Rect(0, 0, size.width, size.height)).clone();
  const cv::Mat right =
      noise(cv::Rect(shift, 0, size.width, size.height)).clone();
  return {left, right};
}

bool SameMaps(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y) {
    for (int x = 0; x < a.cols; ++x) {
      const float p = a.at<float>(y, x), q = b.at<float>(y, x);
      if (!(p == q || (std::isnan(p) && std::isnan(q)))) return false;
    }
  }
  return true;
}

TEST(MatcherCache, TheKeptMatcherGivesTheMapsOfFreshOnes) {
  stereo::MatcherSpec spec;
  spec.range = {0, 48};
  MatcherCache cache;
  stereo::Matcher* first = &cache.Get(spec);
  // Pairs of two sizes and shifts, in turn: each map equals a fresh
  // matcher's, the matcher itself kept while the spec is the same.
  for (const auto& [size, shift] : std::vector<std::pair<cv::Size, int>>{
           {{161, 97}, 9}, {{240, 131}, 23}, {{161, 97}, 17}}) {
    const auto [l, r] = ShiftedPair(size, shift, 7);
    const cv::Mat kept = ComputeStageDisparity(l, r, spec, &cache);
    const cv::Mat fresh = ComputeStageDisparity(l, r, spec);
    EXPECT_TRUE(SameMaps(kept, fresh)) << size << " " << shift;
    // And it measured the shift (away from the borders).
    EXPECT_NEAR(kept.at<float>(size.height / 2, size.width - 20), shift, 0.5);
    EXPECT_EQ(&cache.Get(spec), first);
  }
  // Another spec: another matcher.
  stereo::MatcherSpec other = spec;
  other.range = {0, 64};
  EXPECT_NE(&cache.Get(other), first);
}

TEST(DisparityOverTops, TheTopsRowsAsAWholeImageMatchGivesThem) {
  // A 301 x 401 pair, two tops spanning rows 150-200 and 170-230: the
  // rows 102 to 278 (48 above and below, inclusive) matched, NaN elsewhere, and
  // the tops' own rows as a match of the whole pair gives them.
  const auto [l, r] = ShiftedPair({301, 401}, 13, 3);
  stereo::MatcherSpec spec;
  spec.range = {0, 32};
  Detection a, b;
  a.blob_outline = {{40, 150}, {90, 150}, {90, 200}, {40, 200}};
  b.outline = {{200, 170}, {260, 170}, {260, 230}, {200, 230}};
  const cv::Mat tops = DisparityOverTops(l, r, {a, b}, spec);
  const cv::Mat whole = ComputeStageDisparity(l, r, spec);
  ASSERT_EQ(tops.size(), l.size());
  int outside = 0, inside = 0, same = 0;
  for (int y = 0; y < tops.rows; ++y) {
    for (int x = 40; x < tops.cols; ++x) {
      const float t = tops.at<float>(y, x), w = whole.at<float>(y, x);
      if (y < 102 || y > 278) {
        outside += !std::isnan(t);
      } else if (y >= 150 && y < 230 && !std::isnan(w)) {
        ++inside;
        same += std::abs(t - w) < 0.25f;
      }
    }
  }
  EXPECT_EQ(outside, 0);
  EXPECT_GT(inside, 15000);
  EXPECT_GE(same, 0.99 * inside) << same << " of " << inside;
  // No tops: nothing matched.
  const cv::Mat none = DisparityOverTops(l, r, {}, spec);
  EXPECT_EQ(cv::countNonZero(none == none), 0);
}

}  // namespace
}  // namespace stereocell::objects

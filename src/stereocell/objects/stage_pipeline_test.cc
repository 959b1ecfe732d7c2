// The stage's dense disparity with its matcher kept between calls (the
// live cell) against one made for each call: the same maps, bit for bit.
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

}  // namespace
}  // namespace stereocell::objects

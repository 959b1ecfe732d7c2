#include "stereocell/stereo/matcher.h"

#include "stereocell/core/error.h"
#include "stereocell/eval/disparity_metrics.h"
#include "stereocell/io/pfm.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tests/testing/testing.h"
#include <cmath>
#include <filesystem>
#include <fstream>

namespace stereocell::stereo {
namespace {

// A textured pair with a known disparity: a background at 6 px and a
// square at 14 px (right(x) = left(x + d)), colour.
struct KnownPair {
  cv::Mat left, right, truth;
};

KnownPair MakePair() {
  const int w = 257, h = 161;
  cv::Mat texture(h, w + 64, CV_8UC3);
  cv::RNG rng(21);
  rng.fill(texture, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(texture, texture, cv::Size(3, 3), 0.7);
  cv::Mat square(60, 60, CV_8UC3);
  rng.fill(square, cv::RNG::UNIFORM, 0, 256);
  KnownPair p;
  p.left = texture(cv::Rect(32, 0, w, h)).clone();
  p.right = texture(cv::Rect(32 + 6, 0, w, h)).clone();
  square.copyTo(p.left(cv::Rect(120, 50, 60, 60)));
  square.copyTo(p.right(cv::Rect(120 - 14, 50, 60, 60)));
  p.truth = cv::Mat(h, w, CV_32F, cv::Scalar(6.0f));
  p.truth(cv::Rect(120, 50, 60, 60)).setTo(14.0f);
  // Unknown where the right camera sees something else: the band the
  // square hides and the left border without a right pixel.
  p.truth(cv::Rect(120 - 8, 50, 8, 60)).setTo(NAN);
  p.truth(cv::Rect(0, 0, 16, h)).setTo(NAN);
  return p;
}

TEST(Matcher, EveryMatcherFindsAKnownDisparity) {
  const KnownPair p = MakePair();
  for (const std::string& name : MatcherNames()) {
    MatcherSpec spec;
    spec.name = name;
    spec.range = {0, 32};
    const cv::Mat d = MakeMatcher(spec)->Compute(p.left, p.right);
    ASSERT_EQ(d.type(), CV_32FC1) << name;
    ASSERT_EQ(d.size(), p.left.size()) << name;
    const auto s = eval::ScoreDisparity(d, p.truth, cv::Mat(), 1.0);
    RecordProperty(name + "_bad1_valid_pct", std::to_string(s.bad_valid_pct));
    // Block matching leaves holes; what it gives must still be right.
    EXPECT_LT(s.bad_valid_pct, 3.0) << name;
    EXPECT_GT(s.coverage_pct, name == "opencv-bm" ? 60.0 : 85.0) << name;
  }
}

TEST(Matcher, WlsFillsAndStaysRight) {
  const KnownPair p = MakePair();
  MatcherSpec spec;
  spec.name = "opencv-sgbm3way-tuned";
  spec.range = {0, 32};
  spec.wls = true;
  const cv::Mat d = MakeMatcher(spec)->Compute(p.left, p.right);
  const auto s = eval::ScoreDisparity(d, p.truth, cv::Mat(), 1.0);
  // The filter's own border (its ROI) stays empty.
  EXPECT_GT(s.coverage_pct, 95.0);
  EXPECT_LT(s.bad_valid_pct, 5.0);
  spec.wls = false;
  const cv::Mat plain = MakeMatcher(spec)->Compute(p.left, p.right);
  EXPECT_GT(cv::norm(d, plain, cv::NORM_L1, (d == d) & (plain == plain)), 0.0)
      << "the filter changed nothing";
}

TEST(Matcher, SettingsOverrideDefaultsAndRoundTrip) {
  const KnownPair p = MakePair();
  MatcherSpec spec;
  spec.name = "sgm";
  spec.range = {0, 32};
  const nlohmann::json defaults = MatcherSettings(spec);
  EXPECT_EQ(defaults["paths"], 8);
  EXPECT_EQ(defaults["fill_method"], "eight-directions");
  // All the settings written out and read back give the same map.
  MatcherSpec explicit_spec = spec;
  explicit_spec.settings = defaults;
  const cv::Mat a = MakeMatcher(spec)->Compute(p.left, p.right);
  const cv::Mat b = MakeMatcher(explicit_spec)->Compute(p.left, p.right);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  // One override changes the result: no fill leaves NaN holes.
  explicit_spec.settings["fill_holes"] = false;
  explicit_spec.settings["median_size"] = 0;
  const cv::Mat holes = MakeMatcher(explicit_spec)->Compute(p.left, p.right);
  EXPECT_LT(cv::countNonZero(holes == holes), cv::countNonZero(a == a));
  EXPECT_EQ(MatcherSettings(explicit_spec)["fill_holes"], false);
}

// sgm's confidence is 0 exactly where it did not measure (what the fill
// would otherwise cover) and positive where it did; OpenCV's is the valid
// mask.
TEST(Matcher, ConfidenceMarksWhatWasMeasured) {
  const KnownPair p = MakePair();
  MatcherSpec spec;
  spec.range = {0, 32};
  cv::Mat confidence;
  const cv::Mat filled =
      MakeMatcher(spec)->Compute(p.left, p.right, &confidence);
  ASSERT_EQ(confidence.type(), CV_8UC1);
  ASSERT_EQ(confidence.size(), filled.size());
  spec.settings = {{"fill_holes", false}, {"median_size", 0}};
  const cv::Mat measured = MakeMatcher(spec)->Compute(p.left, p.right);
  // (OpenCV's `m != m` is 0 at NaN; `~(m == m)` marks NaN.)
  EXPECT_EQ(cv::countNonZero((confidence == 0) != ~(measured == measured)), 0);
  EXPECT_EQ(cv::countNonZero(~(filled == filled)), 0);
  EXPECT_GT(cv::countNonZero(confidence == 0), 0);  // the occlusion band
  spec.name = "opencv-sgbm3way";
  spec.settings = nlohmann::json::object();
  const cv::Mat cv_map =
      MakeMatcher(spec)->Compute(p.left, p.right, &confidence);
  EXPECT_EQ(cv::countNonZero(confidence != (cv_map == cv_map)), 0);
  spec.wls = true;
  const cv::Mat wls = MakeMatcher(spec)->Compute(p.left, p.right, &confidence);
  EXPECT_EQ(confidence.type(), CV_8UC1);
  EXPECT_GT(cv::countNonZero(confidence > 0), confidence.total() / 2);
  EXPECT_EQ(cv::countNonZero((confidence > 0) & ~(wls == wls)), 0);
}

TEST(Matcher, RejectsWhatItDoesNotKnow) {
  MatcherSpec spec;
  spec.name = "opencv-magic";
  EXPECT_THROW(MakeMatcher(spec), InvalidConfiguration);
  spec.name = "sgm";
  spec.settings = {{"p3", 1}};
  try {
    MakeMatcher(spec);
    FAIL() << "accepted an unknown setting";
  } catch (const InvalidConfiguration& e) {
    EXPECT_NE(std::string(e.what()).find("'p3'"), std::string::npos)
        << e.what();
  }
  spec.settings = {{"p1", "ten"}};
  EXPECT_THROW(MakeMatcher(spec), InvalidConfiguration);
  spec.settings = {{"paths", 6}};  // Check(): 4 or 8
  EXPECT_THROW(MakeMatcher(spec), InvalidConfiguration);
  spec.settings = nlohmann::json::object();
  spec.wls = true;  // not for sgm
  EXPECT_THROW(MakeMatcher(spec), InvalidConfiguration);
  MatcherSpec cv_spec;
  cv_spec.name = "opencv-sgbm3way";
  cv_spec.range = {0, 40};  // OpenCV: a multiple of 16
  EXPECT_THROW(MakeMatcher(cv_spec), InvalidConfiguration);
  cv_spec.range = {0, 48};
  cv_spec.settings = {{"mode", "hh9"}};
  EXPECT_THROW(MakeMatcher(cv_spec), InvalidConfiguration);
}

TEST(Matcher, ConfigFileRoundTripAndErrorsNameTheFile) {
  testing::TempDir dir;
  MatcherSpec spec;
  spec.name = "opencv-sgbm3way";
  spec.range = {4, 64};
  spec.wls = true;
  spec.settings = {{"block_size", 7}, {"mode", "hh4"}};
  {
    std::ofstream out(dir / "m.json");
    out << MatcherSpecToJson(spec).dump(2);
  }
  const MatcherSpec back = ReadMatcherConfig(dir / "m.json");
  EXPECT_EQ(back.name, spec.name);
  EXPECT_EQ(back.range.min_disparity, 4);
  EXPECT_EQ(back.range.num_disparities, 64);
  EXPECT_TRUE(back.wls);
  EXPECT_EQ(back.settings, spec.settings);
  EXPECT_EQ(MatcherSettings(back)["block_size"], 7);
  {
    std::ofstream out(dir / "bad.json");
    out << "{\"matcher\": \"sgm\", ";
  }
  try {
    ReadMatcherConfig(dir / "bad.json");
    FAIL() << "accepted truncated JSON";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos);
  }
  {
    std::ofstream out(dir / "key.json");
    out << "{\"matcher\": \"sgm\", \"num_disparity\": 64}";
  }
  EXPECT_THROW(ReadMatcherConfig(dir / "key.json"), InvalidInput);
}

// Ours against OpenCV's default on a real scene: the acceptance ratio of
// the benchmark (<= 0.55 x the default's dense bad-2) on one scene.
TEST(Matcher, SgmBeatsOpenCvDefaultOnTeddy) {
  STEREOCELL_REQUIRE_DATA(dir, "middlebury/eval3-trainingQ/Teddy");
  const cv::Mat left = cv::imread(dir + "/im0.png");
  const cv::Mat right = cv::imread(dir + "/im1.png");
  const cv::Mat truth = io::ReadPfm(dir + "/disp0GT.pfm");
  const cv::Mat mask =
      cv::imread(dir + "/mask0nocc.png", cv::IMREAD_GRAYSCALE) == 255;
  MatcherSpec spec;
  spec.range = {0, 64};
  spec.name = "sgm";
  const auto ours = eval::ScoreDisparity(
      MakeMatcher(spec)->Compute(left, right), truth, mask, 2.0);
  spec.name = "opencv-sgbm3way";
  const auto theirs = eval::ScoreDisparity(
      MakeMatcher(spec)->Compute(left, right), truth, mask, 2.0);
  RecordProperty("sgm_bad2_pct", std::to_string(ours.bad_pct));
  // Its confident pixels are more often right than all of them.
  spec.name = "sgm";
  cv::Mat confidence;
  const cv::Mat d = MakeMatcher(spec)->Compute(left, right, &confidence);
  const auto sure =
      eval::ScoreDisparity(d, truth, mask & (confidence >= 64), 2.0);
  RecordProperty("sgm_confident_bad2_pct", std::to_string(sure.bad_pct));
  EXPECT_LT(sure.bad_pct, 0.5 * ours.bad_pct);
  EXPECT_GT(sure.evaluated, 0.3 * cv::countNonZero(mask));
  RecordProperty("opencv_bad2_pct", std::to_string(theirs.bad_pct));
  EXPECT_LE(ours.bad_pct, 0.55 * theirs.bad_pct);
}

}  // namespace
}  // namespace stereocell::stereo

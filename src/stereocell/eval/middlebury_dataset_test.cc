#include "stereocell/eval/middlebury_dataset.h"

#include "stereocell/core/error.h"
#include "stereocell/eval/disparity_metrics.h"
#include "stereocell/stereo/opencv_matcher.h"

#include <gtest/gtest.h>

#include "tests/testing/testing.h"
#include <cmath>
#include <filesystem>
#include <map>

namespace stereocell::eval {
namespace {

double MaxTruth(const cv::Mat& truth) {
  double m = 0;
  for (int y = 0; y < truth.rows; ++y)
    for (int x = 0; x < truth.cols; ++x)
      if (std::isfinite(truth.at<float>(y, x)))
        m = std::max<double>(m, truth.at<float>(y, x));
  return m;
}

TEST(MiddleburyDataset, FindsEveryScenePerLayout) {
  STEREOCELL_REQUIRE_DATA(root, "middlebury");
  std::map<std::string, int> per_layout;
  for (const auto& dir : FindScenes(root)) ++per_layout[SceneLayout(dir)];
  // As listed in the data README.
  EXPECT_EQ(per_layout["eval3"], 9);
  EXPECT_EQ(per_layout["2006"], 10);
  EXPECT_EQ(per_layout["2003"], 2);
  EXPECT_EQ(per_layout["2001"], 2);
}

// Each layout's scale factor: the truth, matched by an independent matcher
// (OpenCV SGBM), agrees on most pixels; a wrong scale or a flipped row
// order would not.
TEST(MiddleburyDataset, ScaleFactorsAndRowOrderAgreeWithAMatcher) {
  STEREOCELL_REQUIRE_DATA(root, "middlebury");
  for (const char* scene_dir : {"eval3-trainingQ/Teddy",
                                "2006-thirdsize/Aloe",
                                "2003-quartersize/Cones",
                                "2001/Tsukuba",
                                "2001/Venus"}) {
    const StereoScene scene = LoadScene(root + "/" + scene_dir);
    ASSERT_GT(cv::countNonZero(scene.mask), scene.truth.total() / 2)
        << scene_dir;
    EXPECT_LT(MaxTruth(scene.truth), scene.num_disparities) << scene_dir;
    EXPECT_EQ(scene.num_disparities % 16, 0);
    stereo::OpenCvSgbmOptions options;
    options.range.num_disparities = scene.num_disparities;
    const cv::Mat d =
        stereo::ComputeOpenCvSgbm(options, scene.left, scene.right);
    const DisparityScore right =
        ScoreDisparity(d, scene.truth, scene.mask, 2.0);
    cv::Mat flipped;
    cv::flip(scene.truth, flipped, 0);
    const DisparityScore upside_down =
        ScoreDisparity(d, flipped, scene.mask, 2.0);
    EXPECT_LT(right.bad_valid_pct, 20.0) << scene_dir;
    EXPECT_GT(upside_down.bad_valid_pct, 2 * right.bad_valid_pct) << scene_dir;
  }
}

TEST(MiddleburyDataset, StatedFigures) {
  STEREOCELL_REQUIRE_DATA(root, "middlebury");
  // 2001 Tsukuba: truedisp / 16 tops out at 14 px (224 / 16).
  EXPECT_FLOAT_EQ(MaxTruth(LoadScene(root + "/2001/Tsukuba").truth), 14.0f);
  // 2003 Teddy quarter size: disp2 / 4, largest 211 / 4.
  EXPECT_FLOAT_EQ(MaxTruth(LoadScene(root + "/2003-quartersize/Teddy").truth),
                  52.75f);
  // eval3 Teddy: ndisp 64 from calib.txt.
  EXPECT_EQ(LoadScene(root + "/eval3-trainingQ/Teddy").num_disparities, 64);
  EXPECT_THROW(LoadScene(root), InvalidInput);
}

}  // namespace
}  // namespace stereocell::eval

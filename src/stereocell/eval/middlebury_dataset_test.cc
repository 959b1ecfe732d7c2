#include "stereocell/eval/middlebury_dataset.h"

#include "stereocell/core/error.h"
#include "stereocell/eval/disparity_metrics.h"
#include "stereocell/stereo/opencv_matcher.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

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

// Copies `files` (from -> to) of `from_dir` into `to_dir`, re-encoding
// where the extension changes (imL.png -> scene1.row3.col3.ppm).
void CopyAs(const std::string& from_dir,
            const std::string& to_dir,
            const std::vector<std::pair<std::string, std::string>>& files) {
  std::filesystem::create_directories(to_dir);
  for (const auto& [from, to] : files) {
    const std::string src = from_dir + "/" + from, dst = to_dir + "/" + to;
    if (std::filesystem::path(from).extension() ==
        std::filesystem::path(to).extension()) {
      std::filesystem::copy_file(src, dst);
    } else {
      ASSERT_TRUE(cv::imwrite(dst, cv::imread(src, cv::IMREAD_UNCHANGED)))
          << dst;
    }
  }
}

void ExpectSameScene(const StereoScene& a, const StereoScene& b) {
  EXPECT_EQ(a.layout, b.layout);
  EXPECT_EQ(a.num_disparities, b.num_disparities);
  EXPECT_EQ(cv::norm(a.left, b.left, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(a.right, b.right, cv::NORM_INF), 0);
  EXPECT_EQ(cv::countNonZero(a.mask != b.mask), 0);
  cv::Mat ta = a.truth.clone(), tb = b.truth.clone();
  cv::patchNaNs(ta, -1);
  cv::patchNaNs(tb, -1);
  EXPECT_EQ(cv::norm(ta, tb, cv::NORM_INF), 0);
}

// The file names Middlebury published each set with: the same scene read
// from them as from the copies in ../shared/data.
TEST(MiddleburyDataset, ReadsThePublishedLayouts) {
  STEREOCELL_REQUIRE_DATA(root, "middlebury");
  testing::TempDir tmp;
  // 2001 Venus as released: views 2 and 6, disparity x 8.
  CopyAs(root + "/2001/Venus",
         tmp / "Venus",
         {{"im2.ppm", "im2.ppm"},
          {"im6.ppm", "im6.ppm"},
          {"disp2.pgm", "disp2.pgm"},
          {"disp6.pgm", "disp6.pgm"},
          {"venus_mask_nonocc.bmp", "venus_mask_nonocc.bmp"}});
  ExpectSameScene(LoadScene(tmp / "Venus"), LoadScene(root + "/2001/Venus"));
  EXPECT_EQ(SceneLayout(tmp / "Venus"), "2001");
  // 2001 Tsukuba as released.
  CopyAs(root + "/2001/Tsukuba",
         tmp / "tsukuba",
         {{"imL.png", "scene1.row3.col3.ppm"},
          {"imR.png", "scene1.row3.col4.ppm"},
          {"truedisp.pgm", "truedisp.row3.col3.pgm"},
          {"nonocc.png", "nonocc.png"}});
  ExpectSameScene(LoadScene(tmp / "tsukuba"),
                  LoadScene(root + "/2001/Tsukuba"));
  // 2003 Cones, quarter size, PNG and PPM releases: disp2 / 4 by its width.
  CopyAs(root + "/2003-quartersize/Cones",
         tmp / "cones-png",
         {{"imL.png", "im2.png"},
          {"imR.png", "im6.png"},
          {"disp2.png", "disp2.png"},
          {"cones_mask_nonocc.bmp", "cones_mask_nonocc.bmp"}});
  CopyAs(root + "/2003-quartersize/Cones",
         tmp / "cones-ppm",
         {{"imL.png", "im2.ppm"},
          {"imR.png", "im6.ppm"},
          {"disp2.png", "disp2.pgm"},
          {"cones_mask_nonocc.bmp", "cones_mask_nonocc.bmp"}});
  const StereoScene cones = LoadScene(root + "/2003-quartersize/Cones");
  ExpectSameScene(LoadScene(tmp / "cones-png"), cones);
  ExpectSameScene(LoadScene(tmp / "cones-ppm"), cones);
  // 2014 full datasets: disp0.pfm beside calib.txt.
  CopyAs(root + "/eval3-trainingQ/Teddy",
         tmp / "Teddy-perfect",
         {{"im0.png", "im0.png"},
          {"im1.png", "im1.png"},
          {"disp0GT.pfm", "disp0.pfm"},
          {"calib.txt", "calib.txt"}});
  const StereoScene teddy = LoadScene(tmp / "Teddy-perfect");
  EXPECT_EQ(teddy.layout, "2014");
  EXPECT_EQ(teddy.num_disparities, 64);
  EXPECT_GT(teddy.focal_px, 0);
  // No occlusion mask in that release: every known pixel is scored.
  EXPECT_EQ(cv::countNonZero(teddy.mask),
            cv::countNonZero(teddy.truth == teddy.truth));
  const auto found = FindScenes(tmp.path());
  EXPECT_EQ(found.size(), 5u);
}

// A folder with part of a layout is named with the files it misses.
TEST(MiddleburyDataset, AnIncompleteFolderNamesWhatItMisses) {
  STEREOCELL_REQUIRE_DATA(root, "middlebury");
  testing::TempDir tmp;
  CopyAs(root + "/2001/Venus",
         tmp / "Venus",
         {{"im2.ppm", "im2.ppm"}, {"im6.ppm", "im6.ppm"}});
  EXPECT_EQ(SceneLayout(tmp / "Venus"), "");
  EXPECT_TRUE(FindScenes(tmp.path()).empty());
  const auto incomplete = FindIncompleteScenes(tmp.path());
  ASSERT_EQ(incomplete.size(), 1u);
  EXPECT_NE(incomplete[0].find("not disp2.pgm"), std::string::npos)
      << incomplete[0];
  try {
    LoadScene(tmp / "Venus");
    FAIL() << "loaded an incomplete scene";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("disp2.pgm"), std::string::npos)
        << e.what();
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

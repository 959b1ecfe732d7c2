#include "stereocell/rectify/rectification.h"

#include "stereocell/calib/image_pairs.h"
#include "stereocell/calib/stereo_calibration.h"
#include "stereocell/core/error.h"
#include "stereocell/rectify/epipolar_check.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tests/testing/testing.h"
#include <filesystem>
#include <random>

namespace stereocell::rectify {
namespace {

StereoRig KnownRig() {
  StereoRig rig;
  rig.image_size = {640, 480};
  rig.left.camera_matrix = {520.0, 0, 318.0, 0, 521.0, 243.0, 0, 0, 1};
  rig.left.distortion =
      (cv::Mat_<double>(1, 5) << -0.28, 0.09, 0.001, -0.0005, -0.01);
  rig.right.camera_matrix = {515.0, 0, 325.0, 0, 516.0, 236.0, 0, 0, 1};
  rig.right.distortion =
      (cv::Mat_<double>(1, 5) << -0.25, 0.07, -0.0008, 0.0004, 0.0);
  cv::Rodrigues(cv::Vec3d(0.02, -0.015, 0.01), rig.right_from_left_rotation);
  rig.right_from_left_translation_mm = {-60.0, 0.7, -0.9};
  return rig;
}

TEST(Rectification, ProjectedPointsLandOnOneRowWithTheTrueDepth) {
  const StereoRig rig = WithRectification(RectifyOptions{}, KnownRig());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(-1, 1);
  std::vector<cv::Point3d> points;
  for (int i = 0; i < 200; ++i) {
    const double z = 600 + 200 * uni(rng);
    points.emplace_back(0.3 * z * uni(rng), 0.2 * z * uni(rng), z);
  }
  std::vector<cv::Point2d> left_d, right_d;
  cv::projectPoints(points,
                    cv::Vec3d(),
                    cv::Vec3d(),
                    rig.left.camera_matrix,
                    rig.left.distortion,
                    left_d);
  cv::Vec3d rvec;
  cv::Rodrigues(rig.right_from_left_rotation, rvec);
  cv::projectPoints(points,
                    rvec,
                    rig.right_from_left_translation_mm,
                    rig.right.camera_matrix,
                    rig.right.distortion,
                    right_d);
  std::vector<cv::Point2f> lf(left_d.begin(), left_d.end()),
      rf(right_d.begin(), right_d.end());
  const auto l = RectifyPoints(rig, Side::kLeft, lf);
  const auto r = RectifyPoints(rig, Side::kRight, rf);
  const VerticalDisparity vd = VerticalDisparityOf(l, r, "synthetic");
  EXPECT_LT(vd.max_abs_px, 0.01);
  const cv::Matx44d& q = rig.rectification.disparity_to_depth;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double d = l[i].x - r[i].x;
    ASSERT_GT(d, 0);
    const cv::Vec4d h = q * cv::Vec4d(l[i].x, l[i].y, d, 1);
    // Depth along the rectified left axis equals the distance of the point
    // to the baseline-parallel image plane: compare in the rectified frame.
    const cv::Vec3d in_rect =
        rig.rectification.rect_left_from_left * cv::Vec3d(points[i]);
    EXPECT_NEAR(h[2] / h[3], in_rect[2], 0.05) << i;
    EXPECT_NEAR(h[0] / h[3], in_rect[0], 0.05) << i;
  }
}

TEST(Rectification, MapsInvertThePointTransform) {
  const StereoRig rig = WithRectification(RectifyOptions{}, KnownRig());
  const RectifyMaps maps = BuildRectifyMaps(rig);
  std::vector<cv::Point2f> source;
  for (float y = 60; y < 420; y += 37)
    for (float x = 80; x < 560; x += 41) source.emplace_back(x, y);
  const auto rect = RectifyPoints(rig, Side::kLeft, source);
  for (std::size_t i = 0; i < source.size(); ++i) {
    const cv::Point2f p = rect[i];
    // Bilinear lookup of the map at the rectified position.
    cv::Mat mx, my;
    cv::getRectSubPix(maps.left_x, {1, 1}, p, mx);
    cv::getRectSubPix(maps.left_y, {1, 1}, p, my);
    EXPECT_NEAR(mx.at<float>(0), source[i].x, 0.02);
    EXPECT_NEAR(my.at<float>(0), source[i].y, 0.02);
  }
}

TEST(Rectification, SizeMismatchIsBadInput) {
  const StereoRig rig = WithRectification(RectifyOptions{}, KnownRig());
  const RectifyMaps maps = BuildRectifyMaps(rig);
  const cv::Mat a(480, 640, CV_8U, cv::Scalar(0)), b(481, 640, CV_8U);
  EXPECT_THROW(RectifyPair(maps, a, b, "l.png", "r.png"), InvalidInput);
  const cv::Mat c(240, 320, CV_8U);
  EXPECT_THROW(RectifyPair(maps, c, c, "l.png", "r.png"), InvalidInput);
  RectifyOptions bad;
  bad.alpha = 2;
  EXPECT_THROW(WithRectification(bad, KnownRig()), InvalidArgument);
}

TEST(Rectification, TopDownRigCornersShareRowsAfterRectification) {
  STEREOCELL_REQUIRE_DATA(dir, "topdown-box-rig");
  calib::CalibOptions options;
  options.board = calib::ParseBoardSize("8x5", 15.0);
  options.quiet = true;
  options.estimate_uncertainty = false;
  const auto pairs =
      calib::LoadImagePairs(dir + "/left*.png", dir + "/right*.png", true);
  calib::CalibSummary summary;
  const StereoRig rig = WithRectification(
      RectifyOptions{}, calib::CalibrateStereo(options, pairs, &summary));
  ASSERT_TRUE(summary.usable) << summary.message;
  const RectifyMaps maps = BuildRectifyMaps(rig);
  int pairs_checked = 0, remapped_checked = 0;
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    if (!summary.views[p].used) continue;
    // The detected corners, moved through the rectification.
    for (auto detector : {calib::Detector::kClassic}) {
      auto l = calib::DetectBoard(pairs[p].left, options.board, detector);
      auto r = calib::DetectBoard(pairs[p].right, options.board, detector);
      if (!l || !r) continue;
      if ((l->back() - l->front()).dot(r->back() - r->front()) < 0) {
        std::reverse(r->begin(), r->end());
      }
      const VerticalDisparity vd =
          VerticalDisparityOf(RectifyPoints(rig, Side::kLeft, *l),
                              RectifyPoints(rig, Side::kRight, *r),
                              "chessboard");
      EXPECT_LE(vd.mean_abs_px, 0.2) << pairs[p].left_name;
      ++pairs_checked;
    }
    // And re-detected in the remapped images.
    const RectifiedPair rect = RectifyPair(maps, pairs[p].left, pairs[p].right);
    const VerticalDisparity vd =
        MeasureVerticalDisparity(rect.left, rect.right, options.board);
    if (vd.method == "chessboard") {
      EXPECT_LE(vd.mean_abs_px, 0.2) << pairs[p].left_name;
      ++remapped_checked;
    }
  }
  EXPECT_GE(pairs_checked, summary.pairs_used);
  EXPECT_GE(remapped_checked, summary.pairs_used * 3 / 4);
}

TEST(Rectification, FeatureCheckSeesAVerticalShift) {
  STEREOCELL_REQUIRE_DATA(dir, "middlebury/eval3-trainingQ/Teddy");
  const cv::Mat left = cv::imread(dir + "/im0.png");
  const cv::Mat right = cv::imread(dir + "/im1.png");
  const VerticalDisparity aligned =
      MeasureVerticalDisparity(left, right, std::nullopt);
  ASSERT_EQ(aligned.method, "features");
  EXPECT_GT(aligned.matches, 100);
  EXPECT_LT(aligned.median_abs_px, 1.0);
  // Shift the right image down by 3 rows: the check must see it.
  cv::Mat shifted;
  const cv::Matx23d shift(1, 0, 0, 0, 1, 3);
  cv::warpAffine(right, shifted, shift, right.size());
  const VerticalDisparity moved =
      MeasureVerticalDisparity(left, shifted, std::nullopt);
  EXPECT_NEAR(moved.median_abs_px, 3.0, 0.6);
}

}  // namespace
}  // namespace stereocell::rectify

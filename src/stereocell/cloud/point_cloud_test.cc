#include "stereocell/cloud/point_cloud.h"

#include "stereocell/io/file_util.h"
#include "stereocell/io/middlebury_calib.h"
#include "stereocell/io/pfm.h"
#include "stereocell/rectify/rectification.h"
#include "stereocell/synth/render.h"
#include "stereocell/synth/stage.h"

#include <gtest/gtest.h>

#include "tests/testing/testing.h"
#include <cmath>
#include <cstring>
#include <filesystem>

namespace stereocell::cloud {
namespace {

TEST(Reproject, MiddleburyGroundTruthGivesTheDepthFormula) {
  STEREOCELL_REQUIRE_DATA(dir, "middlebury/eval3-trainingQ/Motorcycle");
  const io::MiddleburyCalib calib = io::ReadMiddleburyCalib(dir + "/calib.txt");
  const StereoRig rig = io::MiddleburyRig(calib);
  cv::Mat gt = io::ReadPfm(dir + "/disp0GT.pfm");
  const OrganizedCloud cloud =
      Reproject(gt, rig.rectification.disparity_to_depth, cv::Mat());
  const double f = calib.cam0(0, 0), b = calib.baseline_mm;
  int checked = 0;
  for (int y = 0; y < gt.rows; y += 3) {
    for (int x = 0; x < gt.cols; x += 3) {
      const float d = gt.at<float>(y, x);
      const cv::Vec3f p = cloud.points.at<cv::Vec3f>(y, x);
      if (!std::isfinite(d)) {
        ASSERT_TRUE(std::isnan(p[2]));  // invalid never becomes a point
        continue;
      }
      const double z = f * b / (d + calib.doffs_px);
      ASSERT_NEAR(p[2], z, 1e-4 * z);
      ASSERT_NEAR(p[0], (x - calib.cam0(0, 2)) * z / f, 1e-3 * z / f + 1e-3);
      ++checked;
    }
  }
  EXPECT_GT(checked, 10000);
}

TEST(Flatten, KeepsFinitePointsInPixelOrderWithRgbColours) {
  cv::Mat points(2, 3, CV_32FC3, cv::Scalar(NAN, NAN, NAN));
  points.at<cv::Vec3f>(0, 1) = {1.5f, -2.0f, 650.25f};
  points.at<cv::Vec3f>(1, 0) = {7.0f, 8.0f, 900.0f};
  points.at<cv::Vec3f>(1, 2) = {-3.0f, 4.0f, 700.0f};
  OrganizedCloud cloud;
  cloud.points = points;
  cloud.colours = cv::Mat(2, 3, CV_8UC3, cv::Scalar(10, 20, 30));  // BGR
  const PointSet flat = Flatten(cloud);
  ASSERT_EQ(flat.size(), 3u);
  EXPECT_EQ(flat.points[0], cv::Point3f(1.5f, -2.0f, 650.25f));
  EXPECT_EQ(flat.points[2], cv::Point3f(-3.0f, 4.0f, 700.0f));
  EXPECT_EQ(flat.colours[1], cv::Vec3b(30, 20, 10));  // RGB
  cv::Mat keep(2, 3, CV_8U, cv::Scalar(255));
  keep.at<uchar>(1, 0) = 0;
  const PointSet kept = Flatten(cloud, keep);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_EQ(kept.points[1], cv::Point3f(-3.0f, 4.0f, 700.0f));
}

// A rendered stage: the cloud from its true disparity has the true depth.
TEST(Reproject, RenderedStageGroundTruthGivesTheTrueDepth) {
  synth::SynthRigOptions rig_options;
  rig_options.image_size = {640, 480};
  rig_options.focal_px = 525;  // as the SGM stage test
  const synth::SynthRig rig = synth::RandomRig(rig_options, 5);
  const synth::Scene scene = synth::RandomStage({}, rig, 5);
  const StereoRig rectified = rectify::WithRectification({}, rig.rig);
  const auto truth = synth::RenderRectifiedTruth(scene, rectified, rig);
  const OrganizedCloud cloud = Reproject(
      truth.disparity, rectified.rectification.disparity_to_depth, cv::Mat());
  int checked = 0;
  double worst = 0;
  for (int y = 0; y < truth.depth.rows; ++y) {
    for (int x = 0; x < truth.depth.cols; ++x) {
      const float z = truth.depth.at<float>(y, x);
      const float d = truth.disparity.at<float>(y, x);
      if (!std::isfinite(z) || !std::isfinite(d) || d <= 0) continue;
      worst = std::max(
          worst,
          std::abs(static_cast<double>(cloud.points.at<cv::Vec3f>(y, x)[2]) -
                   z));
      ++checked;
    }
  }
  RecordProperty("worst_depth_error_mm", std::to_string(worst));
  EXPECT_GT(checked, 100000);
  EXPECT_LT(worst, 0.1);
}

}  // namespace
}  // namespace stereocell::cloud

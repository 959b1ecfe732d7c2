#include "stereocell/cloud/point_cloud.h"

#include "stereocell/io/file_util.h"
#include "stereocell/io/middlebury_calib.h"
#include "stereocell/io/pfm.h"
#include "stereocell/io/ply.h"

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

TEST(WritePly, HeaderCountAndRecordsReadBack) {
  testing::TempDir dir;
  cv::Mat points(2, 3, CV_32FC3, cv::Scalar(NAN, NAN, NAN));
  points.at<cv::Vec3f>(0, 1) = {1.5f, -2.0f, 650.25f};
  points.at<cv::Vec3f>(1, 2) = {-3.0f, 4.0f, 700.0f};
  cv::Mat colours(2, 3, CV_8UC3, cv::Scalar(10, 20, 30));  // BGR
  EXPECT_EQ(io::WritePlyPoints(dir / "c.ply", points, colours), 2);
  const std::string bytes = io::ReadFile(dir / "c.ply");
  const auto end = bytes.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  EXPECT_NE(bytes.find("element vertex 2\n"), std::string::npos);
  const std::string body = bytes.substr(end + 11);
  ASSERT_EQ(body.size(), 2u * 15);
  // Records in row-major order of the finite points: x y z r g b.
  const float expected[2][3] = {{1.5f, -2.0f, 650.25f}, {-3.0f, 4.0f, 700.0f}};
  for (int k = 0; k < 2; ++k) {
    float xyz[3];
    std::memcpy(xyz, body.data() + 15 * k, 12);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(xyz[i], expected[k][i]) << k;
    EXPECT_EQ(static_cast<unsigned char>(body[15 * k + 12]), 30);  // red
    EXPECT_EQ(static_cast<unsigned char>(body[15 * k + 13]), 20);  // green
    EXPECT_EQ(static_cast<unsigned char>(body[15 * k + 14]), 10);  // blue
  }
}

}  // namespace
}  // namespace stereocell::cloud

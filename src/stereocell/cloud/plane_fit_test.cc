#include "stereocell/cloud/plane_fit.h"

#include "stereocell/cloud/point_cloud.h"
#include "stereocell/core/error.h"
#include "stereocell/rectify/rectification.h"
#include "stereocell/stereo/sgm.h"
#include "stereocell/synth/render.h"
#include "stereocell/synth/stage.h"

#include <gtest/gtest.h>

#include <cmath>

namespace stereocell::cloud {
namespace {

double AngleDeg(const cv::Vec3d& a, const cv::Vec3d& b) {
  return std::acos(
             std::clamp(a.dot(b) / (cv::norm(a) * cv::norm(b)), -1.0, 1.0)) *
         180.0 / CV_PI;
}

// A tilted table 600 mm away, a wall with twice its points parallel to the
// optical axis, and clutter: the table is found, never the wall.
TEST(PlaneFit, FindsTheTableNotTheBiggerWall) {
  cv::RNG rng(3);
  const cv::Vec3d normal = cv::normalize(cv::Vec3d(0.05, -0.02, -1.0));
  const double offset = 600.0;  // n . X + 600 = 0
  PointSet cloud;
  for (int i = 0; i < 20000; ++i) {
    const double x = rng.uniform(-300.0, 300.0), y = rng.uniform(-200.0, 200.0);
    // Solve n . (x, y, z) + offset = 0 for z, then add 0.5 mm noise.
    const double z = -(offset + normal[0] * x + normal[1] * y) / normal[2];
    cloud.points.emplace_back(static_cast<float>(x),
                              static_cast<float>(y),
                              static_cast<float>(z + rng.gaussian(0.5)));
  }
  for (int i = 0; i < 40000; ++i) {  // the wall x = 280
    cloud.points.emplace_back(280.0f + static_cast<float>(rng.gaussian(0.5)),
                              static_cast<float>(rng.uniform(-200.0, 200.0)),
                              static_cast<float>(rng.uniform(300.0, 600.0)));
  }
  for (int i = 0; i < 5000; ++i) {
    cloud.points.emplace_back(static_cast<float>(rng.uniform(-300.0, 300.0)),
                              static_cast<float>(rng.uniform(-200.0, 200.0)),
                              static_cast<float>(rng.uniform(300.0, 590.0)));
  }
  const Plane plane = FitTablePlane(cloud, {});
  EXPECT_LT(AngleDeg(plane.normal, normal), 0.1);
  EXPECT_NEAR(plane.offset_mm, offset, 0.2);
  EXPECT_GT(plane.inliers, 19000u);
  EXPECT_LT(plane.inliers, 21500u);
  EXPECT_NEAR(plane.rms_mm, 0.5, 0.1);
}

TEST(PlaneFit, DegenerateCloudsEndWithAClearError) {
  EXPECT_THROW(FitTablePlane(PointSet(), {}), InvalidInput);
  PointSet same;
  same.points.assign(100000, cv::Point3f(1, 2, 600));
  EXPECT_THROW(FitTablePlane(same, {}), NotConverged);
  PointSet line;
  for (int i = 0; i < 1000; ++i) line.points.emplace_back(i * 0.1f, 0, 600);
  EXPECT_THROW(FitTablePlane(line, {}), NotConverged);
  PlaneFitOptions bad;
  bad.max_tilt_deg = 95;
  EXPECT_THROW(FitTablePlane(line, bad), InvalidConfiguration);
}

// The rendered work stage through our SGM: the fitted table plane is within
// 1 mm of the true distance and 0.2 degrees of the true normal.
TEST(PlaneFit, RenderedStageThroughOurMatcher) {
  synth::SynthRigOptions rig_options;
  rig_options.image_size = {640, 480};
  rig_options.focal_px = 525;
  const synth::SynthRig rig = synth::RandomRig(rig_options, 5);
  const synth::Scene scene = synth::RandomStage({}, rig, 5);
  const synth::StereoViews views = synth::RenderStereo(scene, rig, {}, 1);
  const StereoRig rectified = rectify::WithRectification({}, rig.rig);
  const auto rect = rectify::RectifyPair(rectify::BuildRectifyMaps(rectified),
                                         views.left.image,
                                         views.right.image);
  const double f = rectified.rectification.f_px();
  const double b = rectified.rectification.baseline_mm();
  stereo::SgmOptions sgm;
  sgm.range.num_disparities =
      16 * static_cast<int>(std::ceil(f * b / 450.0 / 16.0));
  cv::Mat confidence;
  const cv::Mat d =
      stereo::SgmMatcher(sgm).Compute(rect.left, rect.right, &confidence);
  const OrganizedCloud organized =
      Reproject(d, rectified.rectification.disparity_to_depth, rect.left);
  const PointSet cloud = Flatten(organized, confidence > 0);
  const Plane plane = FitTablePlane(cloud, {});
  // Truth: the table is z = 0 of the table frame; in the left camera
  // n = row 2 of table_from_left and offset = its translation's z; in the
  // rectified frame n turns with R1.
  const cv::Matx33d& r = rig.table_from_left_rotation;
  const cv::Vec3d n_left(r(2, 0), r(2, 1), r(2, 2));
  const cv::Vec3d n_true = rectified.rectification.rect_left_from_left * n_left;
  const double offset_true = rig.table_from_left_translation_mm[2];
  // The same fit on the true disparity: checks the truth's frame.
  const auto truth = synth::RenderRectifiedTruth(scene, rectified, rig);
  const Plane exact = FitTablePlane(
      Flatten(Reproject(truth.disparity,
                        rectified.rectification.disparity_to_depth,
                        rect.left)),
      {});
  EXPECT_LT(AngleDeg(exact.normal, n_true), 0.01);
  EXPECT_NEAR(exact.offset_mm, offset_true, 0.01);
  RecordProperty("normal_error_deg",
                 std::to_string(AngleDeg(plane.normal, n_true)));
  RecordProperty("distance_error_mm",
                 std::to_string(plane.offset_mm - offset_true));
  EXPECT_LT(AngleDeg(plane.normal, n_true), 0.2);
  EXPECT_NEAR(plane.offset_mm, offset_true, 1.0);
}

}  // namespace
}  // namespace stereocell::cloud

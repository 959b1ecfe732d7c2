#include "stereocell/synth/render.h"

#include "stereocell/calib/stereo_calibration.h"
#include "stereocell/rectify/epipolar_check.h"
#include "stereocell/rectify/rectification.h"
#include "stereocell/synth/stage.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>

namespace stereocell::synth {
namespace {

SynthRig SmallRig(uint32_t seed) {
  SynthRigOptions options;
  options.image_size = {640, 480};
  options.focal_px = 525;
  return RandomRig(options, seed);
}

TEST(Render, PixelRaysInvertOpenCvProjection) {
  const SynthRig rig = SmallRig(4);
  std::vector<cv::Point2d> pixels;
  for (double y = 0; y < 480; y += 23.7)
    for (double x = 0; x < 640; x += 31.3) pixels.emplace_back(x, y);
  for (const CameraModel* camera : {&rig.rig.left, &rig.rig.right}) {
    const auto rays = PixelRays(*camera, pixels);
    std::vector<cv::Point3d> points;
    for (const auto& r : rays) points.emplace_back(r[0] / r[2], r[1] / r[2], 1);
    std::vector<cv::Point2d> projected;
    cv::projectPoints(points,
                      cv::Vec3d(),
                      cv::Vec3d(),
                      camera->camera_matrix,
                      camera->distortion,
                      projected);
    std::vector<cv::Point2d> undistorted;
    cv::undistortPoints(pixels,
                        undistorted,
                        camera->camera_matrix,
                        camera->distortion,
                        cv::noArray(),
                        cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT, 200, 0));
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      ASSERT_LT(cv::norm(projected[i] - pixels[i]), 1e-6) << pixels[i];
      ASSERT_NEAR(points[i].x, undistorted[i].x, 1e-7);
      ASSERT_NEAR(points[i].y, undistorted[i].y, 1e-7);
    }
  }
}

struct RenderedStage {
  SynthRig rig;
  Scene scene;
  RenderedView left, right;
};

RenderedStage RenderSmallStage(uint32_t seed, int samples) {
  RenderedStage out{SmallRig(seed), {}, {}, {}};
  StageOptions options;
  options.objects = 6;
  out.scene = RandomStage(options, out.rig, seed);
  RenderOptions render;
  render.samples_per_axis = samples;
  StereoViews views = RenderStereo(out.scene, out.rig, render, seed);
  out.left = std::move(views.left);
  out.right = std::move(views.right);
  return out;
}

// Is p (table frame) on the surface of the object, within tol mm?
bool OnObject(const StageObject& object, const cv::Vec3d& p, double tol) {
  if (p[2] < -tol || p[2] > object.height_mm + tol) return false;
  const auto footprint = object.Footprint();
  const double inside = cv::pointPolygonTest(
      std::vector<cv::Point2f>(footprint.begin(), footprint.end()),
      cv::Point2f(static_cast<float>(p[0]), static_cast<float>(p[1])),
      /*measureDist=*/true);
  if (inside < -tol) return false;
  // On the top, or on a side.
  return std::abs(p[2] - object.height_mm) < tol || inside < tol + 0.2;
}

TEST(Render, EveryPixelRayHitsTheObjectTheTruthSays) {
  const RenderedStage stage = RenderSmallStage(11, 1);
  ASSERT_EQ(stage.scene.objects.size(), 6u);
  const auto& rig = stage.rig;
  std::vector<cv::Point2d> pixels;
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) pixels.emplace_back(x, y);
  const auto rays = PixelRays(rig.rig.left, pixels);
  std::vector<int> pixels_per_object(6, 0);
  int table = 0;
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 640; ++x) {
      const int id = stage.left.object.at<int16_t>(y, x);
      const float depth = stage.left.depth.at<float>(y, x);
      const cv::Vec3d& ray = rays[static_cast<std::size_t>(y * 640 + x)];
      const cv::Vec3d p =
          rig.table_from_left_rotation * (ray * (depth / ray[2])) +
          rig.table_from_left_translation_mm;
      if (id == Hit::kTable) {
        ASSERT_NEAR(p[2], 0.0, 1e-3);  // depth is stored as float
        // No object stands on a table point the camera sees.
        for (const auto& o : stage.scene.objects) {
          const auto f = o.Footprint();
          ASSERT_LT(
              cv::pointPolygonTest(std::vector<cv::Point2f>(f.begin(), f.end()),
                                   cv::Point2f(static_cast<float>(p[0]),
                                               static_cast<float>(p[1])),
                                   /*measureDist=*/true),
              0.01)
              << x << "," << y;
        }
        ++table;
      } else {
        ASSERT_GE(id, 0) << x << "," << y;
        ASSERT_TRUE(OnObject(
            stage.scene.objects[static_cast<std::size_t>(id)], p, 2e-3))
            << "pixel " << x << "," << y << " object " << id;
        ++pixels_per_object[static_cast<std::size_t>(id)];
      }
    }
  }
  EXPECT_GT(table, 640 * 480 / 2);
  // Each object's top centre, projected, shows that object.
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_GT(pixels_per_object[i], 200) << i;
    const StageObject& o = stage.scene.objects[i];
    const cv::Vec3d top(o.centre_mm.x, o.centre_mm.y, o.height_mm);
    const cv::Vec3d in_left = rig.table_from_left_rotation.t() *
                              (top - rig.table_from_left_translation_mm);
    std::vector<cv::Point2d> px;
    cv::projectPoints(std::vector<cv::Point3d>{cv::Point3d(in_left)},
                      cv::Vec3d(),
                      cv::Vec3d(),
                      rig.rig.left.camera_matrix,
                      rig.rig.left.distortion,
                      px);
    EXPECT_EQ(stage.left.object.at<int16_t>(cvRound(px[0].y), cvRound(px[0].x)),
              static_cast<int>(i));
  }
}

TEST(Render, GroundTruthDisparityWarpsTheRightImageOntoTheLeft) {
  const RenderedStage stage = RenderSmallStage(5, 2);
  const StereoRig rig = rectify::WithRectification({}, stage.rig.rig);
  const RectifiedTruth truth =
      RenderRectifiedTruth(stage.scene, rig, stage.rig);
  const auto maps = rectify::BuildRectifyMaps(rig);
  const auto rect =
      rectify::RectifyPair(maps, stage.left.image, stage.right.image);
  cv::Mat left, right;
  cv::cvtColor(rect.left, left, cv::COLOR_BGR2GRAY);
  cv::cvtColor(rect.right, right, cv::COLOR_BGR2GRAY);
  left.convertTo(left, CV_32F);
  right.convertTo(right, CV_32F);
  cv::Mat gx, gy;
  cv::Sobel(left, gx, CV_32F, 1, 0);
  cv::Sobel(left, gy, CV_32F, 0, 1);
  // Photometric error of warping with the true disparity, and with one
  // shifted by +1 px (a wrong answer must look clearly worse).
  auto error = [&](double shift) {
    cv::Mat map_x(left.size(), CV_32F), map_y(left.size(), CV_32F);
    for (int y = 0; y < left.rows; ++y)
      for (int x = 0; x < left.cols; ++x) {
        map_x.at<float>(y, x) =
            static_cast<float>(x - truth.disparity.at<float>(y, x) - shift);
        map_y.at<float>(y, x) = static_cast<float>(y);
      }
    cv::Mat warped;
    cv::remap(right,
              warped,
              map_x,
              map_y,
              cv::INTER_LINEAR,
              cv::BORDER_CONSTANT,
              cv::Scalar(-1000));
    double sum = 0;
    int n = 0;
    const cv::Rect roi = rig.rectification.valid_roi_left;
    for (int y = roi.y + 2; y < roi.y + roi.height - 2; ++y)
      for (int x = roi.x + 2; x < roi.x + roi.width - 2; ++x) {
        if (truth.visibility.at<uchar>(y, x) != 255) continue;
        if (std::hypot(gx.at<float>(y, x), gy.at<float>(y, x)) < 40) continue;
        const float w = warped.at<float>(y, x);
        // A visible pixel's match lies inside the right image.
        if (shift == 0.0) {
          const float xr = x - truth.disparity.at<float>(y, x);
          EXPECT_TRUE(xr >= 0 && xr <= left.cols - 1) << x << "," << y;
        }
        if (w < 0) continue;
        sum += std::abs(w - left.at<float>(y, x));
        ++n;
      }
    EXPECT_GT(n, 20000);
    return sum / n;
  };
  const double right_answer = error(0.0), wrong_answer = error(1.0);
  RecordProperty("mean_abs_error_true", std::to_string(right_answer));
  RecordProperty("mean_abs_error_shifted", std::to_string(wrong_answer));
  EXPECT_LT(right_answer, 6.0);
  EXPECT_LT(right_answer, 0.5 * wrong_answer);
  // Occlusion exists beside raised objects and is marked; an occluded
  // pixel's surface point is hidden from the right camera, so warping the
  // right image there shows something else: a larger photometric error.
  EXPECT_GT(cv::countNonZero(truth.visibility == 128), 100);
}

TEST(Render, SameSeedSameImages) {
  const RenderedStage a = RenderSmallStage(9, 1), b = RenderSmallStage(9, 1);
  EXPECT_EQ(cv::norm(a.left.image, b.left.image, cv::NORM_INF), 0);
  const RenderedStage c = RenderSmallStage(10, 1);
  EXPECT_GT(cv::norm(a.left.image, c.left.image, cv::NORM_L1), 0);
}

TEST(Render, CalibrationOnSynthBoardsRecoversTheTrueRig) {
  SynthRigOptions rig_options;  // 1280x960, the size the demo uses
  const SynthRig truth = RandomRig(rig_options, 21);
  BoardViewOptions options;
  options.views = 12;
  const auto scenes = RandomBoardScenes(options, truth, 21);
  RenderOptions render;
  render.samples_per_axis = 3;
  std::vector<calib::StereoImagePair> pairs;
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    calib::StereoImagePair pair;
    pair.left_name = "left" + std::to_string(i);
    pair.right_name = "right" + std::to_string(i);
    render.noise_seed = static_cast<uint32_t>(2 * i);
    cv::cvtColor(RenderView(scenes[i],
                            truth.rig.left,
                            truth.rig.image_size,
                            truth.table_from_left_rotation,
                            truth.table_from_left_translation_mm,
                            render)
                     .image,
                 pair.left,
                 cv::COLOR_BGR2GRAY);
    render.noise_seed = static_cast<uint32_t>(2 * i + 1);
    cv::cvtColor(RenderView(scenes[i],
                            truth.rig.right,
                            truth.rig.image_size,
                            truth.table_from_right_rotation(),
                            truth.table_from_right_translation_mm(),
                            render)
                     .image,
                 pair.right,
                 cv::COLOR_BGR2GRAY);
    pairs.push_back(pair);
  }
  calib::CalibOptions calib_options;
  calib_options.board = calib::ParseBoardSize("9x6", 25);
  calib_options.quiet = true;
  calib_options.estimate_uncertainty = false;
  calib::CalibSummary summary;
  const StereoRig estimated = rectify::WithRectification(
      {}, calib::CalibrateStereo(calib_options, pairs, &summary));
  ASSERT_TRUE(summary.usable) << summary.message;
  EXPECT_GE(summary.pairs_used, 10);
  const double f = truth.rig.left.fx(), b = truth.rig.baseline_mm();
  EXPECT_NEAR(estimated.left.fx(), f, 0.003 * f);
  EXPECT_NEAR(
      estimated.right.fx(), truth.rig.right.fx(), 0.003 * truth.rig.right.fx());
  EXPECT_NEAR(estimated.baseline_mm(), b, 0.003 * b);
  RecordProperty("focal_error_pct",
                 std::to_string(100 * (estimated.left.fx() / f - 1)));
  RecordProperty("baseline_error_pct",
                 std::to_string(100 * (estimated.baseline_mm() / b - 1)));
  // Rows line up after rectification with the estimated rig: the exact
  // projections of every view's true board corners (no detector error)
  // moved through the estimated rectification.
  int checked = 0;
  double sum = 0;
  for (const Scene& scene : scenes) {
    const BoardTarget& board = *scene.board;
    std::vector<cv::Point3d> in_left, in_right;
    for (int r = 0; r < board.rows; ++r) {
      for (int c = 0; c < board.cols; ++c) {
        const cv::Vec3d in_table =
            board.table_from_board_rotation *
                cv::Vec3d(c * board.square_mm, r * board.square_mm, 0) +
            board.table_from_board_translation_mm;
        const cv::Vec3d l = truth.table_from_left_rotation.t() *
                            (in_table - truth.table_from_left_translation_mm);
        in_left.emplace_back(l);
        in_right.emplace_back(truth.rig.right_from_left_rotation * l +
                              truth.rig.right_from_left_translation_mm);
      }
    }
    std::vector<cv::Point2d> pl_d, pr_d;
    cv::projectPoints(in_left,
                      cv::Vec3d(),
                      cv::Vec3d(),
                      truth.rig.left.camera_matrix,
                      truth.rig.left.distortion,
                      pl_d);
    cv::projectPoints(in_right,
                      cv::Vec3d(),
                      cv::Vec3d(),
                      truth.rig.right.camera_matrix,
                      truth.rig.right.distortion,
                      pr_d);
    const std::vector<cv::Point2f> pl(pl_d.begin(), pl_d.end()),
        pr(pr_d.begin(), pr_d.end());
    const auto vd = rectify::VerticalDisparityOf(
        rectify::RectifyPoints(estimated, rectify::Side::kLeft, pl),
        rectify::RectifyPoints(estimated, rectify::Side::kRight, pr),
        "true corners");
    EXPECT_LE(vd.mean_abs_px, 0.1) << checked;
    sum += vd.mean_abs_px;
    ++checked;
  }
  RecordProperty("rectified_vertical_px", std::to_string(sum / checked));
  EXPECT_GE(checked, 8);
}

}  // namespace
}  // namespace stereocell::synth

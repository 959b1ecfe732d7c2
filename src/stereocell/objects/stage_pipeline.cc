#include "stereocell/objects/stage_pipeline.h"

#include "stereocell/cloud/plane_fit.h"
#include "stereocell/cloud/point_cloud.h"
#include "stereocell/core/error.h"
#include "stereocell/core/options.h"
#include "stereocell/core/parallel.h"
#include "stereocell/core/progress.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <tuple>

namespace stereocell::objects {

bool StagePipelineOptions::Check(std::string* error) const {
  if (!(stage_distance_mm >= 0)) {
    return ViolatedConstraint(error,
                              "StagePipelineOptions",
                              "stage_distance_mm",
                              stage_distance_mm,
                              "stage_distance_mm >= 0 (0 = measure it)");
  }
  if (!(max_height_mm > 0)) {
    return ViolatedConstraint(error,
                              "StagePipelineOptions",
                              "max_height_mm",
                              max_height_mm,
                              "max_height_mm > 0");
  }
  if (!dense && !(stage_distance_mm > 0) && !table_plane) {
    return ViolatedConstraint(error,
                              "StagePipelineOptions",
                              "dense",
                              dense,
                              "without dense matching the stage distance "
                              "or the table plane must be given");
  }
  return detect.Check(error);
}

std::pair<double, double> StageDisparityRange(const StereoRig& rig,
                                              const StagePipelineOptions& o,
                                              int image_width,
                                              const std::string& name) {
  STEREOCELL_CHECK(rig.has_rectification);
  const double fb = rig.rectification.f_px() * rig.rectification.baseline_mm();
  const double doffs = rig.rectification.doffs_px();
  // The disparities of the stage: from the table (a little beyond) up to
  // max_height_mm above it, or, without a stage distance, 250 mm to 3 m.
  const double z_far =
      o.stage_distance_mm > 0 ? o.stage_distance_mm + 50 : 3000;
  const double z_near =
      o.stage_distance_mm > 0
          ? std::max(50.0, o.stage_distance_mm - o.max_height_mm)
          : 250;
  const double lo = std::max(0.0, fb / z_far - doffs);
  const double hi = std::min(fb / z_near - doffs, 0.6 * image_width);
  if (!(hi > lo + 1)) {
    char text[320];
    std::snprintf(text,
                  sizeof text,
                  "a stage %.0f to %.0f mm from the cameras has no disparity "
                  "inside '%s' for this rig (f B = %.0f mm px, doffs = %.1f "
                  "px); check the stage distance and the largest height",
                  z_near,
                  z_far,
                  name.c_str(),
                  fb,
                  doffs);
    throw InvalidConfiguration(text);
  }
  return {lo, hi};
}

stereo::MatcherSpec StageMatcherSpec(const StagePipelineOptions& o,
                                     std::pair<double, double> range) {
  stereo::MatcherSpec spec = o.matcher;
  if (!o.fixed_range) {
    spec.range.min_disparity = static_cast<int>(std::floor(range.first));
    spec.range.num_disparities = std::max(
        16,
        static_cast<int>(
            std::ceil((range.second - spec.range.min_disparity) / 16)) *
            16);
  }
  return spec;
}

StagePipelineResult FindStageObjects(const cv::Mat& left_image,
                                     const cv::Mat& right_image,
                                     const StereoRig& rig,
                                     const StagePipelineOptions& o,
                                     const std::string& name) {
  CheckOptionsOrThrow(o);
  StagePipelineResult r;
  std::tie(r.min_disparity_px, r.max_disparity_px) =
      StageDisparityRange(rig, o, left_image.cols, name);
  r.stage.stage_distance_mm = o.stage_distance_mm;
  if (o.table_plane && !o.dense) {
    r.stage.plane = o.table_plane;
    r.stage.plane_given = true;
  }
  r.stage.down_axis =
      rig.rectification.rect_left_from_left * cv::Vec3d(0, 0, 1);
  cv::Mat height;
  if (o.dense) {
    if (!o.disparity.empty()) {
      STEREOCELL_CHECK(o.disparity.size() == left_image.size() &&
                       o.disparity.type() == CV_32F);
      r.disparity = o.disparity;
    } else {
      const stereo::MatcherSpec spec =
          StageMatcherSpec(o, {r.min_disparity_px, r.max_disparity_px});
      auto matcher = stereo::MakeMatcher(spec);
      Progress progress("matching (" + spec.name + ")", 1, o.quiet);
      cv::Mat confidence;
      r.disparity = matcher->Compute(left_image, right_image, &confidence);
      r.disparity.setTo(NAN, confidence == 0);
      progress.Done();
    }
    const cloud::OrganizedCloud cloud = cloud::Reproject(
        r.disparity, rig.rectification.disparity_to_depth, cv::Mat());
    const PointSet points = cloud::Flatten(cloud);
    if (o.table_plane) {
      r.stage.plane = o.table_plane;
      r.stage.plane_given = true;
    } else if (points.size() > 1000) {
      try {
        const cloud::Plane plane = cloud::FitTablePlane(points, {});
        // The table, not an object's top: it holds a tenth of the image
        // and little lies behind it.
        std::size_t behind = 0;
        for (const auto& p : points.points) {
          behind += plane.SignedDistance(p) < -20;
        }
        if (plane.inliers >= left_image.total() / 10 &&
            behind < plane.inliers / 50) {
          r.stage.plane = plane;
        }
      } catch (const NotConverged&) {
      }
    }
    // A plain table gives the matcher nothing to measure it by.
    if (!r.stage.plane && !(o.stage_distance_mm > 0)) {
      throw InvalidInput(
          "'" + name +
          "': the table plane could not be measured (too few matched "
          "points on it); give its distance with --stage-distance-mm");
    }
    // Heights as a foreground cue only where the matcher measured the
    // table itself (a fitted plane): on a plain table its few points sit
    // on the objects' edges, and the cue fattened the tops (class
    // accuracy 1.0 -> 0.8 on a flat-colour stage with the plane given).
    if (r.stage.plane && !r.stage.plane_given) {
      height.create(r.disparity.size(), CV_32F);
      for (int y = 0; y < height.rows; ++y) {
        for (int x = 0; x < height.cols; ++x) {
          const cv::Vec3f p = cloud.points.at<cv::Vec3f>(y, x);
          height.at<float>(y, x) =
              std::isfinite(p[2])
                  ? static_cast<float>(r.stage.plane->SignedDistance(
                        cv::Point3f(p[0], p[1], p[2])))
                  : NAN;
        }
      }
    }
  }
  // Heights as a foreground cue in both views (the right one warped from
  // the left by the disparity), so that both see the same blobs.
  const cv::Mat height_right =
      height.empty() ? cv::Mat() : WarpToRight(height, r.disparity);
  // The two views are detected at once, one a thread: the detection (its
  // meanshift mostly) runs on one core, and this halves the step on two.
  ParallelFor(2, [&](std::size_t side) {
    if (side == 0) {
      r.left = DetectObjects(
          left_image, o.detect, height, o.debug ? &r.debug_left : nullptr);
    } else {
      r.right = DetectObjects(right_image,
                              o.detect,
                              height_right,
                              o.debug ? &r.debug_right : nullptr);
    }
  });
  MatchOptions match;
  match.min_disparity_px = r.min_disparity_px - 2;
  match.max_disparity_px = r.max_disparity_px + 2;
  r.matches = MatchObjects(r.left, r.right, match);
  r.objects = LocateObjects(r.left,
                            r.right,
                            r.matches,
                            rig,
                            r.stage,
                            r.disparity,
                            left_image,
                            right_image);
  return r;
}

std::pair<cv::Mat, cv::Mat> DrawStageOverlays(const cv::Mat& left_image,
                                              const cv::Mat& right_image,
                                              const StagePipelineResult& r) {
  std::vector<std::string> left(r.left.size()), right(r.right.size());
  for (std::size_t i = 0; i < r.left.size(); ++i) {
    left[i] = ShapeClassName(r.left[i].shape.shape) + " ?";
  }
  for (std::size_t i = 0; i < r.right.size(); ++i) {
    right[i] = ShapeClassName(r.right[i].shape.shape) + " ?";
  }
  for (std::size_t k = 0; k < r.objects.objects.size(); ++k) {
    const StageObject& o = r.objects.objects[k];
    char text[96];
    std::snprintf(text,
                  sizeof text,
                  "%zu %s %.0f mm",
                  k,
                  ShapeClassName(o.shape).c_str(),
                  o.height_mm);
    left[o.left] = text;
    right[o.right] = text;
  }
  return {DrawDetections(left_image, r.left, left),
          DrawDetections(right_image, r.right, right)};
}

}  // namespace stereocell::objects

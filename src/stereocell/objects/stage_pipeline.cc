#include "stereocell/objects/stage_pipeline.h"

#include "stereocell/cloud/plane_fit.h"
#include "stereocell/cloud/point_cloud.h"
#include "stereocell/core/error.h"
#include "stereocell/core/options.h"
#include "stereocell/core/parallel.h"
#include "stereocell/core/progress.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <tuple>

namespace stereocell::objects {

namespace {
// Beyond this range a pair is matched at half size (see
// ComputeStageDisparity).
constexpr int kMaxFullSizeDisparities = 256;
// Rows matched above and below the tops (DisparityOverTops): the paths
// of the matcher that come down or up the image start there, and reach
// the tops settled (48 rows: the live cell's heights on the 18 real scenes
// within 1 mm of the one-shot command's, which matches the whole image and
// fits each pair's own plane).
constexpr int kTopsMarginRows = 48;
}  // namespace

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

std::optional<TablePlane> MeasureTable(const cv::Mat& left,
                                       const cv::Mat& right,
                                       const StereoRig& rig,
                                       const StagePipelineOptions& o,
                                       const std::string& name,
                                       std::string* note) {
  if (o.table) return o.table;
  if (o.table_plane) return DescribeTablePlane(*o.table_plane, rig, "given");
  try {
    TablePlane t =
        o.table_tracker != nullptr
            ? o.table_tracker->Update(left, right, rig, o.table_fit, name)
            : FitTablePlaneOfPair(left, right, rig, o.table_fit, name);
    // A stage distance given says where the table is: a plane farther from
    // it than the tallest object is something else (a wall, a box's side).
    if (o.stage_distance_mm > 0 &&
        std::abs(t.distance_mm - o.stage_distance_mm) > o.max_height_mm) {
      if (note != nullptr) {
        char text[200];
        std::snprintf(text,
                      sizeof text,
                      "the plane of the pair lies %.0f mm away, too far from "
                      "the stage distance given (%.0f mm)",
                      t.distance_mm,
                      o.stage_distance_mm);
        *note = text;
      }
      return std::nullopt;
    }
    return t;
  } catch (const NotConverged& e) {
    if (note != nullptr) *note = e.what();
  } catch (const InvalidInput& e) {
    if (note != nullptr) *note = e.what();
  }
  return std::nullopt;
}

std::pair<double, double> StageDisparityRange(const StereoRig& rig,
                                              const StagePipelineOptions& o,
                                              int image_width,
                                              const std::string& name,
                                              const TablePlane* table) {
  STEREOCELL_CHECK(rig.has_rectification);
  const double fb = rig.rectification.f_px() * rig.rectification.baseline_mm();
  const double doffs = rig.rectification.doffs_px();
  // The depths the stage spans: with a table plane, from a little beyond
  // it (where it is farthest in the image) to max_height_mm above it
  // (where it is nearest); else from the stage distance, or 250 mm to 3 m.
  double z_far = 3000, z_near = 250;
  if (table != nullptr) {
    const double w = rig.image_size.width - 1, h = rig.image_size.height - 1;
    z_far = 0;
    z_near = HUGE_VAL;
    for (const cv::Point2d c : {cv::Point2d(0, 0),
                                cv::Point2d(w, 0),
                                cv::Point2d(0, h),
                                cv::Point2d(w, h)}) {
      const double z = PlaneDepthAt(table->plane, rig, c.x, c.y);
      z_far = std::max(z_far, z + 20 + 3 * table->distance_sd_mm);
      z_near = std::min(z_near, std::max(50.0, z - o.max_height_mm));
    }
  } else if (o.stage_distance_mm > 0) {
    z_far = o.stage_distance_mm + 50;
    z_near = std::max(50.0, o.stage_distance_mm - o.max_height_mm);
  }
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

stereo::Matcher& MatcherCache::Get(const stereo::MatcherSpec& spec) {
  const std::string key = stereo::MatcherSpecToJson(spec).dump();
  if (!matcher_ || key != key_) {
    matcher_ = stereo::MakeMatcher(spec);
    key_ = key;
  }
  return *matcher_;
}

cv::Mat ComputeStageDisparity(const cv::Mat& left,
                              const cv::Mat& right,
                              const stereo::MatcherSpec& spec,
                              MatcherCache* cache) {
  cv::Mat confidence, disparity;
  std::unique_ptr<stereo::Matcher> made;
  // The cached matcher, else one made for this call.
  const auto matcher = [&](const stereo::MatcherSpec& s) -> stereo::Matcher& {
    if (cache != nullptr) return cache->Get(s);
    made = stereo::MakeMatcher(s);
    return *made;
  };
  if (spec.range.num_disparities <= kMaxFullSizeDisparities) {
    disparity = matcher(spec).Compute(left, right, &confidence);
    disparity.setTo(NAN, confidence == 0);
    return disparity;
  }
  // Half size: a quarter of the pixels and half the range.
  stereo::MatcherSpec half = spec;
  half.range.min_disparity = spec.range.min_disparity / 2;
  half.range.num_disparities = (spec.range.num_disparities / 2 + 15) / 16 * 16;
  cv::Mat l, r;
  const cv::Size size(left.cols / 2, left.rows / 2);
  cv::resize(left, l, size, 0, 0, cv::INTER_AREA);
  cv::resize(right, r, size, 0, 0, cv::INTER_AREA);
  cv::Mat d = matcher(half).Compute(l, r, &confidence);
  d.setTo(NAN, confidence == 0);
  // Back to full size: each value twice the half-size disparity.
  cv::resize(d, disparity, left.size(), 0, 0, cv::INTER_NEAREST);
  disparity *= 2;
  return disparity;
}

cv::Mat DisparityOverTops(const cv::Mat& left,
                          const cv::Mat& right,
                          const std::vector<Detection>& tops,
                          const stereo::MatcherSpec& spec,
                          MatcherCache* cache) {
  cv::Mat disparity(left.size(), CV_32F, cv::Scalar(NAN));
  int y0 = left.rows, y1 = 0;
  for (const Detection& d : tops) {
    const std::vector<cv::Point>& outline =
        d.blob_outline.empty() ? d.outline : d.blob_outline;
    if (outline.empty()) continue;
    const cv::Rect box = cv::boundingRect(outline);
    y0 = std::min(y0, box.y);
    y1 = std::max(y1, box.y + box.height);
  }
  y0 = std::max(0, y0 - kTopsMarginRows);
  y1 = std::min(left.rows, y1 + kTopsMarginRows);
  if (y1 <= y0) return disparity;
  const cv::Range rows(y0, y1);
  ComputeStageDisparity(left.rowRange(rows), right.rowRange(rows), spec, cache)
      .copyTo(disparity.rowRange(rows));
  return disparity;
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
  auto t0 = std::chrono::steady_clock::now();
  // The time since the last step, as `step`.
  const auto lap = [&](const char* step) {
    const auto now = std::chrono::steady_clock::now();
    r.timings_ms.emplace_back(
        step, std::chrono::duration<double, std::milli>(now - t0).count());
    t0 = now;
  };
  // 1. The table: given, else the plane of the pair.
  r.table = MeasureTable(left_image, right_image, rig, o, name, &r.table_note);
  lap("table");
  std::tie(r.min_disparity_px, r.max_disparity_px) = StageDisparityRange(
      rig, o, left_image.cols, name, r.table ? &*r.table : nullptr);
  r.stage.stage_distance_mm = o.stage_distance_mm;
  r.stage.down_axis =
      rig.rectification.rect_left_from_left * cv::Vec3d(0, 0, 1);
  // 2. The dense disparity, and where the pair showed no plane, the table
  // fitted to its points.
  bool textured = false;  // the matcher measured the table itself
  cloud::OrganizedCloud cloud;
  // A table known to be plain (a sequence from one cell, after its first
  // frame) with its plane kept: no test of the table's texture, and the
  // dense disparity, which serves only the tops' heights there, matched
  // after the detection over the rows the left tops span.
  const bool match_tops_only =
      o.dense && o.disparity.empty() && o.plain_table && r.table &&
      r.table->method == "pair" &&
      (o.table_tracker == nullptr || o.table_tracker->how() == "kept");
  if (o.dense && !match_tops_only) {
    if (!o.disparity.empty()) {
      STEREOCELL_CHECK(o.disparity.size() == left_image.size() &&
                       o.disparity.type() == CV_32F);
      r.disparity = o.disparity;
    } else {
      const stereo::MatcherSpec spec =
          StageMatcherSpec(o, {r.min_disparity_px, r.max_disparity_px});
      Progress progress("matching (" + spec.name + ")", 1, o.quiet);
      r.disparity =
          ComputeStageDisparity(left_image, right_image, spec, o.matcher_cache);
      progress.Done();
    }
    lap("match");
    cloud = cloud::Reproject(
        r.disparity, rig.rectification.disparity_to_depth, cv::Mat());
    const PointSet points = cloud::Flatten(cloud);
    // Where the matcher measured the table itself (a textured table), the
    // plane of its points: RANSAC over many thousands of measured points,
    // and the tops are then located by those points too (below). It is
    // the table when it holds a tenth of the image and little lies behind
    // it. A plane given by the user stays, but the test still tells a
    // textured table from a plain one.
    if (points.size() > 1000) {
      try {
        const cloud::Plane plane = cloud::FitTablePlane(points, {});
        std::size_t behind = 0;
        for (const auto& p : points.points) {
          behind += plane.SignedDistance(p) < -20;
        }
        const TablePlane cloud_table = DescribeTablePlane(plane, rig, "cloud");
        if (plane.inliers >= left_image.total() / 10 &&
            behind < plane.inliers / 50 &&
            PlausibleTable(cloud_table, o.table_fit, nullptr)) {
          textured = true;
          if (!r.table || r.table->method == "pair") r.table = cloud_table;
        }
      } catch (const NotConverged&) {
      }
    }
    lap("cloud_plane");
  }
  // The reference of the heights, in this order: a plane given (or a
  // registered table), the plane of a textured table's points, a stage
  // distance given, the plane of the pair. The pair's plane serves the
  // range and the foreground in any case: it is the one source that sees
  // a plain table.
  const bool distance_wins =
      r.table && r.table->method == "pair" && o.stage_distance_mm > 0;
  if (r.table && !distance_wins) {
    r.stage.plane = r.table->plane;
    r.stage.frame = r.table->frame;
    r.stage.plane_given =
        r.table->method == "given" || r.table->method == "board";
  } else if (!(o.stage_distance_mm > 0)) {
    std::string why =
        r.table_note.empty() ? "no plane in the pair" : r.table_note;
    const std::string prefix = "'" + name + "': ";
    if (why.rfind(prefix, 0) == 0) why = why.substr(prefix.size());
    throw InvalidInput(
        prefix + "the table plane could not be measured (" + why +
        "); register the table once with 'stereocell table' and pass "
        "--table FILE, or give its distance with --stage-distance-mm");
  }
  // 3. The cues. On a plain table with the plane known, what stands off it
  // by the plane's parallax, in both views; on a textured one (the matcher
  // measured it) the table's colour and the heights above it.
  const bool plain = !textured;
  DetectCues left_cues, right_cues;
  if (r.table && plain) {
    const double px_per_mm = rig.rectification.f_px() / r.table->distance_mm;
    ParallaxForeground f = PlaneParallaxForeground(
        left_image, right_image, r.table->disparity, px_per_mm, o.parallax);
    left_cues.foreground = f.left;
    left_cues.seen = f.left_seen;
    left_cues.evidence = f.left_evidence;
    right_cues.foreground = f.right;
    right_cues.seen = f.right_seen;
    right_cues.evidence = f.right_evidence;
    if (o.debug) {
      r.debug_left["parallax"] = f.left_difference;
      r.debug_right["parallax"] = f.right_difference;
    }
  }
  // Heights as a cue where the matcher measured the table: on a plain
  // table its few points sit on the objects' edges, and the cue fattened
  // the tops (class accuracy 1.0 -> 0.8 on a flat-colour stage).
  if (r.table && !plain) {
    cv::Mat height(r.disparity.size(), CV_32F);
    for (int y = 0; y < height.rows; ++y) {
      for (int x = 0; x < height.cols; ++x) {
        const cv::Vec3f p = cloud.points.at<cv::Vec3f>(y, x);
        height.at<float>(y, x) =
            std::isfinite(p[2])
                ? static_cast<float>(r.table->plane.SignedDistance(
                      cv::Point3f(p[0], p[1], p[2])))
                : NAN;
      }
    }
    // In both views (the right one warped from the left by the disparity),
    // so that both see the same blobs.
    left_cues.height_mm = height;
    right_cues.height_mm = WarpToRight(height, r.disparity);
  }
  lap("foreground");
  // The two views are detected at once, one a thread: the detection (its
  // meanshift mostly) runs on one core, and this halves the step on two.
  DebugImages debug_left, debug_right;
  ParallelFor(2, [&](std::size_t side) {
    if (side == 0) {
      r.left = DetectObjects(
          left_image, o.detect, left_cues, o.debug ? &debug_left : nullptr);
    } else {
      r.right = DetectObjects(
          right_image, o.detect, right_cues, o.debug ? &debug_right : nullptr);
    }
  });
  r.debug_left.merge(debug_left);
  r.debug_right.merge(debug_right);
  lap("detect");
  if (match_tops_only) {
    r.disparity = DisparityOverTops(
        left_image,
        right_image,
        r.left,
        StageMatcherSpec(o, {r.min_disparity_px, r.max_disparity_px}),
        o.matcher_cache);
    lap("match");
  }
  // 4. In 3D. On a plain table each left top's height comes from the
  // pixels of its blob that stand off the table (or a sweep against the
  // right image), and the right top is paired where it puts it; on a
  // textured one the paper's left/right assignment and each top's own
  // disparity, which the matcher measured there. (On the rendered stages,
  // whose tables are textured, the paper's way is the better: heights
  // 2.06 / 3.49 mm mean / max against 3.55 / 6.17 mm, class accuracy 1.0
  // against 0.67, seed 1 of the low-texture stage.)
  if (r.table && plain) {
    // The warps of the heights follow the plane the heights are measured
    // from: a given distance wins over the pair's plane (and on the
    // rendered flat-colour stages that plane, fitted to a table with next
    // to nothing on it, is tilted by a degree where the table is not).
    const stereo::DisparityPlane reference =
        DescribeTablePlane(r.stage.Reference(), rig, "reference").disparity;
    r.objects = LocateOnTable(r.left,
                              r.right,
                              rig,
                              r.stage,
                              reference,
                              r.disparity,
                              left_image,
                              right_image,
                              o.max_height_mm);
    lap("locate");
    return r;
  }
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
  lap("locate");
  return r;
}

nlohmann::json StagePipelineJson(const StagePipelineResult& r,
                                 const StereoRig& rig) {
  nlohmann::json j = StageObjectsJson(r.objects, r.left, r.right, rig, r.stage);
  j["status"] = r.objects.objects.empty() ? "empty" : "ok";
  if (r.table) j["table"] = TablePlaneJson(*r.table);
  j["disparity_range_px"] = {r.min_disparity_px, r.max_disparity_px};
  return j;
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
    if (o.right >= 0) right[o.right] = text;
  }
  return {DrawDetections(left_image, r.left, left),
          DrawDetections(right_image, r.right, right)};
}

}  // namespace stereocell::objects

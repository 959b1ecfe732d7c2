// The `clean` stage: a metric cloud made ready for the stage model and
// the cube model. Every step is optional and reported: voxel downsampling,
// statistical and radius outlier removal (Open3D's rules, on our grid
// neighbour search: outlier_filters.h), the table plane
// (FitTablePlane), removing walls (FitWallPlane) and the table, and a
// change of frame: the table
// frame (z up, origin on the table under the left camera centre, x along
// the camera's x) or the minimum corner at 0 (all axes start at 0), then a
// crop box in the final frame.
#pragma once

#include "stereocell/cloud/plane_fit.h"
#include "stereocell/core/point_set.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace stereocell::cloud {

enum class CleanFrame { kCamera, kTable, kMinCorner };

struct CleanOptions {
  double voxel_mm = 0;  // 0 = off
  // Statistical outlier removal: the k of Open3D's nb_neighbors (the point
  // itself counts as one), 0 = off, else at least 2.
  int outlier_neighbours = 0;
  double outlier_std_ratio = 2.0;
  int radius_min_points = 0;  // radius outlier removal, 0 = off
  double radius_mm = 5.0;
  bool fit_table = true;  // needed by remove_table and kTable
  PlaneFitOptions table;
  // A table measured before (a registered board on it): used instead of a
  // fitted one, with its own frame when given (table_from_camera).
  std::optional<Plane> given_table;
  std::optional<std::pair<cv::Matx33d, cv::Vec3d>> given_frame;
  bool remove_table = false;
  // Walls (planes parallel to the optical axis, up to this many, each
  // holding table.min_inlier_share of what is left) are removed.
  int remove_walls = 0;
  CleanFrame frame = CleanFrame::kTable;
  std::optional<cv::Vec6d> crop;  // x0 y0 z0 x1 y1 z1 in the final frame

  bool Check(std::string* error) const;
};

struct CleanStep {
  std::string name;
  std::size_t points_in = 0, points_out = 0;
  double ms = 0;
};

struct CleanResult {
  PointSet cloud;
  std::vector<CleanStep> steps;
  std::optional<Plane> table;  // in the input frame
  std::vector<Plane> walls;    // removed, in the input frame
  // final_from_input: X_final = R X + t.
  cv::Matx33d rotation = cv::Matx33d::eye();
  cv::Vec3d translation_mm{0, 0, 0};
};

// Throws InvalidInput for an empty cloud or one whose points are all the
// same, NotConverged when the table is needed and not found, and
// InvalidInput when a step leaves no point.
CleanResult Clean(const PointSet& cloud, const CleanOptions& options);

// What `clean --json` reports of a result: "steps" (step, points_in,
// points_out, ms), "table_plane" (normal, offset_mm, inliers, rms_mm,
// frame; null without one), "walls", "frame" and "final_from_input"
// (rotation, translation_mm). `input_frame` names the input's frame.
nlohmann::json CleanResultJson(const CleanResult& result,
                               const std::string& input_frame);

}  // namespace stereocell::cloud

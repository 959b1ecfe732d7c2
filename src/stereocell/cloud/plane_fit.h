// The table plane of a cloud seen from above: RANSAC over planes whose
// normal is within max_tilt_deg of the optical axis (the table faces the
// cameras; a wall, parallel to the optical axis, can never be taken for
// it, however many points it has), then least squares on the inliers.
#pragma once

#include "stereocell/core/point_set.h"

#include <opencv2/core.hpp>

#include <cstdint>
#include <optional>
#include <string>

namespace stereocell::cloud {

struct PlaneFitOptions {
  double distance_mm = 3.0;        // inlier band, +- from the plane
  double max_tilt_deg = 30;        // normal against the optical axis (z)
  int iterations = 400;            // RANSAC samples
  int sample_points = 20000;       // points scored per sample (all if fewer)
  double min_inlier_share = 0.05;  // of the cloud, for a plane to count
  uint64_t seed = 1;

  bool Check(std::string* error) const;
};

// n . X + offset = 0 with |n| = 1 and the camera (the origin) on the
// positive side: offset > 0 is its distance to the plane.
struct Plane {
  cv::Vec3d normal{0, 0, -1};
  double offset_mm = 0;
  std::size_t inliers = 0;
  double rms_mm = 0;  // of the inliers' distances

  double SignedDistance(const cv::Point3f& p) const {
    return normal.dot(cv::Vec3d(p.x, p.y, p.z)) + offset_mm;
  }
};

// The table frame of a table plane: z along the normal towards the
// cameras, origin where the camera centre projects onto the plane, x along
// the camera's x projected onto the plane: X_table = R X + t.
void TableFrameOf(const Plane& plane, cv::Matx33d* r, cv::Vec3d* t);

// Throws InvalidInput for an empty cloud and NotConverged when no plane
// facing the cameras holds min_inlier_share of the points (including a
// cloud whose points are all identical or collinear).
Plane FitTablePlane(const PointSet& cloud, const PlaneFitOptions& options);

// The largest wall: a plane whose normal is within max_tilt_deg of
// perpendicular to the optical axis (a wall beside the table runs parallel
// to the axis), by the same RANSAC and least squares; std::nullopt when
// none holds min_inlier_share of the points.
std::optional<Plane> FitWallPlane(const PointSet& cloud,
                                  const PlaneFitOptions& options);

}  // namespace stereocell::cloud

#include "stereocell/cloud/plane_fit.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace stereocell::cloud {
namespace {

// Least-squares plane of `points` (smallest principal axis), oriented with
// the origin on the positive side; false when the points span no plane.
bool LeastSquaresPlane(const std::vector<cv::Point3f>& points, Plane* plane) {
  if (points.size() < 3) return false;
  cv::Vec3d mean(0, 0, 0);
  for (const auto& p : points) mean += cv::Vec3d(p.x, p.y, p.z);
  mean *= 1.0 / static_cast<double>(points.size());
  cv::Matx33d cov = cv::Matx33d::zeros();
  for (const auto& p : points) {
    const cv::Vec3d d = cv::Vec3d(p.x, p.y, p.z) - mean;
    cov += d * d.t();
  }
  cv::Mat values, vectors;
  cv::eigen(cv::Mat(cov), values, vectors);  // descending eigenvalues
  if (!(values.at<double>(1) > 1e-9 * std::max(1.0, values.at<double>(0)))) {
    return false;  // collinear or identical points
  }
  cv::Vec3d n(vectors.at<double>(2, 0),
              vectors.at<double>(2, 1),
              vectors.at<double>(2, 2));
  double offset = -n.dot(mean);
  if (offset < 0) {
    n = -n;
    offset = -offset;
  }
  plane->normal = n;
  plane->offset_mm = offset;
  return true;
}

}  // namespace

bool PlaneFitOptions::Check(std::string* error) const {
  if (!(distance_mm > 0)) {
    return ViolatedConstraint(error,
                              "PlaneFitOptions",
                              "distance_mm",
                              distance_mm,
                              "distance_mm > 0");
  }
  if (!(max_tilt_deg > 0 && max_tilt_deg < 90)) {
    return ViolatedConstraint(error,
                              "PlaneFitOptions",
                              "max_tilt_deg",
                              max_tilt_deg,
                              "0 < max_tilt_deg < 90");
  }
  if (iterations < 1) {
    return ViolatedConstraint(
        error, "PlaneFitOptions", "iterations", iterations, "iterations >= 1");
  }
  if (sample_points < 3) {
    return ViolatedConstraint(error,
                              "PlaneFitOptions",
                              "sample_points",
                              sample_points,
                              "sample_points >= 3");
  }
  if (!(min_inlier_share > 0 && min_inlier_share <= 1)) {
    return ViolatedConstraint(error,
                              "PlaneFitOptions",
                              "min_inlier_share",
                              min_inlier_share,
                              "0 < min_inlier_share <= 1");
  }
  return true;
}

namespace {

// RANSAC + least squares over planes whose normal passes `accept`;
// std::nullopt when none holds min_inlier_share of the points.
template <class Accept>
std::optional<Plane> FitPlane(const PointSet& cloud,
                              const PlaneFitOptions& o,
                              Accept accept) {
  CheckOptionsOrThrow(o);
  const std::size_t n = cloud.size();
  std::mt19937_64 rng(o.seed);
  // The points scored per RANSAC sample: all, or a fixed random subset.
  std::vector<cv::Point3f> scored;
  if (n <= static_cast<std::size_t>(o.sample_points)) {
    scored = cloud.points;
  } else {
    std::uniform_int_distribution<std::size_t> pick(0, n - 1);
    scored.reserve(static_cast<std::size_t>(o.sample_points));
    for (int i = 0; i < o.sample_points; ++i) {
      scored.push_back(cloud.points[pick(rng)]);
    }
  }
  std::uniform_int_distribution<std::size_t> any(0, scored.size() - 1);
  Plane best;
  std::size_t best_count = 0;
  for (int it = 0; it < o.iterations; ++it) {
    const cv::Point3f& a = scored[any(rng)];
    const cv::Point3f& b = scored[any(rng)];
    const cv::Point3f& c = scored[any(rng)];
    const cv::Vec3d u(b.x - a.x, b.y - a.y, b.z - a.z);
    const cv::Vec3d v(c.x - a.x, c.y - a.y, c.z - a.z);
    cv::Vec3d normal = u.cross(v);
    const double len = cv::norm(normal);
    if (!(len > 1e-9)) continue;  // degenerate sample
    normal *= 1.0 / len;
    if (!accept(normal)) continue;
    Plane candidate;
    candidate.normal = normal;
    candidate.offset_mm = -normal.dot(cv::Vec3d(a.x, a.y, a.z));
    std::size_t count = 0;
    for (const auto& p : scored) {
      count += std::abs(candidate.SignedDistance(p)) <= o.distance_mm;
    }
    if (count > best_count) {
      best_count = count;
      best = candidate;
    }
  }
  const double needed = o.min_inlier_share * static_cast<double>(scored.size());
  if (best_count < 3 || static_cast<double>(best_count) < needed) {
    return std::nullopt;
  }
  // Least squares on the inliers of the whole cloud, twice (the band moves
  // with the plane).
  Plane plane = best;
  for (int round = 0; round < 3; ++round) {
    std::vector<cv::Point3f> inliers;
    for (const auto& p : cloud.points) {
      if (std::abs(plane.SignedDistance(p)) <= o.distance_mm) {
        inliers.push_back(p);
      }
    }
    Plane refined;
    if (!LeastSquaresPlane(inliers, &refined)) break;
    if (!accept(refined.normal)) break;
    refined.inliers = inliers.size();
    double sum = 0;
    for (const auto& p : inliers) {
      const double d = refined.SignedDistance(p);
      sum += d * d;
    }
    refined.rms_mm = std::sqrt(sum / static_cast<double>(inliers.size()));
    plane = refined;
  }
  if (plane.inliers == 0) return std::nullopt;  // identical or collinear
  return plane;
}

}  // namespace

Plane FitTablePlane(const PointSet& cloud, const PlaneFitOptions& o) {
  if (cloud.size() == 0) throw InvalidInput("the cloud has no points");
  const double cos_tilt = std::cos(o.max_tilt_deg * CV_PI / 180.0);
  const std::optional<Plane> plane =
      FitPlane(cloud, o, [&](const cv::Vec3d& n) {
        return std::abs(n[2]) >= cos_tilt;  // facing the cameras
      });
  if (!plane) {
    throw NotConverged("no plane facing the cameras (normal within " +
                       std::to_string(o.max_tilt_deg) +
                       " deg of the optical axis) holds " +
                       std::to_string(o.min_inlier_share * 100) + " % of the " +
                       std::to_string(cloud.size()) + " points within " +
                       std::to_string(o.distance_mm) + " mm");
  }
  return *plane;
}

std::optional<Plane> FitWallPlane(const PointSet& cloud,
                                  const PlaneFitOptions& o) {
  if (cloud.size() == 0) return std::nullopt;
  const double sin_tilt = std::sin(o.max_tilt_deg * CV_PI / 180.0);
  return FitPlane(cloud, o, [&](const cv::Vec3d& n) {
    return std::abs(n[2]) <= sin_tilt;  // parallel to the optical axis
  });
}

}  // namespace stereocell::cloud

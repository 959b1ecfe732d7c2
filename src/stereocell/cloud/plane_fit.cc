#include "stereocell/cloud/plane_fit.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"
#include "stereocell/core/parallel.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <vector>

namespace stereocell::cloud {
namespace {

// First and second moments of the points within a band of a plane,
// about a reference point near them (so that the sums of squares do not
// cancel), summed in one pass on two threads: 4x faster than collecting
// the inliers first on bench/cloud's 1.2 M point frame.
struct BandMoments {
  std::size_t n = 0;
  cv::Vec3d sum{0, 0, 0};
  cv::Matx33d squares = cv::Matx33d::zeros();
};

BandMoments MomentsInBand(const std::vector<cv::Point3f>& points,
                          const Plane& plane,
                          double band_mm,
                          const cv::Vec3d& ref) {
  constexpr std::size_t kChunk = 1 << 16;
  const std::size_t chunks = (points.size() + kChunk - 1) / kChunk;
  std::vector<BandMoments> part(chunks);
  ParallelFor(chunks, [&](std::size_t c) {
    BandMoments& m = part[c];
    double sx = 0, sy = 0, sz = 0, xx = 0, xy = 0, xz = 0, yy = 0, yz = 0,
           zz = 0;
    std::size_t n = 0;
    const std::size_t end = std::min(points.size(), (c + 1) * kChunk);
    for (std::size_t i = c * kChunk; i < end; ++i) {
      const cv::Point3f& p = points[i];
      if (!(std::abs(plane.SignedDistance(p)) <= band_mm)) continue;
      const double x = p.x - ref[0], y = p.y - ref[1], z = p.z - ref[2];
      sx += x;
      sy += y;
      sz += z;
      xx += x * x;
      xy += x * y;
      xz += x * z;
      yy += y * y;
      yz += y * z;
      zz += z * z;
      ++n;
    }
    m.n = n;
    m.sum = {sx, sy, sz};
    m.squares = cv::Matx33d(xx, xy, xz, xy, yy, yz, xz, yz, zz);
  });
  BandMoments all;
  for (const BandMoments& m : part) {
    all.n += m.n;
    all.sum += m.sum;
    all.squares += m.squares;
  }
  return all;
}

// Least-squares plane of the points with these moments (smallest principal
// axis), oriented with the origin on the positive side, rms_mm the RMS of
// their distances to it; false when they span no plane.
bool LeastSquaresPlane(const BandMoments& m,
                       const cv::Vec3d& ref,
                       Plane* plane) {
  if (m.n < 3) return false;
  const double n = static_cast<double>(m.n);
  const cv::Vec3d mean = m.sum * (1.0 / n);
  const cv::Matx33d cov = m.squares * (1.0 / n) - mean * mean.t();
  cv::Mat values, vectors;
  cv::eigen(cv::Mat(cov), values, vectors);  // descending eigenvalues
  if (!(values.at<double>(1) > 1e-9 * std::max(1.0, values.at<double>(0)))) {
    return false;  // collinear or identical points
  }
  cv::Vec3d normal(vectors.at<double>(2, 0),
                   vectors.at<double>(2, 1),
                   vectors.at<double>(2, 2));
  double offset = -normal.dot(mean + ref);
  if (offset < 0) {
    normal = -normal;
    offset = -offset;
  }
  plane->normal = normal;
  plane->offset_mm = offset;
  plane->inliers = m.n;
  // The variance along the normal is the mean squared distance.
  plane->rms_mm = std::sqrt(std::max(0.0, values.at<double>(2)));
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
  // Scored as separate float arrays, so that the count vectorises (4x
  // faster than Point3f in double on bench/cloud's frame); a float
  // distance is off by at most 1e-4 mm at 1 m.
  std::vector<float> sx(scored.size()), sy(scored.size()), sz(scored.size());
  for (std::size_t i = 0; i < scored.size(); ++i) {
    sx[i] = scored[i].x;
    sy[i] = scored[i].y;
    sz[i] = scored[i].z;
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
    const auto nx = static_cast<float>(normal[0]);
    const auto ny = static_cast<float>(normal[1]);
    const auto nz = static_cast<float>(normal[2]);
    const auto d0 = static_cast<float>(candidate.offset_mm);
    const auto band = static_cast<float>(o.distance_mm);
    uint32_t count32 = 0;
    for (std::size_t i = 0; i < sx.size(); ++i) {
      count32 += std::abs(nx * sx[i] + ny * sy[i] + nz * sz[i] + d0) <= band;
    }
    const std::size_t count = count32;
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
  // The reference point: the plane's point under the camera centre.
  const cv::Vec3d ref = -best.offset_mm * best.normal;
  for (int round = 0; round < 3; ++round) {
    Plane refined;
    const BandMoments m =
        MomentsInBand(cloud.points, plane, o.distance_mm, ref);
    if (!LeastSquaresPlane(m, ref, &refined)) break;
    if (!accept(refined.normal)) break;
    plane = refined;
  }
  if (plane.inliers == 0) return std::nullopt;  // identical or collinear
  return plane;
}

}  // namespace

void TableFrameOf(const Plane& plane, cv::Matx33d* r, cv::Vec3d* t) {
  const cv::Vec3d z = plane.normal;  // the camera is on its positive side
  cv::Vec3d x = cv::Vec3d(1, 0, 0) - z * z[0];
  x = cv::normalize(x);
  const cv::Vec3d y = z.cross(x);
  *r = cv::Matx33d(x[0], x[1], x[2], y[0], y[1], y[2], z[0], z[1], z[2]);
  // Origin o = -offset * n (on the plane, under the camera centre):
  // X_table = R (X - o).
  const cv::Vec3d origin = -plane.offset_mm * plane.normal;
  *t = -((*r) * origin);
}

Plane FitTablePlane(const PointSet& cloud, const PlaneFitOptions& o) {
  if (cloud.size() == 0) throw InvalidInput("the cloud has no points");
  const double cos_tilt = std::cos(o.max_tilt_deg * CV_PI / 180.0);
  const std::optional<Plane> plane =
      FitPlane(cloud, o, [&](const cv::Vec3d& n) {
        return std::abs(n[2]) >= cos_tilt;  // facing the cameras
      });
  if (!plane) {
    std::ostringstream what;  // 30, not 30.000000
    what << "no plane facing the cameras (normal within " << o.max_tilt_deg
         << " deg of the optical axis) holds " << o.min_inlier_share * 100
         << " % of the " << cloud.size() << " points within " << o.distance_mm
         << " mm";
    throw NotConverged(what.str());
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

// Statistical and radius outlier removal with Open3D's rules, on our
// grid neighbour queries (neighbour_grid.h). Both give the indices of the
// points they keep, in input order.
#pragma once

#include <opencv2/core.hpp>

#include <cstddef>
#include <vector>

namespace stereocell::cloud {

// Keeps a point when the mean distance to its k nearest points (itself
// included, as in Open3D, so k = 1 keeps nothing) is below the mean of
// those means plus std_ratio standard deviations (Bessel-corrected), and
// above 0. The same points as Open3D's RemoveStatisticalOutliers(k,
// std_ratio) (test `cloud/OutlierFilters.*SameAsOpen3d*`).
std::vector<std::size_t> StatisticalOutlierInliers(
    const std::vector<cv::Point3f>& points,
    int k,
    double std_ratio,
    int threads = 0);

// Keeps a point with more than `min_points` points (itself included)
// closer than radius_mm: Open3D's RemoveRadiusOutliers(min_points,
// radius_mm).
std::vector<std::size_t> RadiusOutlierInliers(
    const std::vector<cv::Point3f>& points,
    int min_points,
    double radius_mm,
    int threads = 0);

}  // namespace stereocell::cloud

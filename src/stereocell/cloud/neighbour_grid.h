// Exact neighbour queries for every point of a cloud on a uniform grid of
// cubic cells, the fast path of the outlier filters in place of a k-d tree.
//
// The points are bucketed by cell (a hash of the integer cell coordinates,
// so one far point does not make the grid large) and queried cell by cell:
// all points of a cell share the lookups of its 27-cell block, whose
// candidates lie next to each other in memory. A query is exact: it stops
// only once the k-th distance is within the part of space the searched
// cells cover, and a point for which two rings of cells are not enough
// (a far outlier) is answered by a k-d tree instead.
//
// Measured on the voxel cloud of a 1280 x 960 frame (2 mm, 126 k points,
// 20 neighbours; bench/cloud `BM_StatisticalOutliers*`): 36 ms against
// 190 ms for Open3D's RemoveStatisticalOutliers on its KDTreeFlann, and
// 9 ms against 182 ms for the radius filter (5 mm, 6 points); see
// docs/BENCHMARKS.md.
#pragma once

#include <opencv2/core.hpp>

#include <cstddef>
#include <vector>

namespace stereocell::cloud {

// For every point, the mean Euclidean distance to its k nearest points of
// `points`, the point itself included (so k = 1 gives 0): Open3D's
// definition in RemoveStatisticalOutliers. Open3D sums the k distances in
// ascending order, this function in another, so the two means differ in
// the last bits (1e-12 relative at most, tested). k larger than the cloud
// means the whole cloud.
// The points must be finite. `threads` 0 = all cores.
std::vector<double> MeanNeighbourDistances(
    const std::vector<cv::Point3f>& points, int k, int threads = 0);

// For every point, whether more than `min_points` points of `points` (the
// point itself included) lie strictly closer than `radius_mm`: Open3D's
// RemoveRadiusOutliers rule. Counting stops at min_points + 1.
std::vector<char> HasNeighboursWithin(const std::vector<cv::Point3f>& points,
                                      double radius_mm,
                                      int min_points,
                                      int threads = 0);

}  // namespace stereocell::cloud

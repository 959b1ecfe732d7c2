#include "stereocell/cloud/outlier_filters.h"

#include "stereocell/cloud/neighbour_grid.h"

#include <cmath>

namespace stereocell::cloud {

std::vector<std::size_t> StatisticalOutlierInliers(
    const std::vector<cv::Point3f>& points,
    int k,
    double std_ratio,
    int threads) {
  std::vector<std::size_t> kept;
  if (points.size() < 2 || k < 1) return kept;
  const std::vector<double> mean = MeanNeighbourDistances(points, k, threads);
  // Open3D's statistics, in its order of summation: the means of 0 (a
  // point whose neighbours all coincide with it) count in n but not in
  // the sums.
  const double n = static_cast<double>(points.size());
  double sum = 0;
  for (double m : mean) sum += m > 0 ? m : 0;
  const double cloud_mean = sum / n;
  double squares = 0;
  for (double m : mean) {
    squares += m > 0 ? (m - cloud_mean) * (m - cloud_mean) : 0;
  }
  const double threshold =
      cloud_mean + std_ratio * std::sqrt(squares / (n - 1));
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (mean[i] > 0 && mean[i] < threshold) kept.push_back(i);
  }
  return kept;
}

std::vector<std::size_t> RadiusOutlierInliers(
    const std::vector<cv::Point3f>& points,
    int min_points,
    double radius_mm,
    int threads) {
  const std::vector<char> has =
      HasNeighboursWithin(points, radius_mm, min_points, threads);
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < has.size(); ++i) {
    if (has[i]) kept.push_back(i);
  }
  return kept;
}

}  // namespace stereocell::cloud

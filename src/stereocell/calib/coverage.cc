#include "stereocell/calib/coverage.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace stereocell::calib {
namespace {

double Angle(cv::Point2f a, cv::Point2f b, cv::Point2f c) {
  const cv::Point2f ab = a - b, cb = c - b;
  const double cosine = ab.dot(cb) / (cv::norm(ab) * cv::norm(cb) + 1e-12);
  return std::acos(std::clamp(cosine, -1.0, 1.0));
}

}  // namespace

Coverage ComputeCoverage(const std::vector<std::vector<cv::Point2f>>& views,
                         int cols,
                         int rows,
                         cv::Size image_size) {
  Coverage coverage;
  if (views.empty()) return coverage;
  constexpr int kCellsX = 8, kCellsY = 6;
  std::vector<bool> cell(std::size_t{kCellsX} * kCellsY, false);
  double min_x = 1, max_x = 0, min_y = 1, max_y = 0, min_s = 1, max_s = 0,
         min_k = 1, max_k = 0;
  const double w = image_size.width, h = image_size.height;
  for (const auto& corners : views) {
    // A whole board's four outer corners; a part of one (ChArUco) gives
    // its hull's area and no skew.
    const bool whole = corners.size() == static_cast<std::size_t>(cols) * rows;
    std::vector<cv::Point2f> quad;
    if (whole) {
      quad = {corners[0],
              corners[static_cast<std::size_t>(cols) - 1],
              corners.back(),
              corners[static_cast<std::size_t>(rows - 1) *
                      static_cast<std::size_t>(cols)]};
    } else {
      cv::convexHull(corners, quad);
    }
    const double area = std::abs(cv::contourArea(quad));
    cv::Point2f mean(0, 0);
    for (const auto& p : corners) {
      mean += p;
      const int cx =
          std::clamp(static_cast<int>(p.x / w * kCellsX), 0, kCellsX - 1);
      const int cy =
          std::clamp(static_cast<int>(p.y / h * kCellsY), 0, kCellsY - 1);
      cell[static_cast<std::size_t>(cy) * kCellsX +
           static_cast<std::size_t>(cx)] = true;
    }
    mean *= 1.0f / static_cast<float>(corners.size());
    const double size = std::sqrt(area / (w * h));
    // ROS: x and y are measured over the part of the image the board centre
    // can reach at this size.
    const double border = std::sqrt(area);
    const double x =
        std::clamp((mean.x - border / 2) / std::max(1.0, w - border), 0.0, 1.0);
    const double y =
        std::clamp((mean.y - border / 2) / std::max(1.0, h - border), 0.0, 1.0);
    min_x = std::min(min_x, x), max_x = std::max(max_x, x);
    min_y = std::min(min_y, y), max_y = std::max(max_y, y);
    min_s = std::min(min_s, size), max_s = std::max(max_s, size);
    if (whole) {
      const double skew = std::min(
          1.0, 2.0 * std::abs(M_PI / 2 - Angle(quad[0], quad[1], quad[2])));
      min_k = std::min(min_k, skew), max_k = std::max(max_k, skew);
    }
  }
  coverage.x = std::min(1.0, (max_x - min_x) / 0.7);
  coverage.y = std::min(1.0, (max_y - min_y) / 0.7);
  coverage.size = std::min(1.0, (max_s - min_s) / 0.4);
  coverage.skew = std::clamp((max_k - min_k) / 0.5, 0.0, 1.0);
  coverage.cells =
      static_cast<double>(std::count(cell.begin(), cell.end(), true)) /
      static_cast<double>(cell.size());
  return coverage;
}

std::string CoverageBars(const Coverage& coverage) {
  std::string out;
  const std::pair<const char*, double> rows[] = {{"x", coverage.x},
                                                 {"y", coverage.y},
                                                 {"size", coverage.size},
                                                 {"skew", coverage.skew},
                                                 {"cells", coverage.cells}};
  for (const auto& [name, value] : rows) {
    constexpr int kWidth = 20;
    const int filled = static_cast<int>(std::lround(value * kWidth));
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.resize(kWidth, '.');
    char line[96];
    std::snprintf(
        line, sizeof(line), "  %-5s [%s] %.2f\n", name, bar.c_str(), value);
    out += line;
  }
  return out;
}

}  // namespace stereocell::calib

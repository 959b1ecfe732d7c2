// A flat coloured point cloud: what the cloud files hold and what the
// stages after reprojection work on.
#pragma once

#include <opencv2/core.hpp>

#include <cstddef>
#include <string>
#include <vector>

namespace stereocell {

struct PointSet {
  std::vector<cv::Point3f> points;  // mm, in the frame named by `frame`
  std::vector<cv::Vec3b> colours;   // R, G, B; empty or one per point
  std::string frame = "rect_left";  // rect_left, table, ...

  std::size_t size() const { return points.size(); }
  bool has_colours() const { return !colours.empty(); }
};

}  // namespace stereocell

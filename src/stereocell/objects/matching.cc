#include "stereocell/objects/matching.h"

#include "stereocell/core/options.h"
#include "stereocell/objects/assignment.h"

#include <algorithm>
#include <cmath>

namespace stereocell::objects {

bool MatchOptions::Check(std::string* error) const {
  if (!(row_tolerance_px >= 0)) {
    return ViolatedConstraint(error,
                              "MatchOptions",
                              "row_tolerance_px",
                              row_tolerance_px,
                              "row_tolerance_px >= 0");
  }
  if (!(max_area_ratio >= 1)) {
    return ViolatedConstraint(error,
                              "MatchOptions",
                              "max_area_ratio",
                              max_area_ratio,
                              "max_area_ratio >= 1");
  }
  if (!(max_disparity_px > min_disparity_px)) {
    return ViolatedConstraint(error,
                              "MatchOptions",
                              "max_disparity_px",
                              max_disparity_px,
                              "max_disparity_px > min_disparity_px");
  }
  return true;
}

namespace {

// 0 for the same class, 1 for neighbouring classes, more for the rest.
int ClassDistance(ShapeClass a, ShapeClass b) {
  if (a == b) return 0;
  auto pair = [&](ShapeClass x, ShapeClass y) {
    return (a == x && b == y) || (a == y && b == x);
  };
  if (pair(ShapeClass::kSquare, ShapeClass::kRectangle) ||
      pair(ShapeClass::kCircle, ShapeClass::kEllipse)) {
    return 1;
  }
  // A top classified "other" in one view (a ragged outline) may still be
  // the same object; rows, disparity, size and colour must then agree.
  if (a == ShapeClass::kOther || b == ShapeClass::kOther) return 3;
  // Different classes: a top cut differently in the two views (a side
  // face of the same shade joined to it in one). Admissible at a cost
  // above any row or size mismatch of a same-class pair.
  return 5;
}

}  // namespace

MatchResult MatchObjects(const std::vector<Detection>& left,
                         const std::vector<Detection>& right,
                         const MatchOptions& o) {
  CheckOptionsOrThrow(o);
  constexpr double kForbidden = 1e6;
  std::vector<std::vector<double>> cost(
      left.size(), std::vector<double>(right.size(), kForbidden));
  for (std::size_t i = 0; i < left.size(); ++i) {
    const Shape& l = left[i].shape;
    for (std::size_t j = 0; j < right.size(); ++j) {
      const Shape& r = right[j].shape;
      const int classes = ClassDistance(l.shape, r.shape);
      const double size = std::max(l.size.width, r.size.width);
      const double dy = std::abs(l.centre.y - r.centre.y);
      if (dy > o.row_tolerance_px + 0.02 * size) continue;
      const double d = l.centre.x - r.centre.x;
      if (d < o.min_disparity_px || d > o.max_disparity_px) continue;
      const double ratio = std::max(l.area_px, r.area_px) /
                           std::max(1e-9, std::min(l.area_px, r.area_px));
      if (ratio > o.max_area_ratio) continue;
      const cv::Vec3d dc(left[i].colour[0] - right[j].colour[0],
                         left[i].colour[1] - right[j].colour[1],
                         left[i].colour[2] - right[j].colour[2]);
      cost[i][j] = dy + 10 * (ratio - 1) + 2 * classes + cv::norm(dc) / 20;
    }
  }
  const std::vector<int> assigned = SolveAssignment(cost, kForbidden);
  MatchResult result;
  std::vector<char> right_used(right.size(), 0);
  for (std::size_t i = 0; i < left.size(); ++i) {
    const int j = assigned[i];
    if (j < 0) {
      result.unmatched_left.push_back(static_cast<int>(i));
      continue;
    }
    right_used[j] = 1;
    result.matches.push_back({static_cast<int>(i),
                              j,
                              left[i].shape.centre.x - right[j].shape.centre.x,
                              cost[i][j]});
  }
  for (std::size_t j = 0; j < right.size(); ++j) {
    if (!right_used[j]) result.unmatched_right.push_back(static_cast<int>(j));
  }
  return result;
}

}  // namespace stereocell::objects

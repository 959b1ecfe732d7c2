// Left/right matching of detected tops in a rectified pair as an
// assignment problem (instead of the paper's sorted loop): a pair must
// have rows within a tolerance, a disparity inside the searched range and
// similar areas; classes should agree, and cost more the less they do
// (square/rectangle and circle/ellipse, which a top near a class boundary
// flips between views, little; "other" more; any other pair most: a top
// cut differently in the two views). Among the admissible pairs, the
// assignment of least total cost. Tops left without a partner are
// reported, not dropped.
#pragma once

#include "stereocell/objects/detection.h"

#include <vector>

namespace stereocell::objects {

struct MatchOptions {
  double row_tolerance_px = 3;   // plus 2 % of the top's size
  double max_area_ratio = 1.35;  // larger / smaller area
  double min_disparity_px = 0;
  double max_disparity_px = 1e9;
  bool Check(std::string* error) const;
};

struct ObjectMatch {
  int left = -1, right = -1;  // indices into the two detection lists
  double disparity_px = 0;    // x_left - x_right of the top centroids
  double cost = 0;
};

struct MatchResult {
  std::vector<ObjectMatch> matches;
  std::vector<int> unmatched_left, unmatched_right;
};

MatchResult MatchObjects(const std::vector<Detection>& left,
                         const std::vector<Detection>& right,
                         const MatchOptions& options);

}  // namespace stereocell::objects

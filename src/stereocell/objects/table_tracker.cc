#include "stereocell/objects/table_tracker.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"

#include <algorithm>
#include <cmath>

namespace stereocell::objects {

bool TableTrackOptions::Check(std::string* error) const {
  if (!(moved_mm > 0)) {
    return ViolatedConstraint(
        error, "TableTrackOptions", "moved_mm", moved_mm, "moved_mm > 0");
  }
  if (check_width_px < 64) {
    return ViolatedConstraint(error,
                              "TableTrackOptions",
                              "check_width_px",
                              check_width_px,
                              "check_width_px >= 64");
  }
  return true;
}

TableTracker::TableTracker(TableTrackOptions options) : options_(options) {
  CheckOptionsOrThrow(options_);
}

void TableTracker::Reset() {
  fitted_.reset();
  checked_.reset();
}

TablePlane TableTracker::Check(const cv::Mat& left,
                               const cv::Mat& right,
                               const StereoRig& rig,
                               const TablePlaneOptions& fit,
                               const TablePlane& start,
                               const std::string& name) const {
  TablePlaneOptions check = fit;
  check.fit.finest_level =
      std::max(1,
               static_cast<int>(std::lround(
                   left.cols / static_cast<double>(options_.check_width_px))));
  return RefineTablePlaneOfPair(left, right, rig, check, start, name, false);
}

TablePlane TableTracker::Update(const cv::Mat& left,
                                const cv::Mat& right,
                                const StereoRig& rig,
                                const TablePlaneOptions& fit,
                                const std::string& name) {
  moved_mm_ = 0;
  if (fitted_ && checked_) {
    try {
      const TablePlane now = Check(left, right, rig, fit, *checked_, name);
      moved_mm_ = TablePlanesApartMm(now, *checked_, rig);
      if (moved_mm_ <= options_.moved_mm) {
        how_ = "kept";
        return *fitted_;
      }
    } catch (const NotConverged&) {
    } catch (const InvalidInput&) {
    }
    how_ = "refit";
  } else {
    how_ = "fitted";
  }
  // A failed fit forgets the plane: the next frame starts afresh.
  Reset();
  TablePlane t = FitTablePlaneOfPair(left, right, rig, fit, name);
  fitted_ = t;
  // Without a check of its own frame the next one is fitted again.
  try {
    checked_ = Check(left, right, rig, fit, t, name);
  } catch (const NotConverged&) {
    checked_.reset();
  } catch (const InvalidInput&) {
    checked_.reset();
  }
  return t;
}

}  // namespace stereocell::objects

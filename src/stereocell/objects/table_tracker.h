// The table plane over a sequence of pairs from a fixed rig (the live
// cell): fitted once, then checked each frame and fitted afresh only when
// it moved. The check is the fit's last step alone (RefineTablePlaneOfPair)
// from the plane the check gave on the frame that was fitted, at a
// reduced resolution (check_width_px: 640 of the 1280 px real tables, a
// tenth of the fit's time); the fitted plane is kept while the checked one
// stays within moved_mm of where it was (a bumped rig, a pushed table
// move it farther), and a failed check fits afresh.
#pragma once

#include "stereocell/objects/table_plane.h"

#include <optional>
#include <string>

namespace stereocell::objects {

struct TableTrackOptions {
  // The plane counts as moved beyond this (mm of depth at an image corner
  // or the centre, between the checks): above the checks' scatter over one
  // table under different objects (up to about 4 mm at the corners over
  // the 18 real dev scenes, whose one-shot fits scatter as much) and below
  // the heights' tolerance.
  double moved_mm = 5;
  // The check's finest level: about this wide (px).
  int check_width_px = 640;
  bool Check(std::string* error) const;
};

class TableTracker {
 public:
  explicit TableTracker(TableTrackOptions options = {});
  // The plane of this pair: the one kept, or fitted (the first frame, or
  // when it moved). Throws as FitTablePlaneOfPair.
  TablePlane Update(const cv::Mat& left,
                    const cv::Mat& right,
                    const StereoRig& rectified_rig,
                    const TablePlaneOptions& fit,
                    const std::string& name);
  // How the last Update got its plane: "fitted" (nothing to start from),
  // "kept" or "refit" (it had moved, or the check failed).
  const std::string& how() const { return how_; }
  // How far the check put the plane from where it was (0 when fitted).
  double moved_mm() const { return moved_mm_; }
  // Forgets the plane: the next frame is fitted.
  void Reset();

 private:
  TablePlane Check(const cv::Mat& left,
                   const cv::Mat& right,
                   const StereoRig& rig,
                   const TablePlaneOptions& fit,
                   const TablePlane& start,
                   const std::string& name) const;
  TableTrackOptions options_;
  std::optional<TablePlane> fitted_;   // what Update gives while kept
  std::optional<TablePlane> checked_;  // the check on the fitted frame
  std::string how_;
  double moved_mm_ = 0;
};

}  // namespace stereocell::objects

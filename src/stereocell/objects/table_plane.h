// The table plane of a rectified pair, in millimetres: the disparity plane
// fitted to the whole pair (stereo/disparity_plane.h) turned into a plane
// of the left rectified frame with the rig, and checked against what a
// table under a rig can be: it faces the cameras (tilted at most
// max_tilt_deg from the optical axis) and lies within the working range.
// Works on a plain table, where matched points are too few to fit one.
#pragma once

#include "stereocell/cloud/plane_fit.h"
#include "stereocell/core/stereo_rig.h"
#include "stereocell/stereo/disparity_plane.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <string>

namespace stereocell::objects {

struct TablePlaneOptions {
  double min_distance_mm = 250;   // the working range, along the optical
  double max_distance_mm = 3000;  // axis at the image centre
  // Normal against the optical axis: a table seen more obliquely than this
  // from a rig above it is not a work table (a wall, a box's side is).
  double max_tilt_deg = 45;
  stereo::DisparityPlaneOptions fit;  // its range is set from the above
  bool Check(std::string* error) const;
};

// A table plane and how it was found.
struct TablePlane {
  cloud::Plane plane;                // left rectified frame, mm
  stereo::DisparityPlane disparity;  // the same plane in disparity
  // "pair" (fitted to the images), "cloud" (RANSAC on matched points),
  // "board" (a registered table file), "given" (a plane or a distance).
  std::string method;
  double distance_mm = 0;       // along the optical axis at the image centre
  double distance_sd_mm = 0;    // from the fit's covariance
  double halves_spread_mm = 0;  // left and right image halves apart
  double tilt_deg = 0;          // normal against the optical axis
  double support = 0;           // share of the image the plane explains
};

// Throws NotConverged (naming `name`) when the pair shows no plane, and
// InvalidInput when the plane found is not a table (behind the cameras,
// outside the working range, or tilted past max_tilt_deg).
TablePlane FitTablePlaneOfPair(const cv::Mat& left,
                               const cv::Mat& right,
                               const StereoRig& rectified_rig,
                               const TablePlaneOptions& options,
                               const std::string& name);

// Whether `table` can be a work table under the rig: within the working
// range at the image centre and tilted at most max_tilt_deg; *why says
// what is wrong when not.
bool PlausibleTable(const TablePlane& table,
                    const TablePlaneOptions& options,
                    std::string* why);

// The disparity plane of a metric one (left rectified frame) for `rig`.
stereo::DisparityPlane DisparityOfPlane(const cloud::Plane& plane,
                                        const StereoRig& rectified_rig);
// The metric plane of a disparity plane for `rig` (offset_mm > 0: the
// cameras on its positive side); throws InvalidInput when the plane has
// no positive disparity at the image's corners (not in front of both).
cloud::Plane PlaneOfDisparity(const stereo::DisparityPlane& disparity,
                              const StereoRig& rectified_rig);

// Depth along the optical axis of `plane` at pixel (x, y), and its tilt.
double PlaneDepthAt(const cloud::Plane& plane,
                    const StereoRig& rectified_rig,
                    double x,
                    double y);
double PlaneTiltDeg(const cloud::Plane& plane);

// A table plane as the user gave it (a plane or a registered table) or as
// the cloud gave it, with the same figures.
TablePlane DescribeTablePlane(const cloud::Plane& plane,
                              const StereoRig& rectified_rig,
                              const std::string& method);

// {"method", "normal", "offset_mm", "distance_mm", "distance_sd_mm",
//  "halves_spread_mm", "tilt_deg", "support", "disparity": {a, b, c}}.
nlohmann::json TablePlaneJson(const TablePlane& table);

}  // namespace stereocell::objects

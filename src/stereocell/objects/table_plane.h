// The table plane of a rectified pair, in millimetres: the disparity plane
// fitted to the whole pair (stereo/disparity_plane.h) turned into a plane
// of the left rectified frame with the rig, and checked against what a
// table under a rig can be: it faces the cameras (tilted at most
// max_tilt_deg from the optical axis) and lies within the working range.
// Works on a plain table, where matched points are too few to fit one.
#pragma once

#include "stereocell/calib/board.h"
#include "stereocell/cloud/plane_fit.h"
#include "stereocell/core/stereo_rig.h"
#include "stereocell/stereo/disparity_plane.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <utility>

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
  double distance_sd_mm = 0;    // standard uncertainty at the centre
  double halves_spread_mm = 0;  // left and right image halves apart
  double tilt_deg = 0;          // normal against the optical axis
  double support = 0;           // share of the image the plane explains
  // The table frame registered with it (table_from_camera), if any.
  std::optional<std::pair<cv::Matx33d, cv::Vec3d>> frame;
};

// A table registered once per cell: a calibration board lying flat on it,
// seen by the rectified pair. Its inner corners, found in both images and
// triangulated, give the plane (least squares) and a frame: origin at the
// inner corner at the end of the board nearer the left image's top-left
// corner, x along the board's rows, z up towards the cameras.
struct RegisteredTable {
  TablePlane table;  // method "board", frame set
  int corners = 0;
  double plane_rms_mm = 0;  // of the corners off the plane
  // The board's square as triangulated, against the one given: a check of
  // the rig's scale (baseline) and of --square-mm.
  double square_mm_measured = 0;
  double square_mm_given = 0;
  // The rig's rectifying rotation of the left camera, to relate the left
  // rectified frame above to the left camera's own.
  cv::Matx33d rect_left_from_left = cv::Matx33d::eye();
};

// Throws InvalidInput (naming `name`) when the board is not found in both
// images or its corners do not lie on a plane facing the cameras.
RegisteredTable RegisterTable(const cv::Mat& left_rectified,
                              const cv::Mat& right_rectified,
                              const StereoRig& rectified_rig,
                              const calib::BoardSpec& board,
                              const std::string& name);

// table.yaml: the plane (left rectified frame) and the frame, the board
// and the checks. ReadTableFile throws InvalidInput naming the file when
// it is not one (or nests past 64 levels, or is over 1 MiB); with a rig
// (may be null) the plane's disparity and distance are filled in too.
void WriteTableFile(const std::string& path, const RegisteredTable& t);
TablePlane ReadTableFile(const std::string& path,
                         const StereoRig* rectified_rig);

// Throws NotConverged (naming `name`) when the pair shows no plane, and
// InvalidInput when the plane found is not a table (behind the cameras,
// outside the working range, or tilted past max_tilt_deg).
TablePlane FitTablePlaneOfPair(const cv::Mat& left,
                               const cv::Mat& right,
                               const StereoRig& rectified_rig,
                               const TablePlaneOptions& options,
                               const std::string& name);

// The table plane of a pair near `start` (the last frame's, in a sequence
// from a fixed rig): the fit's last step alone from there
// (stereo::RefineDisparityPlane), a fraction of its time. Throws as
// FitTablePlaneOfPair does; the caller compares the result with `start`
// (TablePlanesApartMm) and fits afresh when it moved. Without
// `uncertainty`, distance_sd_mm and halves_spread_mm are 0.
TablePlane RefineTablePlaneOfPair(const cv::Mat& left,
                                  const cv::Mat& right,
                                  const StereoRig& rectified_rig,
                                  const TablePlaneOptions& options,
                                  const TablePlane& start,
                                  const std::string& name,
                                  bool uncertainty = true);

// How far apart two table planes are: the largest difference of their
// depths (mm, along the optical axis) at the image's corners and centre.
double TablePlanesApartMm(const TablePlane& a,
                          const TablePlane& b,
                          const StereoRig& rectified_rig);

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

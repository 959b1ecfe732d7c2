// The objects of a stage in 3D from matched tops: disparity (the median
// dense disparity inside the top where the matcher measured most of it,
// else the shift that best aligns the top's outline between the views,
// else the top centroids' difference), Z = f B / d from the rig, and
// the height above the table: from the fitted table plane when there is
// one, else stage distance - Z. Positions in the table frame (z up,
// origin on the table under the left camera centre), sizes in mm.
#pragma once

#include "stereocell/cloud/plane_fit.h"
#include "stereocell/core/stereo_rig.h"
#include "stereocell/objects/matching.h"
#include "stereocell/stereo/disparity_plane.h"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace stereocell::objects {

// The table under the objects, in the left rectified frame.
struct StageModel {
  std::optional<cloud::Plane> plane;  // fitted to a cloud, or given
  bool plane_given = false;           // by the user, not fitted
  double stage_distance_mm = 0;       // given (0 = not given)
  // The left camera's viewing direction in the rectified frame
  // (rect_left_from_left * z): a stage distance is measured along it, as
  // with a tape from a camera mounted looking straight down. The rectified
  // z axis instead would tilt the table by the rectification's rotation
  // (on the rendered stages: height errors mean 2.06 / max 5.34 mm against
  // 1.68 / 4.99 mm along the camera's axis).
  cv::Vec3d down_axis{0, 0, 1};
  // A table frame given with the plane (a registered board's: origin at
  // its first corner, x along its rows): table_from_camera. Without it the
  // frame follows from the plane (cloud::TableFrameOf).
  std::optional<std::pair<cv::Matx33d, cv::Vec3d>> frame;
  // The plane the heights are measured from: the fitted one, else the
  // plane across down_axis at the stage distance. Throws
  // InvalidConfiguration when there is neither.
  cloud::Plane Reference() const;
};

struct StageObject {
  ShapeClass shape = ShapeClass::kOther;
  double confidence = 0;
  double disparity_px = 0;
  std::string disparity_method;  // "dense median", "aligned", "centroid"
  double z_mm = 0;               // of the top centre, rectified left frame
  double height_mm = 0;          // above the reference plane
  // The spread of the top's height over its pixels (1.4826 MAD), NaN
  // unknown.
  double height_spread_mm = NAN;
  int height_blocks = 0;  // pixels that measured it
  // Also stage distance - Z when a plane was fitted and a distance given.
  std::optional<double> height_from_distance_mm;
  cv::Vec3d top_centre_camera_mm;  // rectified left frame
  cv::Vec3d centre_table_mm;       // footprint centre at half height
  std::vector<double> size_mm;     // diameter | side | width, length
  // The top's corners in the table frame (at the top's height), for
  // polygons; empty for round tops.
  std::vector<cv::Vec3d> top_vertices_table_mm;
  cv::Vec3b colour_rgb;       // of the top in the left image
  double yaw_deg = 0;         // table frame, about z
  int left = -1, right = -1;  // detection indices
};

struct StageObjects {
  std::vector<StageObject> objects;
  std::vector<int> unmatched_left, unmatched_right;
  cloud::Plane reference;
  cv::Matx33d table_from_camera_rotation = cv::Matx33d::eye();
  cv::Vec3d table_from_camera_translation_mm{0, 0, 0};
};

// `disparity` (may be empty): the dense map of the left rectified image,
// NaN invalid. The rectified images (may be empty) refine the disparity
// of tops the dense map does not cover by aligning each top's outline.
StageObjects LocateObjects(const std::vector<Detection>& left,
                           const std::vector<Detection>& right,
                           const MatchResult& matches,
                           const StereoRig& rectified_rig,
                           const StageModel& stage,
                           const cv::Mat& disparity = cv::Mat(),
                           const cv::Mat& left_image = cv::Mat(),
                           const cv::Mat& right_image = cv::Mat());

// The height of a top on a known table, by a sweep of planes parallel to
// the table: at height H its disparity is k (d_table(x, y) + doffs) -
// doffs with k = offset / (offset - H), so the right image warped by it
// matches the left one over the top (its outline where it meets the
// sides or the table, its texture, its rim). Zero-mean truncated colour
// differences over the top and a 2 px ring, every half pixel of disparity
// from -10 mm to max_height_mm, a parabola through the best three.
struct HeightSweep {
  double height_mm = NAN;
  double disparity_px = NAN;  // of the top
  double spread_mm = NAN;
  int blocks = 0;  // pixels that measured it (dense)
};
HeightSweep SweepTopHeight(const cv::Mat& left_image,
                           const cv::Mat& right_image,
                           const Detection& top,
                           const cloud::Plane& table,
                           const stereo::DisparityPlane& table_disparity,
                           const StereoRig& rectified_rig,
                           double max_height_mm);

// The objects on a known table: every left top, its height from the
// dense disparity over its blob (each measured pixel's height above the
// table; the top is the highest fifth: their median, and its spread),
// else by SweepTopHeight; paired with the right top found where that
// height puts it (the class then agreed between the views as in
// LocateObjects). A top neither can measure is reported unmatched.
StageObjects LocateOnTable(const std::vector<Detection>& left,
                           const std::vector<Detection>& right,
                           const StereoRig& rectified_rig,
                           const StageModel& stage,
                           const stereo::DisparityPlane& table_disparity,
                           const cv::Mat& disparity,
                           const cv::Mat& left_image,
                           const cv::Mat& right_image,
                           double max_height_mm);

// objects.json: every object (class, height_mm, centre_mm in the table
// frame, size_mm, yaw_deg, disparity_px, z_mm, confidence, the left and
// right pixel geometry), the unmatched tops, the stage distance, the
// reference plane and the frames.
nlohmann::json StageObjectsJson(const StageObjects& result,
                                const std::vector<Detection>& left,
                                const std::vector<Detection>& right,
                                const StereoRig& rectified_rig,
                                const StageModel& stage);

}  // namespace stereocell::objects

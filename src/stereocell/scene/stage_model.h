// The 3D model of the stage that a robot controller uses, built from the
// objects found on it (objects.json of `stereocell objects`): each object
// a solid standing on the table (a prism over its top's corners: box,
// triangular prism; a cylinder, circular or elliptic, for a round top;
// its height), the table a slab under them; the model as a mesh (MeshLab),
// as surface points (the .xyz of the top-down stereo paper), as a pick
// list (top centre, approach along the table normal, yaw, gripper
// opening), in the table frame or a robot's.
#pragma once

#include "stereocell/core/point_set.h"
#include "stereocell/core/triangle_mesh.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

namespace stereocell::scene {

struct SceneObject {
  std::string cls;        // circle, ellipse, square, ...
  cv::Point2d centre_mm;  // table frame
  double height_mm = 0;
  std::vector<double> size_mm;  // as in objects.json
  double yaw_deg = 0;
  std::vector<cv::Point2d> corners_mm;  // of the top (polygons)
  cv::Vec3b colour_rgb{180, 180, 180};
  double confidence = 0;
  // The top's centre in the left rectified camera frame, when objects.json
  // gives it: unlike the table frame, it does not move with the plane.
  std::optional<cv::Point3d> top_camera_mm;
};

// NOLINTNEXTLINE(bugprone-exception-escape): nlohmann::json members.
struct StageScene {
  std::vector<SceneObject> objects;
  nlohmann::json table_plane;  // as objects.json gives it
  double stage_distance_mm = 0;
  nlohmann::json frames;  // as objects.json gives them
};

// Reads what `stereocell objects` wrote; throws InvalidInput naming
// `name` when a field is missing or wrong.
StageScene SceneFromObjectsJson(const nlohmann::json& objects,
                                const std::string& name);

// objects.json carried into another table frame (a registered table's:
// `table_from_camera` from the left rectified frame, and its plane): every
// object's top centre and top corners through the camera frame, its
// height the top centre's distance above the new plane, its yaw turned
// with it, the footprint centre under the top at half height;
// frames.table_from_camera, table_plane and stage_distance_source
// ("registered table") follow. Throws InvalidInput naming `name` when
// objects.json has no table_from_camera to start from.
nlohmann::json ReframeObjects(const nlohmann::json& objects,
                              const cv::Matx33d& table_from_camera,
                              const cv::Vec3d& table_from_camera_mm,
                              const cv::Vec3d& plane_normal,
                              double plane_offset_mm,
                              const std::string& name);

// One object as a closed solid from z = 0 to its height (table frame).
TriangleMesh SolidOf(const SceneObject& object, int round_segments = 48);

// The table slab (10 mm thick, top 0.1 mm under z = 0, the objects'
// extent plus a margin) and every solid.
TriangleMesh StageMesh(const StageScene& scene, double margin_mm = 60);

// Points on the solids' and the table's visible surfaces (tops and sides;
// the table's top) every `spacing_mm`, coloured.
PointSet StagePoints(const StageScene& scene, double spacing_mm = 2);

// A 4x4 rigid transform from a text or JSON file of 16 numbers (row by
// row); throws InvalidInput naming the file unless the last row is
// 0 0 0 1 and the rotation orthonormal.
cv::Matx44d ReadRigidTransform(const std::string& path);

// Per object: the top centre, the approach direction (down the table
// normal), the yaw, the object's width across the grip and the gripper
// opening (width + 2 * clearance_mm), all through robot_from_table.
nlohmann::json PickList(const StageScene& scene,
                        const cv::Matx44d& robot_from_table,
                        double clearance_mm = 10);

// pick.json: {"frame": "robot" or "table", "robot_from_table" (4x4),
// "units": "mm", "picks": PickList}.
nlohmann::json PickFile(const StageScene& scene,
                        const cv::Matx44d& robot_from_table,
                        bool in_robot_frame,
                        double clearance_mm = 10);

// A top-down picture of the model (table frame, x right, y up), the
// objects coloured, labelled with class and height.
cv::Mat TopViewPicture(const StageScene& scene, double px_per_mm = 1.5);

}  // namespace stereocell::scene

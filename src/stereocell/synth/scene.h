// A synthetic work stage: a table plane, simple solids standing on it, and
// optional walls, with procedural textures; plus exact ray intersection.
//
// Frame: the table frame (millimetres): the table is the plane z = 0, z up
// towards the cameras, origin under the left camera's optical centre.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace stereocell::synth {

enum class ObjectType { kBox, kCylinder, kPrism };
// "box", "cylinder", "prism".
const char* ObjectTypeName(ObjectType type);

// kHigh: noise-textured table and objects; kLow: flat colours with a faint
// shading of the table; kPlain: a white table without any texture, lit by a
// lamp (falling off with distance, objects casting shadows), as real tables
// are.
enum class TextureKind { kHigh, kLow, kPlain };
// "high", "low", "plain".
const char* TextureKindName(TextureKind kind);

struct StageObject {
  ObjectType type = ObjectType::kBox;
  cv::Point2d centre_mm;  // of the footprint, table frame
  // Box: width (local x) and length (local y). Cylinder: size.x = diameter.
  // Prism: an equilateral triangle with side size.x.
  cv::Point2d size_mm{50, 50};
  double height_mm = 40;
  double yaw_deg = 0;  // rotation of local x from table x, about z
  cv::Vec3d colour;    // base colour, BGR in [0, 1]
  uint32_t texture_seed = 1;

  // The footprint as a convex polygon (CCW, table frame); a cylinder gives
  // its circumscribed 32-gon.
  std::vector<cv::Point2d> Footprint() const;
  // Top face class: "square", "rectangle", "circle" or "triangle".
  std::string TopShape() const;
};

struct Wall {
  // The wall is the vertical plane n . (x, y) + offset_mm = 0, from z = 0
  // to height_mm; the stage is on the side where n . (x, y) + offset_mm > 0
  // (n points towards the stage).
  cv::Point2d normal;  // unit, pointing towards the stage centre
  double offset_mm = 0;
  double height_mm = 300;
};

// A printed chessboard (for calibration views): inner corner (c, r) at
// (c * square_mm, r * square_mm, 0) in the board frame, a white margin
// around the (cols + 1) x (rows + 1) squares.
struct BoardTarget {
  int cols = 9, rows = 6;
  double square_mm = 25;
  double margin_mm = 20;
  // Any other board (ChArUco, circle grids): its printed page, 8-bit gray,
  // `print_px_per_mm` pixels a mm, its top-left pixel at `print_origin_mm`
  // of the board frame (calib::DrawBoard's page). Empty: the chessboard
  // above, shaded exactly.
  cv::Mat print;
  double print_px_per_mm = 0;
  cv::Point2d print_origin_mm;
  cv::Matx33d table_from_board_rotation = cv::Matx33d::eye();
  cv::Vec3d table_from_board_translation_mm;
};

struct Scene {
  TextureKind table_texture = TextureKind::kHigh;
  uint32_t table_seed = 1;
  cv::Vec3d table_colour{0.55, 0.6, 0.62};
  std::vector<StageObject> objects;
  std::vector<Wall> walls;
  std::optional<BoardTarget> board;
  // Direction towards the light (table frame, unit), for Lambert shading.
  cv::Vec3d light_direction{0.3, -0.2, 0.93};
  // A lamp instead (table frame, mm): Lambert shading falling off with the
  // square of the distance (1 at lamp_reference_mm), and shadows.
  std::optional<cv::Vec3d> lamp_mm;
  double lamp_reference_mm = 1000;
};

// What a ray hits first.
struct Hit {
  double distance = 0;  // along the (unit) ray, mm
  cv::Vec3d point;      // table frame
  cv::Vec3d normal;     // unit, facing the ray
  // Index into Scene::objects; kTable, kBoard, or kFirstWall - k for wall k.
  int object = -1;
  static constexpr int kTable = -1;
  static constexpr int kBoard = -2;
  static constexpr int kFirstWall = -3;
};

// Ray casting against a scene, with per-object data precomputed.
// Thread-safe (const after construction).
// A side of a footprint as a vertical plane: inside where
// normal . p <= offset.
struct EdgePlane {
  cv::Vec3d normal;
  double offset = 0;
};

class SceneTracer {
 public:
  explicit SceneTracer(const Scene& scene);

  // First intersection with t > 1e-6 of origin + t * direction (direction
  // unit length), or nothing when the ray leaves the stage.
  std::optional<Hit> Intersect(const cv::Vec3d& origin,
                               const cv::Vec3d& direction) const;
  // Shaded colour (BGR, [0, 1]) of a hit point.
  cv::Vec3d Shade(const Hit& hit) const;

  const Scene& scene() const { return scene_; }

 private:
  const Scene& scene_;
  std::vector<std::vector<EdgePlane>> sides_;  // of each object's footprint
};

}  // namespace stereocell::synth

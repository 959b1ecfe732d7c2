#include "stereocell/synth/scene.h"

#include "stereocell/synth/texture.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace stereocell::synth {
namespace {

constexpr double kEps = 1e-6;
constexpr double kInf = std::numeric_limits<double>::infinity();

cv::Point2d Rotate(const cv::Point2d& p, double yaw_rad) {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  return {c * p.x - s * p.y, s * p.x + c * p.y};
}

// Ray against a vertical convex prism (footprint CCW, z in [0, h]) by
// clipping the ray with each bounding plane (Cyrus-Beck).
std::optional<std::pair<double, cv::Vec3d>> IntersectPrism(
    const std::vector<EdgePlane>& sides,
    double height,
    const cv::Vec3d& o,
    const cv::Vec3d& d) {
  double t_enter = -kInf, t_exit = kInf;
  cv::Vec3d enter_normal;
  auto clip = [&](const cv::Vec3d& n, double offset) {
    // Inside: n . p <= offset.
    const double nd = n.dot(d), no = n.dot(o);
    if (std::abs(nd) < 1e-15) return no <= offset;
    const double t = (offset - no) / nd;
    if (nd < 0) {
      if (t > t_enter) {
        t_enter = t;
        enter_normal = n;
      }
    } else {
      t_exit = std::min(t_exit, t);
    }
    return true;
  };
  for (const EdgePlane& side : sides) {
    if (!clip(side.normal, side.offset)) return std::nullopt;
  }
  if (!clip({0, 0, 1}, height)) return std::nullopt;
  if (!clip({0, 0, -1}, 0)) return std::nullopt;
  if (t_enter > t_exit || t_exit <= kEps || t_enter <= kEps) {
    return std::nullopt;
  }
  return std::make_pair(t_enter, enter_normal);
}

std::optional<std::pair<double, cv::Vec3d>> IntersectCylinder(
    const StageObject& object, const cv::Vec3d& o, const cv::Vec3d& d) {
  const double r = object.size_mm.x / 2, h = object.height_mm;
  const double ox = o[0] - object.centre_mm.x, oy = o[1] - object.centre_mm.y;
  double best = kInf;
  cv::Vec3d normal;
  // Top cap.
  if (d[2] < 0) {
    const double t = (h - o[2]) / d[2];
    const double x = ox + t * d[0], y = oy + t * d[1];
    if (t > kEps && x * x + y * y <= r * r) {
      best = t;
      normal = {0, 0, 1};
    }
  }
  // Side.
  const double a = d[0] * d[0] + d[1] * d[1];
  if (a > 1e-15) {
    const double b = 2 * (ox * d[0] + oy * d[1]);
    const double c = ox * ox + oy * oy - r * r;
    const double disc = b * b - 4 * a * c;
    if (disc >= 0) {
      const double t = (-b - std::sqrt(disc)) / (2 * a);
      const double z = o[2] + t * d[2];
      if (t > kEps && t < best && z >= 0 && z <= h) {
        best = t;
        normal = {(ox + t * d[0]) / r, (oy + t * d[1]) / r, 0};
      }
    }
  }
  if (best == kInf) return std::nullopt;
  return std::make_pair(best, normal);
}

}  // namespace

const char* ObjectTypeName(ObjectType type) {
  switch (type) {
    case ObjectType::kBox:
      return "box";
    case ObjectType::kCylinder:
      return "cylinder";
    case ObjectType::kPrism:
      return "prism";
  }
  return "?";
}

const char* TextureKindName(TextureKind kind) {
  switch (kind) {
    case TextureKind::kHigh:
      return "high";
    case TextureKind::kLow:
      return "low";
    case TextureKind::kPlain:
      return "plain";
  }
  return "?";
}

std::vector<cv::Point2d> StageObject::Footprint() const {
  std::vector<cv::Point2d> local;
  switch (type) {
    case ObjectType::kBox: {
      const double w = size_mm.x / 2, l = size_mm.y / 2;
      local = {{-w, -l}, {w, -l}, {w, l}, {-w, l}};
      break;
    }
    case ObjectType::kCylinder: {
      const double r = size_mm.x / 2 / std::cos(M_PI / 32);
      for (int i = 0; i < 32; ++i) {
        local.emplace_back(r * std::cos(2 * M_PI * i / 32),
                           r * std::sin(2 * M_PI * i / 32));
      }
      break;
    }
    case ObjectType::kPrism: {
      // Equilateral triangle with its centroid at the centre.
      const double radius = size_mm.x / std::sqrt(3.0);
      for (int i = 0; i < 3; ++i) {
        const double angle = M_PI / 2 + 2 * M_PI * i / 3;
        local.emplace_back(radius * std::cos(angle), radius * std::sin(angle));
      }
      break;
    }
  }
  std::vector<cv::Point2d> out;
  const double yaw = yaw_deg * M_PI / 180;
  for (const auto& p : local) out.push_back(Rotate(p, yaw) + centre_mm);
  return out;
}

std::string StageObject::TopShape() const {
  switch (type) {
    case ObjectType::kBox:
      return std::abs(size_mm.x - size_mm.y) < 1e-9 ? "square" : "rectangle";
    case ObjectType::kCylinder:
      return "circle";
    case ObjectType::kPrism:
      return "triangle";
  }
  return "other";
}

SceneTracer::SceneTracer(const Scene& scene) : scene_(scene) {
  // The side planes of each footprint, once: per ray they cost a square
  // root an edge.
  for (const auto& object : scene.objects) {
    const std::vector<cv::Point2d> footprint = object.Footprint();
    std::vector<EdgePlane> sides;
    const std::size_t n = footprint.size();
    for (std::size_t i = 0; i < n; ++i) {
      const cv::Point2d a = footprint[i], b = footprint[(i + 1) % n];
      // Outward normal of a CCW edge.
      cv::Vec3d normal(b.y - a.y, a.x - b.x, 0);
      normal /= cv::norm(normal);
      sides.push_back({normal, normal[0] * a.x + normal[1] * a.y});
    }
    sides_.push_back(std::move(sides));
  }
}

std::optional<Hit> SceneTracer::Intersect(const cv::Vec3d& origin,
                                          const cv::Vec3d& direction) const {
  const Scene& scene = scene_;
  Hit best;
  best.distance = kInf;
  auto consider = [&](double t, const cv::Vec3d& normal, int id) {
    if (t > kEps && t < best.distance) {
      best.distance = t;
      best.normal = normal;
      best.object = id;
    }
  };
  if (direction[2] < 0) {
    consider(-origin[2] / direction[2], {0, 0, 1}, Hit::kTable);
  }
  if (scene.board) {
    const BoardTarget& b = *scene.board;
    // The board plane in board coordinates: z = 0.
    const cv::Matx33d board_from_table = b.table_from_board_rotation.t();
    const cv::Vec3d o =
        board_from_table * (origin - b.table_from_board_translation_mm);
    const cv::Vec3d d = board_from_table * direction;
    if (std::abs(d[2]) > 1e-12) {
      const double t = -o[2] / d[2];
      const double x = o[0] + t * d[0], y = o[1] + t * d[1];
      const double lo = -b.square_mm - b.margin_mm;
      const bool on_board =
          b.print.empty()
              ? x >= lo && y >= lo && x <= b.cols * b.square_mm + b.margin_mm &&
                    y <= b.rows * b.square_mm + b.margin_mm
              : x >= b.print_origin_mm.x && y >= b.print_origin_mm.y &&
                    x < b.print_origin_mm.x +
                            b.print.cols / b.print_px_per_mm &&
                    y < b.print_origin_mm.y + b.print.rows / b.print_px_per_mm;
      if (on_board) {
        cv::Vec3d normal = b.table_from_board_rotation * cv::Vec3d(0, 0, 1);
        if (normal.dot(direction) > 0) normal = -normal;
        consider(t, normal, Hit::kBoard);
      }
    }
  }
  for (std::size_t k = 0; k < scene.walls.size(); ++k) {
    const Wall& wall = scene.walls[k];
    const double nd =
        wall.normal.x * direction[0] + wall.normal.y * direction[1];
    if (nd >= 0) continue;  // moving away from the wall
    const double t = -(wall.normal.x * origin[0] + wall.normal.y * origin[1] +
                       wall.offset_mm) /
                     nd;
    const double z = origin[2] + t * direction[2];
    if (z >= 0 && z <= wall.height_mm) {
      consider(t,
               {wall.normal.x, wall.normal.y, 0},
               Hit::kFirstWall - static_cast<int>(k));
    }
  }
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const StageObject& object = scene.objects[i];
    const auto hit =
        object.type == ObjectType::kCylinder
            ? IntersectCylinder(object, origin, direction)
            : IntersectPrism(sides_[i], object.height_mm, origin, direction);
    if (hit) consider(hit->first, hit->second, static_cast<int>(i));
  }
  if (best.distance == kInf) return std::nullopt;
  best.point = origin + best.distance * direction;
  return best;
}

cv::Vec3d SceneTracer::Shade(const Hit& hit) const {
  const Scene& scene = scene_;
  const cv::Vec3d& p = hit.point;
  cv::Vec3d albedo;
  if (hit.object == Hit::kBoard) {
    // Printed board: flat, evenly lit (matte paper), black and white.
    const BoardTarget& b = *scene.board;
    const cv::Vec3d q = b.table_from_board_rotation.t() *
                        (p - b.table_from_board_translation_mm);
    if (!b.print.empty()) {
      // The page's pixel under the sample (supersampling anti-aliases).
      const int u = std::clamp(
          static_cast<int>((q[0] - b.print_origin_mm.x) * b.print_px_per_mm),
          0,
          b.print.cols - 1);
      const int v = std::clamp(
          static_cast<int>((q[1] - b.print_origin_mm.y) * b.print_px_per_mm),
          0,
          b.print.rows - 1);
      const double level = 0.08 + 0.84 * b.print.at<uchar>(v, u) / 255.0;
      return {level, level, level};
    }
    const double x = q[0] / b.square_mm, y = q[1] / b.square_mm;
    const bool on_squares = x >= -1 && y >= -1 && x < b.cols && y < b.rows;
    const bool black = on_squares && (static_cast<int>(std::floor(x)) +
                                      static_cast<int>(std::floor(y))) %
                                             2 ==
                                         0;
    const double level = black ? 0.08 : 0.92;
    return {level, level, level};
  }
  if (hit.object == Hit::kTable) {
    const double t =
        scene.table_texture == TextureKind::kHigh
            ? 0.2 + 0.8 * Fractal(p[0], p[1], 6.0, 4, scene.table_seed)
        : scene.table_texture == TextureKind::kLow
            ? 0.93 + 0.07 * ValueNoise(p[0] / 400, p[1] / 400, scene.table_seed)
            : 1.0;
    albedo = scene.table_colour * t;
  } else if (hit.object <= Hit::kFirstWall) {
    const int k = Hit::kFirstWall - hit.object;
    // Walls: texture along the wall and up it.
    const Wall& wall = scene.walls[static_cast<std::size_t>(k)];
    const double along = -wall.normal.y * p[0] + wall.normal.x * p[1];
    albedo =
        cv::Vec3d(0.7, 0.68, 0.62) *
        (0.3 + 0.7 * Fractal(along, p[2], 8.0, 4, scene.table_seed + 101u + k));
  } else {
    const StageObject& object =
        scene.objects[static_cast<std::size_t>(hit.object)];
    const cv::Point2d local = Rotate(cv::Point2d(p[0], p[1]) - object.centre_mm,
                                     -object.yaw_deg * M_PI / 180);
    const double t = scene.table_texture == TextureKind::kHigh
                         ? 0.35 + 0.65 * Fractal(local.x + 0.7 * p[2],
                                                 local.y - 1.3 * p[2],
                                                 5.0,
                                                 4,
                                                 object.texture_seed)
                         : 1.0;
    albedo = object.colour * t;
  }
  if (scene.lamp_mm) {
    const cv::Vec3d to_lamp = *scene.lamp_mm - p;
    const double r = cv::norm(to_lamp);
    const cv::Vec3d l = to_lamp / r;
    double direct = std::max(0.0, hit.normal.dot(l));
    if (direct > 0) {
      const auto blocker = Intersect(p + 1e-3 * hit.normal, l);
      if (blocker && blocker->distance < r) direct = 0;  // in shadow
    }
    const double falloff =
        scene.lamp_reference_mm * scene.lamp_reference_mm / (r * r);
    // Light from the room as well: shadows are darker, not black.
    return albedo * (0.5 + 0.5 * direct * falloff);
  }
  const double diffuse = std::max(0.0, hit.normal.dot(scene.light_direction));
  return albedo * (0.35 + 0.65 * diffuse);
}

}  // namespace stereocell::synth

#include "stereocell/scene/stage_model.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace stereocell::scene {
namespace {

// The outline of an object's footprint, counter-clockwise seen from above.
std::vector<cv::Point2d> Footprint(const SceneObject& o, int segments) {
  std::vector<cv::Point2d> ring;
  const bool round = o.cls == "circle" || o.cls == "ellipse";
  const double yaw = o.yaw_deg * CV_PI / 180;
  auto place = [&](double x, double y) {
    ring.emplace_back(o.centre_mm.x + x * std::cos(yaw) - y * std::sin(yaw),
                      o.centre_mm.y + x * std::sin(yaw) + y * std::cos(yaw));
  };
  if (!round && o.corners_mm.size() >= 3) {
    ring = o.corners_mm;
  } else if (o.cls == "square" || o.cls == "rectangle") {
    // No corners given: the box of its size, turned by its yaw.
    const double a = o.size_mm[0] / 2;
    const double b = o.size_mm.size() > 1 ? o.size_mm[1] / 2 : a;
    place(a, b);
    place(-a, b);
    place(-a, -b);
    place(a, -b);
  } else if (o.cls == "triangle") {
    const double r = o.size_mm[0] / std::sqrt(3.0);  // circumradius
    for (int k = 0; k < 3; ++k) {
      place(r * std::cos(2 * CV_PI * k / 3), r * std::sin(2 * CV_PI * k / 3));
    }
  } else {
    const double a = o.size_mm.empty() ? 10 : o.size_mm[0] / 2;
    const double b = o.size_mm.size() > 1 ? o.size_mm[1] / 2 : a;
    for (int k = 0; k < segments; ++k) {
      const double t = 2 * CV_PI * k / segments;
      place(a * std::cos(t), b * std::sin(t));
    }
  }
  double area = 0;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const cv::Point2d& p = ring[i];
    const cv::Point2d& q = ring[(i + 1) % ring.size()];
    area += p.x * q.y - q.x * p.y;
  }
  if (area < 0) std::reverse(ring.begin(), ring.end());
  return ring;
}

// A prism over a convex counter-clockwise ring, from z0 to z1.
TriangleMesh Prism(const std::vector<cv::Point2d>& ring,
                   double z0,
                   double z1,
                   const cv::Vec3b& colour,
                   const cv::Vec3b& top_colour) {
  TriangleMesh m;
  const int n = static_cast<int>(ring.size());
  for (const auto& p : ring) {
    m.vertices.emplace_back(static_cast<float>(p.x),
                            static_cast<float>(p.y),
                            static_cast<float>(z0));
    m.colours.push_back(colour);
  }
  for (const auto& p : ring) {
    m.vertices.emplace_back(static_cast<float>(p.x),
                            static_cast<float>(p.y),
                            static_cast<float>(z1));
    m.colours.push_back(top_colour);
  }
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    m.faces.emplace_back(i, j, n + j);  // sides, outward
    m.faces.emplace_back(i, n + j, n + i);
  }
  for (int i = 1; i + 1 < n; ++i) {
    m.faces.emplace_back(n, n + i, n + i + 1);  // top, facing up
    m.faces.emplace_back(0, i + 1, i);          // bottom, facing down
  }
  return m;
}

cv::Vec3b Darker(const cv::Vec3b& c) {
  return cv::Vec3b(static_cast<uchar>(c[0] * 0.6),
                   static_cast<uchar>(c[1] * 0.6),
                   static_cast<uchar>(c[2] * 0.6));
}

// The table's extent: the objects' footprints plus the margin.
cv::Rect2d TableExtent(const StageScene& scene, double margin) {
  double x0 = -200, y0 = -150, x1 = 200, y1 = 150;
  bool first = true;
  for (const auto& o : scene.objects) {
    for (const auto& p : Footprint(o, 16)) {
      if (first) {
        x0 = x1 = p.x;
        y0 = y1 = p.y;
        first = false;
      }
      x0 = std::min(x0, p.x);
      x1 = std::max(x1, p.x);
      y0 = std::min(y0, p.y);
      y1 = std::max(y1, p.y);
    }
  }
  return {x0 - margin, y0 - margin, x1 - x0 + 2 * margin, y1 - y0 + 2 * margin};
}

std::vector<double> Numbers(const nlohmann::json& j) {
  std::vector<double> v;
  for (const auto& x : j) v.push_back(x.get<double>());
  return v;
}

}  // namespace

nlohmann::json ReframeObjects(const nlohmann::json& objects,
                              const cv::Matx33d& table_from_camera,
                              const cv::Vec3d& table_from_camera_mm,
                              const cv::Vec3d& plane_normal,
                              double plane_offset_mm,
                              const std::string& name) {
  nlohmann::json out = objects;
  try {
    const auto& old = objects.at("frames").at("table_from_camera");
    cv::Matx33d r_old;
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) {
        r_old(i, k) = old.at("rotation").at(i).at(k).get<double>();
      }
    }
    const auto t = Numbers(old.at("translation_mm"));
    if (t.size() != 3) throw InvalidInput("translation_mm needs 3 numbers");
    const cv::Vec3d t_old(t[0], t[1], t[2]);
    // new_from_old: X_new = M X_old + m.
    const cv::Matx33d m = table_from_camera * r_old.t();
    const cv::Vec3d shift = table_from_camera_mm - m * t_old;
    const auto carry = [&](const cv::Vec3d& p) { return m * p + shift; };
    for (auto& o : out.at("objects")) {
      const auto c = Numbers(o.at("centre_mm"));
      if (c.size() != 3) throw InvalidInput("centre_mm needs 3 numbers");
      const double h = o.at("height_mm").get<double>();
      const cv::Vec3d top = carry({c[0], c[1], h});
      o["centre_mm"] = {top[0], top[1], top[2] / 2};
      o["height_mm"] = top[2];
      const double yaw = o.value("yaw_deg", 0.0) * CV_PI / 180;
      const cv::Vec3d along = m * cv::Vec3d(std::cos(yaw), std::sin(yaw), 0);
      o["yaw_deg"] = std::atan2(along[1], along[0]) * 180 / CV_PI;
      if (o.contains("top_vertices_mm")) {
        for (auto& v : o["top_vertices_mm"]) {
          const auto p = Numbers(v);
          if (p.size() < 2) throw InvalidInput("a top vertex needs 2 numbers");
          const cv::Vec3d q = carry({p[0], p[1], p.size() > 2 ? p[2] : h});
          v = {q[0], q[1], q[2]};
        }
      }
    }
    nlohmann::json rotation = nlohmann::json::array();
    for (int i = 0; i < 3; ++i) {
      rotation.push_back({table_from_camera(i, 0),
                          table_from_camera(i, 1),
                          table_from_camera(i, 2)});
    }
    out["frames"]["table_from_camera"] = {{"rotation", rotation},
                                          {"translation_mm",
                                           {table_from_camera_mm[0],
                                            table_from_camera_mm[1],
                                            table_from_camera_mm[2]}}};
    out["frames"]["centre_mm"] =
        "table: the registered board's, z up, origin at its inner corner "
        "nearest the left image's top-left, x along its rows";
    out["table_plane"] = {
        {"normal", {plane_normal[0], plane_normal[1], plane_normal[2]}},
        {"offset_mm", plane_offset_mm}};
    out["stage_distance_source"] = "registered table";
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInput("'" + name +
                       "': cannot be carried into the table's "
                       "frame (" +
                       e.what() + ")");
  }
  return out;
}

StageScene SceneFromObjectsJson(const nlohmann::json& j,
                                const std::string& name) {
  StageScene s;
  try {
    s.stage_distance_mm = j.at("stage_distance_mm").get<double>();
    s.table_plane = j.at("table_plane");
    s.frames = j.value("frames", nlohmann::json::object());
    for (const auto& o : j.at("objects")) {
      SceneObject so;
      so.cls = o.at("class").get<std::string>();
      const auto c = Numbers(o.at("centre_mm"));
      if (c.size() != 3) throw InvalidInput("centre_mm needs 3 numbers");
      so.centre_mm = {c[0], c[1]};
      so.height_mm = o.at("height_mm").get<double>();
      so.size_mm = Numbers(o.at("size_mm"));
      so.yaw_deg = o.value("yaw_deg", 0.0);
      so.confidence = o.value("confidence", 0.0);
      if (o.contains("top_centre_camera_mm")) {
        const auto t = Numbers(o.at("top_centre_camera_mm"));
        if (t.size() != 3) {
          throw InvalidInput("top_centre_camera_mm needs 3 numbers");
        }
        so.top_camera_mm = cv::Point3d(t[0], t[1], t[2]);
      }
      if (o.contains("top_vertices_mm")) {
        for (const auto& v : o.at("top_vertices_mm")) {
          so.corners_mm.emplace_back(v.at(0).get<double>(),
                                     v.at(1).get<double>());
        }
      }
      if (o.contains("colour_rgb")) {
        const auto rgb = Numbers(o.at("colour_rgb"));
        if (rgb.size() == 3) {
          so.colour_rgb = cv::Vec3b(cv::saturate_cast<uchar>(rgb[0]),
                                    cv::saturate_cast<uchar>(rgb[1]),
                                    cv::saturate_cast<uchar>(rgb[2]));
        }
      }
      if (!(so.height_mm > 0) || !std::isfinite(so.height_mm)) {
        throw InvalidInput("an object has height " +
                           std::to_string(so.height_mm) + " mm");
      }
      if (so.size_mm.empty() || !(so.size_mm[0] > 0)) {
        throw InvalidInput("an object has no positive size_mm");
      }
      s.objects.push_back(so);
    }
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInput("'" + name +
                       "': not an objects file from "
                       "'stereocell objects' (" +
                       e.what() + ")");
  } catch (const InvalidInput& e) {
    throw InvalidInput("'" + name + "': " + e.what());
  }
  return s;
}

TriangleMesh SolidOf(const SceneObject& o, int segments) {
  return Prism(Footprint(o, segments),
               0,
               o.height_mm,
               Darker(o.colour_rgb),
               o.colour_rgb);
}

TriangleMesh StageMesh(const StageScene& scene, double margin) {
  const cv::Rect2d t = TableExtent(scene, margin);
  TriangleMesh mesh = Prism({{t.x, t.y},
                             {t.x + t.width, t.y},
                             {t.x + t.width, t.y + t.height},
                             {t.x, t.y + t.height}},
                            // Its top 0.1 mm under the objects' bottoms:
                            // touching faces would make the mesh
                            // self-intersecting, and so not watertight.
                            -10,
                            -0.1,
                            cv::Vec3b(120, 120, 120),
                            cv::Vec3b(150, 150, 150));
  for (const auto& o : scene.objects) mesh.Append(SolidOf(o));
  mesh.frame = "table";
  return mesh;
}

PointSet StagePoints(const StageScene& scene, double spacing) {
  PointSet out;
  out.frame = "table";
  STEREOCELL_CHECK(spacing > 0);
  const cv::Rect2d t = TableExtent(scene, 60);
  std::vector<std::vector<cv::Point2d>> rings;
  for (const auto& o : scene.objects) rings.push_back(Footprint(o, 96));
  auto inside = [&](const std::vector<cv::Point2d>& ring, cv::Point2d p) {
    std::vector<cv::Point2f> r(ring.begin(), ring.end());
    return cv::pointPolygonTest(r, cv::Point2f(p), false) >= 0;
  };
  for (double y = t.y; y <= t.y + t.height; y += spacing) {
    for (double x = t.x; x <= t.x + t.width; x += spacing) {
      int hit = -1;
      for (std::size_t k = 0; k < rings.size(); ++k) {
        if (inside(rings[k], {x, y})) hit = static_cast<int>(k);
      }
      const double z = hit >= 0 ? scene.objects[hit].height_mm : 0;
      out.points.emplace_back(
          static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
      out.colours.push_back(hit >= 0 ? scene.objects[hit].colour_rgb
                                     : cv::Vec3b(150, 150, 150));
    }
  }
  for (std::size_t k = 0; k < rings.size(); ++k) {  // the sides
    const auto& ring = rings[k];
    const SceneObject& o = scene.objects[k];
    for (std::size_t i = 0; i < ring.size(); ++i) {
      const cv::Point2d a = ring[i], b = ring[(i + 1) % ring.size()];
      const int steps =
          std::max(1, static_cast<int>(cv::norm(b - a) / spacing));
      for (int s = 0; s < steps; ++s) {
        const cv::Point2d p = a + (b - a) * (static_cast<double>(s) / steps);
        for (double z = spacing; z < o.height_mm; z += spacing) {
          out.points.emplace_back(static_cast<float>(p.x),
                                  static_cast<float>(p.y),
                                  static_cast<float>(z));
          out.colours.push_back(Darker(o.colour_rgb));
        }
      }
    }
  }
  return out;
}

cv::Matx44d ReadRigidTransform(const std::string& path) {
  std::string text = io::ReadFile(path);
  for (char& c : text) {
    if (c == '[' || c == ']' || c == ',') c = ' ';
  }
  std::istringstream in(text);
  std::vector<double> v;
  double x = 0;
  while (in >> x) v.push_back(x);
  if (!in.eof() || v.size() != 16) {
    throw InvalidInput("'" + path +
                       "': expected 16 numbers, a 4x4 transform row by row");
  }
  cv::Matx44d m;
  for (int i = 0; i < 16; ++i) {
    if (!std::isfinite(v[i])) {
      throw InvalidInput("'" + path + "': a number is not finite");
    }
    m(i / 4, i % 4) = v[i];
  }
  if (std::abs(m(3, 0)) + std::abs(m(3, 1)) + std::abs(m(3, 2)) +
          std::abs(m(3, 3) - 1) >
      1e-9) {
    throw InvalidInput("'" + path + "': the last row must be 0 0 0 1");
  }
  const cv::Matx33d r = m.get_minor<3, 3>(0, 0);
  if (cv::norm(r.t() * r - cv::Matx33d::eye()) > 1e-3 ||
      cv::determinant(r) < 0) {
    throw InvalidInput("'" + path + "': the rotation part is not a rotation");
  }
  return m;
}

nlohmann::json PickList(const StageScene& scene,
                        const cv::Matx44d& robot_from_table,
                        double clearance) {
  const cv::Matx33d r = robot_from_table.get_minor<3, 3>(0, 0);
  const cv::Vec3d t(
      robot_from_table(0, 3), robot_from_table(1, 3), robot_from_table(2, 3));
  nlohmann::json picks = nlohmann::json::array();
  for (std::size_t k = 0; k < scene.objects.size(); ++k) {
    const SceneObject& o = scene.objects[k];
    const cv::Vec3d top(o.centre_mm.x, o.centre_mm.y, o.height_mm);
    const cv::Vec3d p = r * top + t;
    const cv::Vec3d down = r * cv::Vec3d(0, 0, -1);
    // Across the grip: the footprint's narrowest width.
    const std::vector<cv::Point2d> ring = Footprint(o, 48);
    std::vector<cv::Point2f> pts(ring.begin(), ring.end());
    const cv::RotatedRect box = cv::minAreaRect(pts);
    const double width = std::min(box.size.width, box.size.height);
    // The yaw of the grip (closing across the narrow side).
    double grip_yaw =
        box.size.width < box.size.height ? box.angle : box.angle + 90;
    grip_yaw = std::fmod(grip_yaw + 360.0, 180.0);
    picks.push_back({{"object", k},
                     {"class", o.cls},
                     {"top_centre_mm", {p[0], p[1], p[2]}},
                     {"approach", {down[0], down[1], down[2]}},
                     {"yaw_deg", o.yaw_deg},
                     {"grip_yaw_deg", grip_yaw},
                     {"width_mm", width},
                     {"opening_mm", width + 2 * clearance}});
  }
  return picks;
}

nlohmann::json PickFile(const StageScene& scene,
                        const cv::Matx44d& robot,
                        bool in_robot_frame,
                        double clearance_mm) {
  nlohmann::json robot_json = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    robot_json.push_back({robot(r, 0), robot(r, 1), robot(r, 2), robot(r, 3)});
  }
  return {{"frame", in_robot_frame ? "robot" : "table"},
          {"robot_from_table", robot_json},
          {"units", "mm"},
          {"picks", PickList(scene, robot, clearance_mm)}};
}

cv::Mat TopViewPicture(const StageScene& scene, double px_per_mm) {
  const cv::Rect2d t = TableExtent(scene, 60);
  const int w = std::max(64, static_cast<int>(t.width * px_per_mm));
  const int h = std::max(64, static_cast<int>(t.height * px_per_mm));
  cv::Mat picture(h, w, CV_8UC3, cv::Scalar(150, 150, 150));
  auto to_px = [&](cv::Point2d p) {
    return cv::Point(static_cast<int>((p.x - t.x) * px_per_mm),
                     static_cast<int>((t.y + t.height - p.y) * px_per_mm));
  };
  for (std::size_t k = 0; k < scene.objects.size(); ++k) {
    const SceneObject& o = scene.objects[k];
    std::vector<cv::Point> poly;
    for (const auto& p : Footprint(o, 48)) poly.push_back(to_px(p));
    const cv::Vec3b c = o.colour_rgb;
    cv::fillPoly(picture,
                 std::vector<std::vector<cv::Point>>{poly},
                 cv::Scalar(c[2], c[1], c[0]));
    cv::polylines(picture,
                  std::vector<std::vector<cv::Point>>{poly},
                  true,
                  cv::Scalar(0, 0, 0),
                  1);
    char text[64];
    std::snprintf(
        text, sizeof text, "%zu %s %.0f", k, o.cls.c_str(), o.height_mm);
    cv::putText(picture,
                text,
                to_px(o.centre_mm) + cv::Point(-30, 0),
                cv::FONT_HERSHEY_SIMPLEX,
                0.4,
                cv::Scalar(255, 255, 255),
                1);
  }
  // The table frame's axes at its origin.
  const cv::Point origin = to_px({0, 0});
  cv::arrowedLine(picture, origin, to_px({50, 0}), cv::Scalar(0, 0, 255), 2);
  cv::arrowedLine(picture, origin, to_px({0, 50}), cv::Scalar(0, 255, 0), 2);
  return picture;
}

}  // namespace stereocell::scene

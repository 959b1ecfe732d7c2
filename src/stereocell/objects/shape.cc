#include "stereocell/objects/shape.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace stereocell::objects {

std::string ShapeClassName(ShapeClass c) {
  switch (c) {
    case ShapeClass::kCircle:
      return "circle";
    case ShapeClass::kEllipse:
      return "ellipse";
    case ShapeClass::kSquare:
      return "square";
    case ShapeClass::kRectangle:
      return "rectangle";
    case ShapeClass::kTriangle:
      return "triangle";
    case ShapeClass::kOther:
      return "other";
  }
  return "other";
}

ShapeClass ShapeClassFromName(const std::string& name) {
  for (ShapeClass c : {ShapeClass::kCircle,
                       ShapeClass::kEllipse,
                       ShapeClass::kSquare,
                       ShapeClass::kRectangle,
                       ShapeClass::kTriangle,
                       ShapeClass::kOther}) {
    if (ShapeClassName(c) == name) return c;
  }
  throw InvalidInput("unknown object class '" + name +
                     "' (circle, ellipse, square, rectangle, triangle, other)");
}

bool ShapeOptions::Check(std::string* error) const {
  if (!(polygon_epsilon > 0 && polygon_epsilon < 0.2)) {
    return ViolatedConstraint(error,
                              "ShapeOptions",
                              "polygon_epsilon",
                              polygon_epsilon,
                              "0 < polygon_epsilon < 0.2");
  }
  for (const auto& [name, v] :
       {std::pair{"min_circularity", min_circularity},
        std::pair{"circle_axis_ratio", circle_axis_ratio},
        std::pair{"square_side_ratio", square_side_ratio}}) {
    if (!(v > 0 && v <= 1)) {
      return ViolatedConstraint(error, "ShapeOptions", name, v, "in (0, 1]");
    }
  }
  return true;
}

Shape ClassifyOutline(const std::vector<cv::Point>& outline,
                      const ShapeOptions& o) {
  CheckOptionsOrThrow(o);
  Shape s;
  if (outline.size() < 3) return s;
  const cv::Moments m = cv::moments(outline);
  s.area_px = m.m00;
  if (!(m.m00 > 0)) return s;
  s.centre = {m.m10 / m.m00, m.m01 / m.m00};
  std::vector<cv::Point> hull;
  cv::convexHull(outline, hull);
  // The hull's perimeter: a pixel chain's is up to 8 % longer than the
  // shape's, which made ellipses fail the circularity test.
  const double perimeter = cv::arcLength(hull, true);
  const double circularity = 4 * CV_PI * m.m00 / (perimeter * perimeter);
  const double solidity = m.m00 / std::max(1.0, cv::contourArea(hull));
  std::vector<cv::Point> poly;
  cv::approxPolyDP(hull, poly, o.polygon_epsilon * perimeter, true);
  const cv::RotatedRect box = cv::minAreaRect(outline);
  auto set_box = [&](const cv::RotatedRect& r) {
    s.size = r.size;
    s.angle_deg = r.angle;
    if (s.size.width < s.size.height) {
      std::swap(s.size.width, s.size.height);
      s.angle_deg += 90;
    }
    s.angle_deg = std::fmod(s.angle_deg + 180.0, 180.0);
  };
  if (poly.size() > 4 && circularity >= o.min_circularity &&
      outline.size() >= 5) {
    const cv::RotatedRect e = cv::fitEllipse(outline);
    // How well an ellipse of these axes explains the area: a regular
    // polygon with five or more corners is round by circularity, not by
    // this.
    const double ellipse_area =
        CV_PI * static_cast<double>(e.size.width) * e.size.height / 4;
    const double area_error = std::abs(ellipse_area - m.m00) / m.m00;
    // The radial deviation of the outline from the ellipse, as a share of
    // its radius: a hexagon's corners stand out by 5 %, its sides fall in
    // by 9 %; a pixel outline of an ellipse stays within a pixel.
    const double a = e.size.width / 2.0, b = e.size.height / 2.0;
    const double c = std::cos(e.angle * CV_PI / 180);
    const double sn = std::sin(e.angle * CV_PI / 180);
    // The 90th percentile, not the largest: a textured top's outline has
    // a few bumps that a polygon's corners and sides do not have.
    std::vector<double> deviations;
    deviations.reserve(outline.size());
    for (const cv::Point& p : outline) {
      const double dx = p.x - e.center.x, dy = p.y - e.center.y;
      const double u = (c * dx + sn * dy) / a, v = (-sn * dx + c * dy) / b;
      deviations.push_back(std::abs(std::sqrt(u * u + v * v) - 1));
    }
    const std::size_t k = deviations.size() * 9 / 10;
    std::nth_element(
        deviations.begin(), deviations.begin() + k, deviations.end());
    const double deviation = deviations[k];
    const double allowed = 0.035 + 1.5 / std::max(1.0, std::min(a, b));
    if (area_error < 0.03 && deviation < allowed) {
      set_box(e);
      const double ratio = s.size.height / std::max(1e-9, s.size.width);
      s.shape = ratio >= o.circle_axis_ratio ? ShapeClass::kCircle
                                             : ShapeClass::kEllipse;
      s.confidence =
          std::clamp(1 - area_error * 10, 0.0, 1.0) * std::min(1.0, solidity);
      return s;
    }
  }
  for (const auto& p : poly) s.vertices.emplace_back(p.x, p.y);
  const double poly_area = cv::contourArea(poly);
  const double fit =
      std::clamp(1 - std::abs(poly_area - m.m00) / m.m00 * 5, 0.0, 1.0);
  if (poly.size() == 3) {
    s.shape = ShapeClass::kTriangle;
    set_box(box);
    s.confidence = fit * std::min(1.0, solidity);
    return s;
  }
  if (poly.size() == 4) {
    set_box(box);
    const double ratio = s.size.height / std::max(1e-9, s.size.width);
    s.shape = ratio >= o.square_side_ratio ? ShapeClass::kSquare
                                           : ShapeClass::kRectangle;
    // Rectangularity: the outline fills its minimum-area rectangle.
    const double rectangular =
        m.m00 / std::max(1.0, static_cast<double>(box.size.area()));
    s.confidence = fit * std::clamp((rectangular - 0.7) / 0.25, 0.0, 1.0);
    return s;
  }
  set_box(box);
  s.shape = ShapeClass::kOther;
  s.confidence = 0.5 * std::min(1.0, solidity);
  return s;
}

}  // namespace stereocell::objects

// The shape of an object's top from its outline in the image: circle,
// ellipse, square, rectangle, triangle or other, with its geometric
// parameters in pixels and a confidence.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace stereocell::objects {

enum class ShapeClass {
  kCircle,
  kEllipse,
  kSquare,
  kRectangle,
  kTriangle,
  kOther
};

// "circle", "ellipse", "square", "rectangle", "triangle", "other".
std::string ShapeClassName(ShapeClass c);
// The inverse; throws InvalidInput for an unknown name.
ShapeClass ShapeClassFromName(const std::string& name);

struct ShapeOptions {
  // Polygon approximation tolerance, as a share of the perimeter.
  double polygon_epsilon = 0.025;
  // A round top: 4 pi area / perimeter^2 at least this.
  double min_circularity = 0.82;
  // An ellipse whose minor / major axis is at least this is a circle.
  double circle_axis_ratio = 0.9;
  // A quadrilateral whose short / long side is at least this is a square.
  double square_side_ratio = 0.88;
  bool Check(std::string* error) const;
};

struct Shape {
  ShapeClass shape = ShapeClass::kOther;
  cv::Point2d centre;    // px, area centroid of the outline
  cv::Size2d size;       // px: width >= height (rectangle,
                         // square, triangle: bounding sides;
                         // circle/ellipse: axes)
  double angle_deg = 0;  // of the long side / major axis
  double area_px = 0;
  std::vector<cv::Point2d> vertices;  // polygon corners (empty when round)
  double confidence = 0;              // in [0, 1]
};

// Classifies a closed outline (at least 3 points, image coordinates).
Shape ClassifyOutline(const std::vector<cv::Point>& outline,
                      const ShapeOptions& options);

}  // namespace stereocell::objects

#include "stereocell/objects/table_plane.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"

#include <cmath>
#include <cstdio>

namespace stereocell::objects {

bool TablePlaneOptions::Check(std::string* error) const {
  if (!(min_distance_mm > 0 && max_distance_mm > min_distance_mm)) {
    return ViolatedConstraint(error,
                              "TablePlaneOptions",
                              "max_distance_mm",
                              max_distance_mm,
                              "0 < min_distance_mm < max_distance_mm");
  }
  if (!(max_tilt_deg > 0 && max_tilt_deg < 90)) {
    return ViolatedConstraint(error,
                              "TablePlaneOptions",
                              "max_tilt_deg",
                              max_tilt_deg,
                              "0 < max_tilt_deg < 90");
  }
  return true;
}

namespace {

double DepthSlope(const StereoRig& rig, double depth_mm) {
  // Z = f B / (d + doffs): |dZ/dd| = Z^2 / (f B).
  const double fb = rig.rectification.f_px() * rig.rectification.baseline_mm();
  return depth_mm * depth_mm / fb;
}

}  // namespace

cloud::Plane PlaneOfDisparity(const stereo::DisparityPlane& p,
                              const StereoRig& rig) {
  STEREOCELL_CHECK(rig.has_rectification);
  const double w = rig.image_size.width - 1, h = rig.image_size.height - 1;
  const cv::Point2d corners[4] = {{0, 0}, {w, 0}, {0, h}, {w, h}};
  cv::Vec3d pts[4];
  for (int i = 0; i < 4; ++i) {
    const double d = p.At(corners[i].x, corners[i].y);
    const cv::Vec4d hq = rig.rectification.disparity_to_depth *
                         cv::Vec4d(corners[i].x, corners[i].y, d, 1);
    if (!(hq[3] > 0)) {
      throw InvalidInput(
          "the plane found is not in front of both cameras (its disparity "
          "at an image corner is at or below zero)");
    }
    pts[i] = {hq[0] / hq[3], hq[1] / hq[3], hq[2] / hq[3]};
  }
  cv::Vec3d n = (pts[1] - pts[0]).cross(pts[2] - pts[0]);
  n /= cv::norm(n);
  cloud::Plane plane;
  plane.normal = n;
  plane.offset_mm = -n.dot(pts[0]);
  if (plane.offset_mm < 0) {
    plane.normal = -plane.normal;
    plane.offset_mm = -plane.offset_mm;
  }
  return plane;
}

stereo::DisparityPlane DisparityOfPlane(const cloud::Plane& plane,
                                        const StereoRig& rig) {
  STEREOCELL_CHECK(rig.has_rectification);
  const cv::Matx44d& q = rig.rectification.disparity_to_depth;
  // n . X(d) + offset = 0 with X(d) = (Q v)_xyz / (Q v)_w, v = (x, y, d, 1):
  // linear in d.
  auto disparity_at = [&](double x, double y) {
    double k0 = 0, k1 = 0;  // (n, offset) . (Q v) = k0 + k1 d
    for (int r = 0; r < 4; ++r) {
      const double weight = r < 3 ? plane.normal[r] : plane.offset_mm;
      k0 += weight * (q(r, 0) * x + q(r, 1) * y + q(r, 3));
      k1 += weight * q(r, 2);
    }
    return -k0 / k1;
  };
  const double w = rig.image_size.width - 1, h = rig.image_size.height - 1;
  const double d00 = disparity_at(0, 0), d10 = disparity_at(w, 0),
               d01 = disparity_at(0, h);
  return {(d10 - d00) / w, (d01 - d00) / h, d00};
}

double PlaneDepthAt(const cloud::Plane& plane,
                    const StereoRig& rig,
                    double x,
                    double y) {
  const cv::Matx44d& q = rig.rectification.disparity_to_depth;
  // The ray through the pixel: (x - cx, y - cy, f).
  const cv::Vec3d ray(x + q(0, 3), y + q(1, 3), q(2, 3));
  const double t = -plane.offset_mm / plane.normal.dot(ray);
  return t * ray[2];
}

double PlaneTiltDeg(const cloud::Plane& plane) {
  return std::acos(std::min(1.0, std::abs(plane.normal[2]))) * 180 / M_PI;
}

TablePlane DescribeTablePlane(const cloud::Plane& plane,
                              const StereoRig& rig,
                              const std::string& method) {
  TablePlane t;
  t.plane = plane;
  t.method = method;
  t.disparity = DisparityOfPlane(plane, rig);
  t.distance_mm = PlaneDepthAt(plane,
                               rig,
                               (rig.image_size.width - 1) / 2.0,
                               (rig.image_size.height - 1) / 2.0);
  t.tilt_deg = PlaneTiltDeg(plane);
  return t;
}

bool PlausibleTable(const TablePlane& t,
                    const TablePlaneOptions& options,
                    std::string* why) {
  char text[320];
  if (!(t.distance_mm >= options.min_distance_mm &&
        t.distance_mm <= options.max_distance_mm)) {
    std::snprintf(text,
                  sizeof text,
                  "the plane found lies %.0f mm away, outside the working "
                  "range %.0f to %.0f mm",
                  t.distance_mm,
                  options.min_distance_mm,
                  options.max_distance_mm);
    if (why != nullptr) *why = text;
    return false;
  }
  if (t.tilt_deg > options.max_tilt_deg) {
    std::snprintf(text,
                  sizeof text,
                  "the plane found is tilted %.0f deg from the optical axis "
                  "(a table faces the cameras: at most %.0f)",
                  t.tilt_deg,
                  options.max_tilt_deg);
    if (why != nullptr) *why = text;
    return false;
  }
  return true;
}

TablePlane FitTablePlaneOfPair(const cv::Mat& left,
                               const cv::Mat& right,
                               const StereoRig& rig,
                               const TablePlaneOptions& options,
                               const std::string& name) {
  CheckOptionsOrThrow(options);
  STEREOCELL_CHECK(rig.has_rectification);
  const double fb = rig.rectification.f_px() * rig.rectification.baseline_mm();
  const double doffs = rig.rectification.doffs_px();
  stereo::DisparityPlaneOptions fit = options.fit;
  fit.min_disparity = std::max(0.0, fb / options.max_distance_mm - doffs);
  fit.max_disparity =
      std::min(fb / options.min_distance_mm - doffs, 0.9 * left.cols);
  if (!(fit.max_disparity > fit.min_disparity + 1)) {
    throw InvalidConfiguration(
        "a table " + std::to_string(options.min_distance_mm) + " to " +
        std::to_string(options.max_distance_mm) +
        " mm away has no disparity inside '" + name + "' for this rig");
  }
  stereo::DisparityPlaneFit f;
  try {
    f = stereo::FitDisparityPlane(left, right, fit);
  } catch (const NotConverged& e) {
    throw NotConverged("'" + name + "': no table plane in the pair (" +
                       e.what() + ")");
  }
  TablePlane t =
      DescribeTablePlane(PlaneOfDisparity(f.plane, rig), rig, "pair");
  t.disparity = f.plane;
  t.support = f.support;
  const double slope = DepthSlope(rig, t.distance_mm);
  t.distance_sd_mm = slope * f.centre_sd_px;
  t.halves_spread_mm = slope * f.halves_spread_px;
  std::string why;
  if (!PlausibleTable(t, options, &why)) {
    throw InvalidInput("'" + name + "': " + why);
  }
  return t;
}

nlohmann::json TablePlaneJson(const TablePlane& t) {
  return {{"method", t.method},
          {"normal", {t.plane.normal[0], t.plane.normal[1], t.plane.normal[2]}},
          {"offset_mm", t.plane.offset_mm},
          {"distance_mm", t.distance_mm},
          {"distance_sd_mm", t.distance_sd_mm},
          {"halves_spread_mm", t.halves_spread_mm},
          {"tilt_deg", t.tilt_deg},
          {"support", t.support},
          {"disparity",
           {{"a", t.disparity.a}, {"b", t.disparity.b}, {"c", t.disparity.c}}}};
}

}  // namespace stereocell::objects

#include "stereocell/objects/stage_objects.h"

#include "stereocell/core/error.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace stereocell::objects {

cloud::Plane StageModel::Reference() const {
  if (plane) return *plane;
  if (!(stage_distance_mm > 0)) {
    throw InvalidConfiguration(
        "no table plane was found and no stage distance was given "
        "(--stage-distance-mm)");
  }
  cloud::Plane p;
  p.normal = -cv::normalize(down_axis);
  p.offset_mm = stage_distance_mm;
  return p;
}

namespace {

// The median of the measured disparities inside the top (eroded), when
// they cover at least 30 % of it; NaN otherwise.
double DenseMedian(const cv::Mat& disparity, const Detection& d) {
  if (disparity.empty()) return NAN;
  cv::Mat mask = cv::Mat::zeros(disparity.size(), CV_8U);
  std::vector<std::vector<cv::Point>> c = {d.outline};
  cv::drawContours(mask, c, 0, cv::Scalar(255), cv::FILLED);
  cv::erode(mask, mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
  std::vector<float> v;
  int inside = 0;
  const cv::Rect box = cv::boundingRect(d.outline) &
                       cv::Rect(0, 0, disparity.cols, disparity.rows);
  for (int y = box.y; y < box.br().y; ++y) {
    for (int x = box.x; x < box.br().x; ++x) {
      if (!mask.at<uchar>(y, x)) continue;
      ++inside;
      const float value = disparity.at<float>(y, x);
      if (std::isfinite(value)) v.push_back(value);
    }
  }
  if (inside == 0 || 10 * v.size() < 3 * static_cast<std::size_t>(inside)) {
    return NAN;
  }
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// The disparity that best aligns the left top (and a 3 px ring around it,
// where its outline meets the table) with the right image: colour SSD over
// integer shifts within 12 px of the centroid difference, then a parabola
// through the best three. The outline of a flat top is the same shape in
// both views, while where a side face joins it can differ; the alignment
// weighs the whole outline, the centroid lets one differently cut side
// move it. NaN when the search runs out of the image or finds no minimum.
double AlignedDisparity(const cv::Mat& left,
                        const cv::Mat& right,
                        const Detection& top,
                        double start) {
  if (left.empty() || right.empty()) return NAN;
  constexpr int kSearch = 12, kRing = 3;
  constexpr double kTruncate = 24;  // grey levels
  cv::Rect box = cv::boundingRect(top.outline);
  box.x -= kRing;
  box.y -= kRing;
  box.width += 2 * kRing;
  box.height += 2 * kRing;
  const int d0 = static_cast<int>(std::lround(start));
  const cv::Rect image(0, 0, left.cols, left.rows);
  if ((box & image) != box) return NAN;
  const cv::Rect moved(
      box.x - d0 - kSearch, box.y, box.width + 2 * kSearch, box.height);
  if ((moved & image) != moved) return NAN;
  cv::Mat mask = cv::Mat::zeros(box.size(), CV_8U);
  std::vector<std::vector<cv::Point>> c = {top.outline};
  cv::drawContours(mask,
                   c,
                   0,
                   cv::Scalar(255),
                   cv::FILLED,
                   cv::LINE_8,
                   cv::noArray(),
                   0,
                   -box.tl());
  cv::dilate(mask,
             mask,
             cv::getStructuringElement(cv::MORPH_ELLIPSE,
                                       {2 * kRing + 1, 2 * kRing + 1}));
  cv::Mat l, r;
  left(box).convertTo(l, CV_32F);
  right(moved).convertTo(r, CV_32F);
  const int ch = l.channels();
  std::vector<double> ssd(2 * kSearch + 1, 0);
  for (int k = 0; k <= 2 * kSearch; ++k) {
    // Shift d = d0 + kSearch - k puts right column x - d at k + x here.
    double sum = 0;
    for (int y = 0; y < box.height; ++y) {
      const float* lp = l.ptr<float>(y);
      const float* rp = r.ptr<float>(y) + static_cast<std::ptrdiff_t>(k) * ch;
      const uchar* m = mask.ptr<uchar>(y);
      for (int x = 0; x < box.width; ++x) {
        if (!m[x]) continue;
        for (int q = 0; q < ch; ++q) {
          // Truncated: where a side face borders the top in one view and
          // the table in the other, the difference is large at every
          // shift and must not pull the minimum.
          const double diff = lp[x * ch + q] - rp[x * ch + q];
          sum += std::min(diff * diff, kTruncate * kTruncate);
        }
      }
    }
    ssd[k] = sum;
  }
  const int best =
      static_cast<int>(std::min_element(ssd.begin(), ssd.end()) - ssd.begin());
  if (best == 0 || best == 2 * kSearch) return NAN;  // at the search's end
  const double a = ssd[best - 1], b = ssd[best], cc = ssd[best + 1];
  const double denom = a - 2 * b + cc;
  const double offset = denom > 0 ? 0.5 * (a - cc) / denom : 0;
  // Column k corresponds to disparity d0 + kSearch - k.
  return d0 + kSearch - (best + offset);
}

double Wrap(double deg, double period) {
  double a = std::fmod(deg, period);
  if (a < 0) a += period;
  return a;
}

}  // namespace

StageObjects LocateObjects(const std::vector<Detection>& left,
                           const std::vector<Detection>& right,
                           const MatchResult& matches,
                           const StereoRig& rig,
                           const StageModel& stage,
                           const cv::Mat& disparity,
                           const cv::Mat& left_image,
                           const cv::Mat& right_image) {
  STEREOCELL_CHECK(rig.has_rectification);
  StageObjects out;
  out.reference = stage.Reference();
  cloud::TableFrameOf(out.reference,
                      &out.table_from_camera_rotation,
                      &out.table_from_camera_translation_mm);
  out.unmatched_left = matches.unmatched_left;
  out.unmatched_right = matches.unmatched_right;
  const cv::Matx44d& q = rig.rectification.disparity_to_depth;
  const double f = rig.rectification.f_px();
  for (const ObjectMatch& m : matches.matches) {
    const Detection& l = left[m.left];
    const Detection& r = right[m.right];
    StageObject o;
    o.left = m.left;
    o.right = m.right;
    o.shape = l.shape.shape;
    if (l.shape.shape != r.shape.shape) {
      // Neighbouring classes: the more confident view decides; "other"
      // yields to a class.
      o.shape = l.shape.confidence >= r.shape.confidence ? l.shape.shape
                                                         : r.shape.shape;
      if (l.shape.shape == ShapeClass::kOther) o.shape = r.shape.shape;
      if (r.shape.shape == ShapeClass::kOther) o.shape = l.shape.shape;
    }
    o.confidence = std::min(l.shape.confidence, r.shape.confidence);
    o.disparity_px = m.disparity_px;
    o.disparity_method = "centroid";
    // The matcher's own measurements inside the top when they cover it
    // (a ragged top outline can move the centroids by pixels, not the
    // median), else the outline alignment, else the centroids.
    const double dense = DenseMedian(disparity, l);
    const double aligned =
        std::isfinite(dense)
            ? NAN
            : AlignedDisparity(left_image, right_image, l, m.disparity_px);
    if (std::isfinite(dense) && std::abs(dense - m.disparity_px) < 8) {
      o.disparity_px = dense;
      o.disparity_method = "dense median";
    } else if (std::isfinite(aligned)) {
      o.disparity_px = aligned;
      o.disparity_method = "aligned";
    }
    const cv::Vec4d h =
        q * cv::Vec4d(l.shape.centre.x, l.shape.centre.y, o.disparity_px, 1);
    if (!(h[3] > 0)) continue;  // at or behind infinity: not an object
    o.top_centre_camera_mm = {h[0] / h[3], h[1] / h[3], h[2] / h[3]};
    o.z_mm = o.top_centre_camera_mm[2];
    o.height_mm = out.reference.normal.dot(o.top_centre_camera_mm) +
                  out.reference.offset_mm;
    if (stage.plane && stage.stage_distance_mm > 0) {
      o.height_from_distance_mm =
          stage.stage_distance_mm -
          cv::normalize(stage.down_axis).dot(o.top_centre_camera_mm);
    }
    const cv::Vec3d top =
        out.table_from_camera_rotation * o.top_centre_camera_mm +
        out.table_from_camera_translation_mm;
    o.centre_table_mm = {top[0], top[1], top[2] / 2};
    for (const cv::Point2d& v : l.shape.vertices) {
      const cv::Vec4d hv = q * cv::Vec4d(v.x, v.y, o.disparity_px, 1);
      const cv::Vec3d camera(hv[0] / hv[3], hv[1] / hv[3], hv[2] / hv[3]);
      o.top_vertices_table_mm.push_back(out.table_from_camera_rotation *
                                            camera +
                                        out.table_from_camera_translation_mm);
    }
    o.colour_rgb = cv::Vec3b(l.colour[2], l.colour[1], l.colour[0]);
    // Pixels to mm at the top's depth, averaged over the two views.
    const double mm = o.z_mm / f;
    const cv::Size2d px((l.shape.size.width + r.shape.size.width) / 2,
                        (l.shape.size.height + r.shape.size.height) / 2);
    switch (o.shape) {
      case ShapeClass::kCircle:  // diameter
      case ShapeClass::kSquare:  // side
        o.size_mm = {(px.width + px.height) / 2 * mm};
        break;
      case ShapeClass::kTriangle: {
        double sides = 0;
        const auto& v = l.shape.vertices;
        for (std::size_t k = 0; k < v.size(); ++k) {
          sides += cv::norm(v[k] - v[(k + 1) % v.size()]);
        }
        o.size_mm = {sides / std::max<std::size_t>(1, v.size()) * mm};
        break;
      }
      default:
        o.size_mm = {px.width * mm, px.height * mm};
    }
    // Image y runs down, table y up: the angle changes sign.
    const double period = o.shape == ShapeClass::kSquare     ? 90
                          : o.shape == ShapeClass::kTriangle ? 120
                          : o.shape == ShapeClass::kCircle   ? 360
                                                             : 180;
    o.yaw_deg =
        o.shape == ShapeClass::kCircle ? 0 : Wrap(-l.shape.angle_deg, period);
    out.objects.push_back(o);
  }
  return out;
}

namespace {

nlohmann::json PixelGeometry(const Detection& d) {
  nlohmann::json j = {{"class", ShapeClassName(d.shape.shape)},
                      {"centre_px", {d.shape.centre.x, d.shape.centre.y}},
                      {"size_px", {d.shape.size.width, d.shape.size.height}},
                      {"angle_deg", d.shape.angle_deg},
                      {"area_px", d.shape.area_px},
                      {"confidence", d.shape.confidence},
                      {"hough_confirmed", d.hough_confirmed}};
  nlohmann::json vertices = nlohmann::json::array();
  for (const auto& v : d.shape.vertices) vertices.push_back({v.x, v.y});
  j["vertices_px"] = vertices;
  return j;
}

nlohmann::json Matrix(const cv::Matx33d& m) {
  return {{m(0, 0), m(0, 1), m(0, 2)},
          {m(1, 0), m(1, 1), m(1, 2)},
          {m(2, 0), m(2, 1), m(2, 2)}};
}

}  // namespace

nlohmann::json StageObjectsJson(const StageObjects& r,
                                const std::vector<Detection>& left,
                                const std::vector<Detection>& right,
                                const StereoRig& rig,
                                const StageModel& stage) {
  nlohmann::json objects = nlohmann::json::array();
  for (const StageObject& o : r.objects) {
    nlohmann::json j = {
        {"class", ShapeClassName(o.shape)},
        {"height_mm", o.height_mm},
        {"centre_mm",
         {o.centre_table_mm[0], o.centre_table_mm[1], o.centre_table_mm[2]}},
        {"top_centre_camera_mm",
         {o.top_centre_camera_mm[0],
          o.top_centre_camera_mm[1],
          o.top_centre_camera_mm[2]}},
        {"size_mm", o.size_mm},
        {"yaw_deg", o.yaw_deg},
        {"disparity_px", o.disparity_px},
        {"disparity_method", o.disparity_method},
        {"z_mm", o.z_mm},
        {"confidence", o.confidence},
        {"colour_rgb", {o.colour_rgb[0], o.colour_rgb[1], o.colour_rgb[2]}},
        {"left", PixelGeometry(left[o.left])},
        {"right", PixelGeometry(right[o.right])}};
    nlohmann::json corners = nlohmann::json::array();
    for (const cv::Vec3d& v : o.top_vertices_table_mm) {
      corners.push_back({v[0], v[1], v[2]});
    }
    j["top_vertices_mm"] = corners;
    if (o.height_from_distance_mm) {
      j["height_from_stage_distance_mm"] = *o.height_from_distance_mm;
    }
    objects.push_back(j);
  }
  nlohmann::json unmatched = nlohmann::json::array();
  for (int i : r.unmatched_left) {
    nlohmann::json j = PixelGeometry(left[i]);
    j["image"] = "left";
    unmatched.push_back(j);
  }
  for (int i : r.unmatched_right) {
    nlohmann::json j = PixelGeometry(right[i]);
    j["image"] = "right";
    unmatched.push_back(j);
  }
  const cv::Vec3d& t = r.table_from_camera_translation_mm;
  nlohmann::json j = {
      {"objects", objects},
      {"unmatched", unmatched},
      {"stage_distance_mm", r.reference.offset_mm},
      {"stage_distance_source",
       !stage.plane        ? "given"
       : stage.plane_given ? "given table plane"
                           : "fitted table plane"},
      {"units", "mm"},
      {"frames",
       {{"centre_mm",
         "table: z up, origin on the table under the left "
         "camera centre, x along the camera's x"},
        {"top_centre_camera_mm", "left rectified camera"},
        {"table_from_camera",
         {{"rotation", Matrix(r.table_from_camera_rotation)},
          {"translation_mm", {t[0], t[1], t[2]}}}},
        {"rect_left_from_left",
         Matrix(rig.rectification.rect_left_from_left)}}},
      {"table_plane",
       {{"normal",
         {r.reference.normal[0], r.reference.normal[1], r.reference.normal[2]}},
        {"offset_mm", r.reference.offset_mm}}}};
  if (stage.plane && stage.stage_distance_mm > 0) {
    j["stage_distance_given_mm"] = stage.stage_distance_mm;
  }
  return j;
}

}  // namespace stereocell::objects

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

// The inside of an outline (image pixels) as a mask of `box`'s size.
cv::Mat FilledOutline(const std::vector<cv::Point>& outline,
                      const cv::Rect& box) {
  cv::Mat mask = cv::Mat::zeros(box.size(), CV_8U);
  const std::vector<std::vector<cv::Point>> c = {outline};
  cv::drawContours(mask,
                   c,
                   0,
                   cv::Scalar(255),
                   cv::FILLED,
                   cv::LINE_8,
                   cv::noArray(),
                   0,
                   -box.tl());
  return mask;
}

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
//
// Given the table's disparity plane, a second model is tried beside the
// one shift: a top parallel to the table, whose disparity varies across
// it as the table's does (scaled by the top's own disparity over the
// table's, both with doffs); the model with the smaller SSD wins. On a
// table tilted towards the cameras a box's top is the second, while the
// visible top of a round object (an apple) faces the cameras and is the
// first.
double AlignedDisparity(const cv::Mat& left,
                        const cv::Mat& right,
                        const Detection& top,
                        double start,
                        const stereo::DisparityPlane* table = nullptr,
                        double doffs = 0) {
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
  // The parallel model's offset from the centroid's disparity at (x, y).
  const cv::Point2d c = top.shape.centre;
  double ka = 0, kb = 0;
  if (table != nullptr) {
    const double base = table->At(c.x, c.y) + doffs;
    const double k = base > 0 ? (start + doffs) / base : 1;
    ka = k * table->a;
    kb = k * table->b;
  }
  const int margin = static_cast<int>(std::ceil(std::abs(ka) * box.width +
                                                std::abs(kb) * box.height)) +
                     1;
  const cv::Rect moved(box.x - d0 - kSearch - margin,
                       box.y,
                       box.width + 2 * (kSearch + margin),
                       box.height);
  if ((moved & image) != moved) return NAN;
  cv::Mat mask = FilledOutline(top.outline, box);
  cv::dilate(mask,
             mask,
             cv::getStructuringElement(cv::MORPH_ELLIPSE,
                                       {2 * kRing + 1, 2 * kRing + 1}));
  cv::Mat l, r;
  left(box).convertTo(l, CV_32F);
  right(moved).convertTo(r, CV_32F);
  const int ch = l.channels();
  // SSD of shift d = d0 + kSearch - k, with the per-pixel offset of the
  // model (0: one shift), right pixels sampled linearly.
  const auto curve = [&](bool parallel) {
    std::vector<double> ssd(2 * kSearch + 1, 0);
    for (int k = 0; k <= 2 * kSearch; ++k) {
      const double d = d0 + kSearch - k;
      double sum = 0;
      for (int y = 0; y < box.height; ++y) {
        const float* lp = l.ptr<float>(y);
        const float* rp = r.ptr<float>(y);
        const uchar* m = mask.ptr<uchar>(y);
        for (int x = 0; x < box.width; ++x) {
          if (!m[x]) continue;
          const double offset =
              parallel ? ka * (x + box.x - c.x) + kb * (y + box.y - c.y) : 0;
          // The right column, in `moved`'s coordinates.
          const double xr = x + box.x - (d + offset) - moved.x;
          const int x0 = static_cast<int>(std::floor(xr));
          const float t = static_cast<float>(xr - x0);
          if (x0 < 0 || x0 + 1 >= r.cols) continue;
          for (int q = 0; q < ch; ++q) {
            // Truncated: where a side face borders the top in one view
            // and the table in the other, the difference is large at
            // every shift and must not pull the minimum.
            const double v =
                (1 - t) * rp[x0 * ch + q] + t * rp[(x0 + 1) * ch + q];
            const double diff = lp[x * ch + q] - v;
            sum += std::min(diff * diff, kTruncate * kTruncate);
          }
        }
      }
      ssd[k] = sum;
    }
    return ssd;
  };
  std::vector<double> ssd = curve(false);
  if (table != nullptr && margin > 2) {
    std::vector<double> tilted = curve(true);
    if (*std::min_element(tilted.begin(), tilted.end()) <
        *std::min_element(ssd.begin(), ssd.end())) {
      ssd.swap(tilted);
    }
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

// The share of a top's pixels (its outline eroded by 3 px) where the left
// image has structure for a matcher: a grey-level gradient of at least
// kTextureGrey per pixel. A flat-colour top has none: a matcher's values
// inside it are its smoothness prior spreading in from the outline.
double TopTexture(const cv::Mat& image, const Detection& top) {
  constexpr double kTextureGrey = 4;
  if (image.empty() || top.outline.size() < 3) return 0;
  const cv::Rect box =
      cv::boundingRect(top.outline) & cv::Rect(0, 0, image.cols, image.rows);
  if (box.width < 8 || box.height < 8) return 0;
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image(box), grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = image(box);
  }
  cv::Mat gx, gy, mag;
  cv::Sobel(grey, gx, CV_32F, 1, 0, 3, 1.0 / 8);
  cv::Sobel(grey, gy, CV_32F, 0, 1, 3, 1.0 / 8);
  cv::magnitude(gx, gy, mag);
  cv::Mat mask = FilledOutline(top.outline, box);
  cv::erode(mask, mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
  const int inside = cv::countNonZero(mask);
  if (inside == 0) return 0;
  const cv::Mat textured = (mag >= kTextureGrey) & mask;
  return cv::countNonZero(textured) / static_cast<double>(inside);
}

// The table frame: the one given with the plane, else the plane's.
void TableFrame(const StageModel& stage,
                const cloud::Plane& reference,
                StageObjects* out) {
  if (stage.frame && stage.plane) {
    out->table_from_camera_rotation = stage.frame->first;
    out->table_from_camera_translation_mm = stage.frame->second;
  } else {
    cloud::TableFrameOf(reference,
                        &out->table_from_camera_rotation,
                        &out->table_from_camera_translation_mm);
  }
}

// The class of a top seen in both views: theirs when they agree; for
// neighbouring classes the more confident view decides; "other" yields to
// a class.
ShapeClass AgreedClass(const Detection& l, const Detection& r) {
  if (l.shape.shape == r.shape.shape) return l.shape.shape;
  if (l.shape.shape == ShapeClass::kOther) return r.shape.shape;
  if (r.shape.shape == ShapeClass::kOther) return l.shape.shape;
  return l.shape.confidence >= r.shape.confidence ? l.shape.shape
                                                  : r.shape.shape;
}

double Wrap(double deg, double period) {
  double a = std::fmod(deg, period);
  if (a < 0) a += period;
  return a;
}

// The object's 3D geometry from its top disparity: the top centre, the
// height above the reference plane, the table-frame centre and corners,
// the size (both views averaged when the right top is known) and yaw.
// False when the disparity puts the top at or behind infinity.
bool FillGeometry(const Detection& l,
                  const Detection* r,
                  const StereoRig& rig,
                  const StageModel& stage,
                  const StageObjects& out,
                  StageObject* object) {
  StageObject& o = *object;
  const cv::Matx44d& q = rig.rectification.disparity_to_depth;
  const double f = rig.rectification.f_px();
  const cv::Vec4d h =
      q * cv::Vec4d(l.shape.centre.x, l.shape.centre.y, o.disparity_px, 1);
  if (!(h[3] > 0)) return false;  // at or behind infinity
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
    o.top_vertices_table_mm.push_back(out.table_from_camera_rotation * camera +
                                      out.table_from_camera_translation_mm);
  }
  o.colour_rgb = cv::Vec3b(l.colour[2], l.colour[1], l.colour[0]);
  // Pixels to mm at the top's depth, averaged over the two views.
  const double mm = o.z_mm / f;
  const cv::Size2d px =
      r != nullptr
          ? cv::Size2d((l.shape.size.width + r->shape.size.width) / 2,
                       (l.shape.size.height + r->shape.size.height) / 2)
          : cv::Size2d(l.shape.size.width, l.shape.size.height);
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
  return true;
}

}  // namespace

HeightSweep SweepTopHeight(const cv::Mat& left_image,
                           const cv::Mat& right_image,
                           const Detection& top,
                           const cloud::Plane& table,
                           const stereo::DisparityPlane& dp,
                           const StereoRig& rig,
                           double max_height_mm) {
  HeightSweep out;
  constexpr int kRing = 2;
  constexpr float kTruncate = 24;  // grey levels
  const double doffs = rig.rectification.doffs_px();
  const double offset = table.offset_mm;
  const cv::Rect image(0, 0, left_image.cols, left_image.rows);
  cv::Rect box = cv::boundingRect(top.outline);
  box = cv::Rect(box.x - kRing,
                 box.y - kRing,
                 box.width + 2 * kRing,
                 box.height + 2 * kRing) &
        image;
  if (box.area() < 16 || offset <= max_height_mm) return out;
  cv::Mat mask = FilledOutline(top.outline, box);
  cv::dilate(mask,
             mask,
             cv::getStructuringElement(cv::MORPH_ELLIPSE,
                                       {2 * kRing + 1, 2 * kRing + 1}));
  // The heights: every half pixel of disparity at the centroid.
  const cv::Point2d centre = top.shape.centre;
  const double d0 = dp.At(centre.x, centre.y) + doffs;
  const double k_lo = offset / (offset + 10);
  double k_hi = offset / (offset - max_height_mm);
  // No higher than puts the box's left edge past the right image's.
  for (const int y : {box.y, box.br().y - 1}) {
    const double d = dp.At(box.x, y) + doffs;
    if (d > 0) k_hi = std::min(k_hi, (box.x + doffs - 1) / d);
  }
  if (!(k_hi > k_lo)) return out;
  const int steps =
      std::max(3, static_cast<int>(std::ceil((k_hi - k_lo) * d0 / 0.5)));
  std::vector<double> total(static_cast<std::size_t>(steps) + 1, 0);
  cv::Mat l;
  left_image(box).convertTo(l, CV_32F);
  const int ch = l.channels();
  cv::Mat rf;
  right_image.convertTo(rf, CV_32F);
  // The left top's zero-mean values (the cameras' gains differ).
  cv::Scalar lmean = cv::mean(l, mask);
  std::vector<cv::Point> pixels;
  cv::findNonZero(mask, pixels);
  std::vector<float> warped(pixels.size() * ch);
  bool inside_all = true;
  for (int s = 0; s <= steps && inside_all; ++s) {
    const double k = k_lo + (k_hi - k_lo) * s / steps;
    cv::Scalar rmean(0, 0, 0, 0);
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      const int x = pixels[i].x + box.x, y = pixels[i].y + box.y;
      const double xr = x - (k * (dp.At(x, y) + doffs) - doffs);
      if (!(xr >= 0) || xr > rf.cols - 1.001) {
        inside_all = false;  // cannot happen with k_hi as above
        break;
      }
      const int x0 = static_cast<int>(xr);
      const float t = static_cast<float>(xr - x0);
      const float* row = rf.ptr<float>(y);
      for (int q = 0; q < ch; ++q) {
        const float v = (1 - t) * row[x0 * ch + q] + t * row[(x0 + 1) * ch + q];
        warped[i * ch + q] = v;
        rmean[q] += v;
      }
    }
    if (!inside_all) break;
    for (int q = 0; q < ch; ++q) rmean[q] /= static_cast<double>(pixels.size());
    double sum = 0;
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      const float* lp = l.ptr<float>(pixels[i].y) + pixels[i].x * ch;
      double cost = 0;
      for (int q = 0; q < ch; ++q) {
        const float diff = static_cast<float>((lp[q] - lmean[q]) -
                                              (warped[i * ch + q] - rmean[q]));
        cost += std::min(diff * diff, kTruncate * kTruncate);
      }
      sum += cost;
    }
    total[static_cast<std::size_t>(s)] = sum;
  }
  if (!inside_all) return out;
  // The best step, refined by a parabola; NaN at the sweep's ends.
  auto best_of = [&](const double* v, int n, double* at) {
    const int b = static_cast<int>(std::min_element(v, v + n) - v);
    if (b == 0 || b == n - 1) return false;
    const double a = v[b - 1], m = v[b], cc = v[b + 1];
    const double denom = a - 2 * m + cc;
    *at = b + (denom > 0 ? 0.5 * (a - cc) / denom : 0);
    return true;
  };
  auto height_at = [&](double step) {
    const double k = k_lo + (k_hi - k_lo) * step / steps;
    return offset * (1 - 1 / k);
  };
  const int n = steps + 1;
  double at = 0;
  if (!best_of(total.data(), n, &at)) return out;
  out.height_mm = height_at(at);
  const double k = k_lo + (k_hi - k_lo) * at / steps;
  out.disparity_px = k * d0 - doffs;
  return out;
}

// The height of an object from the dense disparity over its blob (the top
// and the sides seen, eroded by 2 px: a matcher fattens edges; where known
// only within 3 px of its pixels that stand off the table themselves): each
// measured pixel's height above the table, and of those the highest fifth,
// the top's: their median and its spread. NaN when fewer than 20 pixels,
// or a twentieth of the blob, are measured.
HeightSweep DenseTopHeight(const cv::Mat& disparity,
                           const Detection& d,
                           const cloud::Plane& table,
                           const StereoRig& rig) {
  HeightSweep out;
  if (disparity.empty() || d.blob_outline.size() < 3) return out;
  const cv::Rect image(0, 0, disparity.cols, disparity.rows);
  const cv::Rect box = cv::boundingRect(d.blob_outline) & image;
  if (box.area() == 0) return out;
  cv::Mat mask = FilledOutline(d.blob_outline, box);
  cv::erode(mask, mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  if (!d.evidence.empty() && d.evidence.size() == box.size()) {
    // Only where the pixel itself stands off the table, or next to it.
    cv::Mat near;
    cv::dilate(
        d.evidence, near, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
    mask &= near;
  }
  const cv::Matx44d& q = rig.rectification.disparity_to_depth;
  std::vector<std::pair<double, double>> heights;  // height, disparity
  int inside = 0;
  for (int y = 0; y < box.height; ++y) {
    const float* dp = disparity.ptr<float>(y + box.y) + box.x;
    const uchar* m = mask.ptr<uchar>(y);
    for (int x = 0; x < box.width; ++x) {
      if (!m[x]) continue;
      ++inside;
      if (!std::isfinite(dp[x])) continue;
      const cv::Vec4d h = q * cv::Vec4d(x + box.x, y + box.y, dp[x], 1);
      if (!(h[3] > 0)) continue;
      heights.emplace_back(
          table.SignedDistance(cv::Point3f(static_cast<float>(h[0] / h[3]),
                                           static_cast<float>(h[1] / h[3]),
                                           static_cast<float>(h[2] / h[3]))),
          dp[x]);
    }
  }
  if (heights.size() < 20 ||
      20 * heights.size() < static_cast<std::size_t>(inside)) {
    return out;
  }
  std::sort(heights.begin(), heights.end());
  const std::vector<std::pair<double, double>> top(
      heights.begin() + static_cast<std::ptrdiff_t>(heights.size() * 4 / 5),
      heights.end());
  out.height_mm = top[top.size() / 2].first;
  std::vector<double> dev, disp;
  for (const auto& h : top) {
    dev.push_back(std::abs(h.first - out.height_mm));
    disp.push_back(h.second);
  }
  std::nth_element(dev.begin(), dev.begin() + dev.size() / 2, dev.end());
  std::nth_element(disp.begin(), disp.begin() + disp.size() / 2, disp.end());
  out.spread_mm = 1.4826 * dev[dev.size() / 2];
  out.disparity_px = disp[disp.size() / 2];
  out.blocks = static_cast<int>(top.size());
  return out;
}

StageObjects LocateOnTable(const std::vector<Detection>& left,
                           const std::vector<Detection>& right,
                           const StereoRig& rig,
                           const StageModel& stage,
                           const stereo::DisparityPlane& dp,
                           const cv::Mat& disparity,
                           const cv::Mat& left_image,
                           const cv::Mat& right_image,
                           double max_height_mm) {
  STEREOCELL_CHECK(rig.has_rectification);
  StageObjects out;
  out.reference = stage.Reference();
  TableFrame(stage, out.reference, &out);
  std::vector<uint8_t> right_used(right.size(), 0);
  for (std::size_t i = 0; i < left.size(); ++i) {
    const Detection& l = left[i];
    // The highest of the blob's measured pixels. (The median inside the
    // top, as LocateObjects takes it, measures a box's floor and a mug's
    // inside on the real table scenes: an open box 10 mm high, not 71.)
    HeightSweep sweep = DenseTopHeight(disparity, l, out.reference, rig);
    const bool dense = std::isfinite(sweep.disparity_px);
    if (!dense) {
      sweep = SweepTopHeight(
          left_image, right_image, l, out.reference, dp, rig, max_height_mm);
    }
    if (!std::isfinite(sweep.disparity_px)) {
      out.unmatched_left.push_back(static_cast<int>(i));
      continue;
    }
    // The right top where the height puts this one: nearest within a
    // quarter of its size (and 10 px).
    const cv::Point2d expected(l.shape.centre.x - sweep.disparity_px,
                               l.shape.centre.y);
    const double gate = std::max(
        10.0, 0.25 * std::max(l.shape.size.width, l.shape.size.height));
    int match = -1;
    double best = gate;
    for (std::size_t j = 0; j < right.size(); ++j) {
      if (right_used[j]) continue;
      const double dist = cv::norm(right[j].shape.centre - expected);
      if (dist < best) {
        best = dist;
        match = static_cast<int>(j);
      }
    }
    StageObject o;
    o.left = static_cast<int>(i);
    o.right = match;
    o.shape = l.shape.shape;
    o.confidence = l.shape.confidence;
    const Detection* r = nullptr;
    if (match >= 0) {
      right_used[static_cast<std::size_t>(match)] = 1;
      r = &right[static_cast<std::size_t>(match)];
      o.shape = AgreedClass(l, *r);
      o.confidence = std::min(l.shape.confidence, r->shape.confidence);
    }
    o.disparity_px = sweep.disparity_px;
    o.disparity_method = dense ? "dense top" : "height sweep";
    // A top cut out of its blob is a top of its own: its outline, aligned
    // between the views near that disparity, measures it best (on the
    // rendered stages with the true plane given: heights 0.90 / 1.29 mm
    // mean / max against 2.95 / 5.49 mm from the blob's highest pixels).
    // So is a top without texture: what a matcher gives inside it is
    // spread in from its outline (the 10 rendered flat-colour stages:
    // heights 1.99 / 8.50 mm mean / max from the highest fifth, 1.75 /
    // 4.99 mm aligned; the 18 real tables: the same heights, their tops
    // have texture).
    const double aligned =
        l.top_cut || (dense && TopTexture(left_image, l) < 0.1)
            ? AlignedDisparity(left_image,
                               right_image,
                               l,
                               sweep.disparity_px,
                               &dp,
                               rig.rectification.doffs_px())
            : NAN;
    if (std::isfinite(aligned)) {
      o.disparity_px = aligned;
      o.disparity_method = "aligned";
    }
    if (!FillGeometry(l, r, rig, stage, out, &o)) {
      out.unmatched_left.push_back(static_cast<int>(i));
      continue;
    }
    if (!std::isfinite(aligned) && std::isfinite(sweep.height_mm)) {
      o.height_mm = sweep.height_mm;  // of the top's pixels, not its centre
      o.height_spread_mm = sweep.spread_mm;
      o.height_blocks = sweep.blocks;
    }
    out.objects.push_back(o);
  }
  for (std::size_t j = 0; j < right.size(); ++j) {
    if (!right_used[j]) out.unmatched_right.push_back(static_cast<int>(j));
  }
  return out;
}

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
  TableFrame(stage, out.reference, &out);
  out.unmatched_left = matches.unmatched_left;
  out.unmatched_right = matches.unmatched_right;
  for (const ObjectMatch& m : matches.matches) {
    const Detection& l = left[m.left];
    const Detection& r = right[m.right];
    StageObject o;
    o.left = m.left;
    o.right = m.right;
    o.shape = AgreedClass(l, r);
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
    if (!FillGeometry(l, &r, rig, stage, out, &o)) continue;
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
        {"right",
         o.right >= 0 ? PixelGeometry(right[o.right]) : nlohmann::json()}};
    if (std::isfinite(o.height_spread_mm)) {
      j["height_spread_mm"] = o.height_spread_mm;
      j["height_pixels"] = o.height_blocks;
    }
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
       : stage.frame       ? "registered table"
       : stage.plane_given ? "given table plane"
                           : "fitted table plane"},
      {"units", "mm"},
      {"frames",
       {{"centre_mm",
         stage.frame && stage.plane
             ? "table: the registered board's, z up, origin at its inner "
               "corner nearest the left image's top-left, x along its rows"
             : "table: z up, origin on the table under the left "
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

#include "stereocell/objects/plane_parallax.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"
#include "stereocell/core/parallel.h"
#include "stereocell/objects/masks.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace stereocell::objects {

bool ParallaxOptions::Check(std::string* error) const {
  const char* s = "ParallaxOptions";
  if (work_max_side < 64) {
    return ViolatedConstraint(
        error, s, "work_max_side", work_max_side, "work_max_side >= 64");
  }
  if (!(threshold_sigmas > 0 && table_sigmas > 0 && texture_factor > 0)) {
    return ViolatedConstraint(error,
                              s,
                              "threshold_sigmas",
                              threshold_sigmas,
                              "threshold_sigmas, table_sigmas and "
                              "texture_factor > 0");
  }
  if (!(edge_sigmas > 0)) {
    return ViolatedConstraint(
        error, s, "edge_sigmas", edge_sigmas, "edge_sigmas > 0");
  }
  if (!(shadow_floor >= 0 && shadow_floor < 1)) {
    return ViolatedConstraint(
        error, s, "shadow_floor", shadow_floor, "0 <= shadow_floor < 1");
  }
  if (!(closing_mm >= 0 && gain_window_mm > 0)) {
    return ViolatedConstraint(error,
                              s,
                              "closing_mm",
                              closing_mm,
                              "closing_mm >= 0 and gain_window_mm > 0");
  }
  return true;
}

namespace {

// The median of `values` where `mask` is set (0 when none is).
double MaskedMedian(const cv::Mat& values, const cv::Mat& mask) {
  std::vector<float> v;
  v.reserve(values.total() / 2);
  for (int y = 0; y < values.rows; ++y) {
    const float* p = values.ptr<float>(y);
    const uchar* m = mask.ptr<uchar>(y);
    for (int x = 0; x < values.cols; ++x) {
      if (m[x]) v.push_back(p[x]);
    }
  }
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// A wide blur of `image` over `mask` only (normalised convolution): what
// the masked part would look like, filled in from around.
cv::Mat MaskedBlur(const cv::Mat& image, const cv::Mat& mask, double sigma) {
  cv::Mat weight, num, den;
  mask.convertTo(weight, CV_32F, 1 / 255.0);
  std::vector<cv::Mat> ch;
  cv::split(image, ch);
  cv::GaussianBlur(weight, den, cv::Size(), sigma);
  cv::max(den, 1e-3, den);
  for (cv::Mat& c : ch) {
    cv::GaussianBlur(c.mul(weight), num, cv::Size(), sigma);
    c = num / den;
  }
  cv::Mat out;
  cv::merge(ch, out);
  return out;
}

// The table's light varies over this (a lamp's falloff, vignetting), mm.
constexpr double kLightWindowMm = 60;

// `values` (CV_32F) where `mask` is set, smoothed over `sigma` px and
// filled in where it is not (`fallback` far from any), computed at an
// eighth of the size: the light of the table under an object.
cv::Mat SmoothFill(const cv::Mat& values,
                   const cv::Mat& mask,
                   double sigma,
                   double fallback) {
  const cv::Size small(std::max(1, values.cols / 8),
                       std::max(1, values.rows / 8));
  cv::Mat weight, v, w, num, den;
  mask.convertTo(weight, CV_32F, 1 / 255.0);
  cv::resize(values.mul(weight), v, small, 0, 0, cv::INTER_AREA);
  cv::resize(weight, w, small, 0, 0, cv::INTER_AREA);
  const double s = std::max(1.0, sigma / 8);
  cv::GaussianBlur(v, num, cv::Size(), s);
  cv::GaussianBlur(w, den, cv::Size(), s);
  cv::Mat out(small, CV_32F);
  for (int y = 0; y < small.height; ++y) {
    for (int x = 0; x < small.width; ++x) {
      const float d = den.at<float>(y, x);
      out.at<float>(y, x) =
          d > 0.01f ? num.at<float>(y, x) / d : static_cast<float>(fallback);
    }
  }
  cv::resize(out, out, values.size(), 0, 0, cv::INTER_LINEAR);
  return out;
}

cv::Mat MaxOverChannels(const cv::Mat& image) {
  std::vector<cv::Mat> ch;
  cv::split(image, ch);
  cv::Mat out = ch[0].clone();
  for (std::size_t k = 1; k < ch.size(); ++k) out = cv::max(out, ch[k]);
  return out;
}

cv::Mat Ellipse(double diameter_px) {
  const int k = std::max(1, static_cast<int>(std::lround(diameter_px)) | 1);
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k});
}

// The median of `values` over `mask`, NaN when the mask is empty.
double MedianOr(const cv::Mat& values, const cv::Mat& mask) {
  return cv::countNonZero(mask) > 0 ? MaskedMedian(values, mask) : NAN;
}

struct ViewResult {
  cv::Mat mask, evidence, seen, difference;
  double sigma = 0;
};

// One view: `self` and `other` at the working scale (CV_32FC3), `plane`
// the table's disparity over this view's pixels with the other view at
// x - d (negative d: the other view lies to the right).
ViewResult OneView(const cv::Mat& self,
                   const cv::Mat& other,
                   const stereo::DisparityPlane& plane,
                   double px_per_mm,
                   const ParallaxOptions& o) {
  ViewResult r;
  const cv::Scalar nan = cv::Scalar::all(NAN);
  cv::Mat warped = stereo::WarpByPlane(other, plane, nan);
  std::vector<cv::Mat> ch;
  cv::split(warped, ch);
  cv::Mat seen = ch[0] == ch[0];  // not NaN
  // Two pixels in from the edge of what the other view sees.
  cv::erode(seen, seen, cv::Mat::ones(5, 5, CV_8U));
  warped.setTo(cv::Scalar::all(0), ~seen);
  // 1. The local gain between the views taken out, then the difference.
  const double gain_sigma = std::max(2.0, o.gain_window_mm * px_per_mm / 2);
  const cv::Mat self_mean = MaskedBlur(self, seen, gain_sigma);
  const cv::Mat other_mean = MaskedBlur(warped, seen, gain_sigma);
  cv::Mat ratio;
  cv::divide(self_mean, cv::max(other_mean, 1.0), ratio);
  cv::Mat diff = cv::abs(self - warped.mul(ratio));
  cv::Mat difference = MaxOverChannels(diff);
  cv::GaussianBlur(difference, difference, cv::Size(), 1.0);
  difference.setTo(0, ~seen);
  // 2. Off the plane: above threshold_sigmas of the image's own noise.
  r.sigma = std::max(0.5, 1.4826 * MaskedMedian(difference, seen));
  cv::Mat off = (difference > o.threshold_sigmas * r.sigma) & seen;
  const cv::Mat closing = Ellipse(o.closing_mm * px_per_mm);
  cv::morphologyEx(off, off, cv::MORPH_CLOSE, closing);
  // 3. The other view's occlusions look like the table: given back.
  cv::Mat around;
  cv::dilate(FillHoles(off), around, closing);
  const cv::Mat free = seen & ~around;
  const cv::Mat table = MaskedBlur(self, free, 4 * gain_sigma / 3);
  cv::Mat table_diff = MaxOverChannels(cv::abs(self - table));
  const double table_sigma =
      std::max(0.5, 1.4826 * MaskedMedian(table_diff, free));
  cv::GaussianBlur(table_diff, table_diff, cv::Size(), 1.5);
  cv::Mat grey, edges;
  cv::cvtColor(self, grey, cv::COLOR_BGR2GRAY);
  cv::GaussianBlur(grey, grey, cv::Size(), 1.0);
  cv::Laplacian(grey, edges, CV_32F);
  edges = cv::abs(edges);
  cv::GaussianBlur(edges, edges, cv::Size(), 1.0);
  const double table_edges = std::max(1e-3, MaskedMedian(edges, free));
  const cv::Mat like_table = (table_diff < o.table_sigmas * table_sigma) &
                             (edges < o.texture_factor * table_edges);
  cv::Mat mask = off & ~like_table;
  cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, closing);
  // 4. Grown into what differs from the table in chroma, where it touches
  // what stands off it: a horizontal edge shows no parallax (it looks the
  // same shifted along itself), so the outline of a coloured top can stay
  // open there. Shadows differ in lightness, not chroma: they stay table.
  // A coloured mark that touches nothing off the table is not grown into.
  cv::Mat lab_self, lab_table;
  cv::cvtColor(self / 255, lab_self, cv::COLOR_BGR2Lab);
  cv::cvtColor(table / 255, lab_table, cv::COLOR_BGR2Lab);
  std::vector<cv::Mat> ls, lt;
  cv::split(lab_self, ls);
  cv::split(lab_table, lt);
  cv::Mat da = ls[1] - lt[1], db = ls[2] - lt[2], chroma;
  cv::sqrt(da.mul(da) + db.mul(db), chroma);
  cv::GaussianBlur(chroma, chroma, cv::Size(), 1.5);
  const double chroma_sigma =
      std::max(0.5, 1.4826 * MaskedMedian(chroma, free));
  const cv::Mat coloured = (chroma > o.table_sigmas * chroma_sigma) & seen;
  mask |= Touching(coloured, mask) & coloured;
  // 4c. Darker than any shadow, where it touches what stands off. The
  // table's light there from its lit pixels around (not from the object
  // itself: its inside is 'free' where its outline is open).
  {
    const double lit = MaskedMedian(grey, free);
    const cv::Mat light = free & (grey >= o.shadow_floor * lit);
    const cv::Mat table_light =
        SmoothFill(grey, light, kLightWindowMm * px_per_mm, lit);
    // Opened by the closing's disc: a dark cable leading off to the
    // image's border is not grown along (it is thinner than that), the
    // black top it plugs into is.
    cv::Mat dark = (grey < o.shadow_floor * table_light) & seen;
    cv::morphologyEx(dark, dark, cv::MORPH_OPEN, closing);
    mask |= Touching(dark, mask) & dark;
  }
  // 4b. Closed by the image's own edges where a top is lighter than the
  // table: a white top on a white table shows parallax only where its
  // outline has contrast (against its shadow) and not along it, so its
  // outline stays open. Edges (Canny, thresholds at edge_sigmas times the
  // table's median gradient) that touch what stands off the table may
  // close it: each region they enclose that was open before is taken when
  // it is lighter than the table around it by table_sigmas; a shadow
  // enclosed by its own outline is darker, the table within a loop of
  // cable the same.
  cv::Mat closed_by_edges = cv::Mat::zeros(mask.size(), CV_8U);
  {
    cv::Mat gx, gy, magnitude;
    cv::Sobel(grey, gx, CV_32F, 1, 0, 3);
    cv::Sobel(grey, gy, CV_32F, 0, 1, 3);
    cv::magnitude(gx, gy, magnitude);
    // Canny takes 16-bit gradients: scaled by 8 so that a fraction of a
    // Sobel unit still counts (|gx| of 8-bit grey is at most 1020, 8160
    // scaled), the thresholds with them. The table's median at least 0.5
    // (1/16 grey level a pixel): without noise every step would be an
    // edge.
    constexpr double kGradientScale = 8;
    const double table_gradient = std::max(0.5, MaskedMedian(magnitude, free));
    cv::Mat dx, dy, contour;
    gx.convertTo(dx, CV_16S, kGradientScale);
    gy.convertTo(dy, CV_16S, kGradientScale);
    cv::Canny(dx,
              dy,
              contour,
              kGradientScale * o.edge_sigmas * table_gradient,
              kGradientScale * 2 * o.edge_sigmas * table_gradient,
              true);
    // Touching within 2 px: Canny breaks its chains at T-junctions, where
    // a top's outline meets its shadow's.
    cv::Mat reach;
    cv::dilate(mask, reach, Ellipse(5));
    const cv::Mat chain = Touching(contour & seen, reach) & (contour | mask);
    // The chains thickened by 2 px: the gap Canny leaves at such a
    // junction is a few pixels.
    cv::Mat wall;
    cv::dilate(chain | mask, wall, Ellipse(5));
    const cv::Mat before = FillHoles(mask);
    const cv::Mat after = FillHoles(wall);
    const cv::Mat enclosed = after & ~before & ~wall;
    cv::Mat parts, stats, centroids;
    const int np = cv::connectedComponentsWithStats(
        enclosed, parts, stats, centroids, 4, CV_32S);
    // The table around a region: the first pixel beyond the wall (which
    // reaches 2 px past the chain, the region starting a pixel past
    // that), 3 px from the chain, where its blur (1 px) has faded.
    const cv::Mat ring_kernel = Ellipse(13);
    // A top is no smaller than the closing's disc.
    const double min_area = cv::countNonZero(closing);
    for (int k = 1; k < np; ++k) {
      if (stats.at<int>(k, cv::CC_STAT_AREA) < min_area) continue;
      const cv::Rect box = cv::Rect(stats.at<int>(k, cv::CC_STAT_LEFT) - 8,
                                    stats.at<int>(k, cv::CC_STAT_TOP) - 8,
                                    stats.at<int>(k, cv::CC_STAT_WIDTH) + 16,
                                    stats.at<int>(k, cv::CC_STAT_HEIGHT) + 16) &
                           cv::Rect(0, 0, mask.cols, mask.rows);
      const cv::Mat region = parts(box) == k;
      cv::Mat ring;
      cv::dilate(region, ring, ring_kernel);
      ring &= ~after(box) & seen(box);
      const double inside = MedianOr(grey(box), region);
      const double outside = MedianOr(grey(box), ring);
      if (inside > outside + o.table_sigmas * table_sigma) {
        closed_by_edges(box) |= region;
      }
    }
    cv::Mat grown;
    cv::dilate(closed_by_edges, grown, cv::Mat::ones(5, 5, CV_8U));
    closed_by_edges |= grown & wall;
    mask |= closed_by_edges;
  }
  // 5. Holes filled, then what looks like the table and reaches the table
  // through such pixels peeled off again: the closings above fatten every
  // outline by up to closing_mm; a mug's dark inside stays, since its rim
  // does not look like the table.
  r.evidence = mask & seen;
  cv::Mat filled = FillHoles(r.evidence);
  // Peeled: what reaches the outside (4-connected) through pixels that
  // look like the table.
  filled &= ~Touching(filled & like_table & ~closed_by_edges, ~filled, 4);
  r.evidence &= filled;
  r.mask = filled;
  r.seen = seen;
  difference.convertTo(
      r.difference, CV_8U, 255.0 / (8 * o.threshold_sigmas * r.sigma));
  return r;
}

}  // namespace

ParallaxForeground PlaneParallaxForeground(const cv::Mat& left,
                                           const cv::Mat& right,
                                           const stereo::DisparityPlane& plane,
                                           double px_per_mm,
                                           const ParallaxOptions& o) {
  CheckOptionsOrThrow(o);
  STEREOCELL_CHECK(left.size() == right.size() && left.type() == right.type() &&
                   left.depth() == CV_8U && px_per_mm > 0);
  const int scale = std::max(
      1,
      static_cast<int>(std::ceil(std::max(left.cols, left.rows) /
                                 static_cast<double>(o.work_max_side))));
  auto prepare = [&](const cv::Mat& image) {
    cv::Mat bgr, small, f;
    if (image.channels() == 1) {
      cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
    } else {
      bgr = image;
    }
    if (scale > 1) {
      cv::resize(bgr,
                 small,
                 cv::Size(left.cols / scale, left.rows / scale),
                 0,
                 0,
                 cv::INTER_AREA);
    } else {
      small = bgr;
    }
    small.convertTo(f, CV_32FC3);
    return f;
  };
  const cv::Mat l = prepare(left), r = prepare(right);
  // The plane at the working scale: x_full = (x + 0.5) s - 0.5.
  const double k = 0.5 * scale - 0.5;
  const stereo::DisparityPlane pl{
      plane.a, plane.b, (plane.c + (plane.a + plane.b) * k) / scale};
  const stereo::DisparityPlane pr = pl.InRightImage();
  // The right view sees the left one at x_r + d: a plane of -d.
  const stereo::DisparityPlane pr_neg{-pr.a, -pr.b, -pr.c};
  ViewResult views[2];
  const double ppm = px_per_mm / scale;
  ParallelFor(2, [&](std::size_t side) {
    views[side] =
        side == 0 ? OneView(l, r, pl, ppm, o) : OneView(r, l, pr_neg, ppm, o);
  });
  ParallaxForeground out;
  auto up = [&](const cv::Mat& m) {
    cv::Mat u;
    cv::resize(m, u, left.size(), 0, 0, cv::INTER_NEAREST);
    return u;
  };
  out.left = up(views[0].mask);
  out.right = up(views[1].mask);
  out.left_evidence = up(views[0].evidence);
  out.right_evidence = up(views[1].evidence);
  out.left_seen = up(views[0].seen);
  out.right_seen = up(views[1].seen);
  out.left_difference = up(views[0].difference);
  out.right_difference = up(views[1].difference);
  out.left_sigma = views[0].sigma;
  out.right_sigma = views[1].sigma;
  return out;
}

}  // namespace stereocell::objects

#include "stereocell/objects/detection.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"
#include "stereocell/objects/masks.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace stereocell::objects {

bool DetectOptions::Check(std::string* error) const {
  if (work_max_side < 64) {
    return ViolatedConstraint(error,
                              "DetectOptions",
                              "work_max_side",
                              work_max_side,
                              "work_max_side >= 64");
  }
  if (!(meanshift_spatial > 0 && meanshift_colour > 0)) {
    return ViolatedConstraint(error,
                              "DetectOptions",
                              "meanshift_spatial",
                              meanshift_spatial,
                              "meanshift windows > 0");
  }
  if (!(table_colour_distance > 0)) {
    return ViolatedConstraint(error,
                              "DetectOptions",
                              "table_colour_distance",
                              table_colour_distance,
                              "table_colour_distance > 0");
  }
  if (!(min_area_share > 0 && min_area_share < 0.5)) {
    return ViolatedConstraint(error,
                              "DetectOptions",
                              "min_area_share",
                              min_area_share,
                              "0 < min_area_share < 0.5");
  }
  if (!(canny_low > 0 && canny_high > canny_low)) {
    return ViolatedConstraint(error,
                              "DetectOptions",
                              "canny_high",
                              canny_high,
                              "0 < canny_low < canny_high");
  }
  return shape.Check(error);
}

namespace {

// Lab distance with lightness at half weight.
float ColourDistance(const cv::Vec3f& a, const cv::Vec3f& b) {
  const float dl = 0.5f * (a[0] - b[0]), da = a[1] - b[1], db = a[2] - b[2];
  return std::sqrt(dl * dl + da * da + db * db);
}

// The dominant colour: the per-channel median of the filtered image.
cv::Vec3f DominantColour(const cv::Mat& lab) {
  cv::Vec3f out;
  std::vector<cv::Mat> ch;
  cv::split(lab, ch);
  for (int k = 0; k < 3; ++k) {
    std::vector<float> v(ch[k].begin<float>(), ch[k].end<float>());
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    out[k] = v[v.size() / 2];
  }
  return out;
}

// Otsu's threshold of values in [0, 100] (Lab lightness).
double OtsuThreshold(const std::vector<float>& v) {
  constexpr int kBins = 101;
  std::vector<double> hist(kBins, 0);
  for (float x : v) hist[std::clamp(static_cast<int>(x), 0, kBins - 1)] += 1;
  const double total = static_cast<double>(v.size());
  double sum = 0;
  for (int i = 0; i < kBins; ++i) sum += i * hist[i];
  double best = 0, w0 = 0, sum0 = 0, threshold = 50;
  for (int t = 0; t < kBins - 1; ++t) {
    w0 += hist[t];
    sum0 += t * hist[t];
    if (w0 == 0 || w0 == total) continue;
    const double m0 = sum0 / w0, m1 = (sum - sum0) / (total - w0);
    const double between = w0 * (total - w0) * (m0 - m1) * (m0 - m1);
    if (between > best) {
      best = between;
      threshold = t + 0.5;
    }
  }
  return threshold;
}

// The largest 8-connected piece of `mask`, holes filled; its outer
// contour in `outline`.
cv::Mat LargestFilled(const cv::Mat& mask, std::vector<cv::Point>* outline) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(
      mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  cv::Mat out = cv::Mat::zeros(mask.size(), CV_8U);
  int best = -1;
  double best_area = 0;
  for (int i = 0; i < static_cast<int>(contours.size()); ++i) {
    const double a = cv::contourArea(contours[i]);
    if (a > best_area) {
      best_area = a;
      best = i;
    }
  }
  if (best >= 0) {
    cv::drawContours(out, contours, best, cv::Scalar(255), cv::FILLED);
    *outline = contours[best];
  }
  return out;
}

// A piece of foreground of at least `min_area` with at least this share
// of its pixels inside a larger one's convex hull is part of it. (0.9 left
// a lying cup's highlight a second object where the table plane was
// another scene's, 1.7 mm away at a corner: 85 % of it lay within the
// ring's hull; 0.8 changes none of the 18 real dev scenes' or the 20
// rendered stages' objects.)
constexpr double kNestedShare = 0.8;
// A top stands off the table: at least this share of its pixels do so
// themselves (the parallax's evidence), where that is known.
constexpr double kTopEvidence = 0.5;

// The blobs of `foreground` (8-connected, holes filled) into *labels
// (CV_32S, 0 the table) and their bounding boxes into (*boxes)[label]:
// what lies within a blob's outline is, seen from above, on that object.
// A blob takes the pieces inside its holes and those of at least min_area
// lying within its convex hull (their labels become its own, their boxes
// empty). A mug lying on its side stands off the table as an open ring
// around its glossy highlight, which stands off by itself: without this,
// two objects. A blob reaching `cut_off` (CV_8U: the image's border, what
// the other view does not see) may be cut off: it is no object (its box
// empty), takes nothing in, its holes stay open, and it is not taken in.
// Returns the number of labels.
int GroupNested(const cv::Mat& foreground,
                const cv::Mat& cut_off,
                double min_area,
                cv::Mat* labels,
                std::vector<cv::Rect>* boxes) {
  // The pieces of foreground holding a pixel of cut_off.
  const cv::Mat cut = Touching(foreground, cut_off & foreground);
  cv::Mat stats, centroids;
  const int n = cv::connectedComponentsWithStats(
      FillHoles(foreground & ~cut) | cut, *labels, stats, centroids, 8, CV_32S);
  boxes->assign(static_cast<std::size_t>(n), cv::Rect());
  std::vector<int> large;
  for (int b = 1; b < n; ++b) {
    (*boxes)[static_cast<std::size_t>(b)] =
        cv::Rect(stats.at<int>(b, cv::CC_STAT_LEFT),
                 stats.at<int>(b, cv::CC_STAT_TOP),
                 stats.at<int>(b, cv::CC_STAT_WIDTH),
                 stats.at<int>(b, cv::CC_STAT_HEIGHT));
    const cv::Rect& box = (*boxes)[static_cast<std::size_t>(b)];
    if (cv::countNonZero(((*labels)(box) == b) & cut(box)) > 0) {
      (*boxes)[static_cast<std::size_t>(b)] = cv::Rect();  // cut off
    } else if (stats.at<int>(b, cv::CC_STAT_AREA) >= min_area) {
      large.push_back(b);
    }
  }
  // Largest first: a piece goes to the largest blob whose hull holds it.
  std::sort(large.begin(), large.end(), [&](int p, int q) {
    const int ap = stats.at<int>(p, cv::CC_STAT_AREA),
              aq = stats.at<int>(q, cv::CC_STAT_AREA);
    return ap > aq || (ap == aq && p < q);
  });
  for (std::size_t i = 0; i < large.size(); ++i) {
    const int b = large[i];
    cv::Rect& box = (*boxes)[static_cast<std::size_t>(b)];
    if (box.empty()) continue;  // itself taken
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours((*labels)(box) == b,
                     contours,
                     cv::RETR_EXTERNAL,
                     cv::CHAIN_APPROX_SIMPLE,
                     box.tl());
    std::vector<cv::Point> points;
    for (const auto& c : contours)
      points.insert(points.end(), c.begin(), c.end());
    std::vector<cv::Point> hull;
    cv::convexHull(points, hull);
    cv::Mat inside = cv::Mat::zeros(foreground.size(), CV_8U);
    cv::fillConvexPoly(inside, hull, cv::Scalar(255));
    for (std::size_t j = i + 1; j < large.size(); ++j) {
      const int c = large[j];
      cv::Rect& piece = (*boxes)[static_cast<std::size_t>(c)];
      if (piece.empty() || (piece & box).empty()) continue;
      const cv::Mat own = (*labels)(piece) == c;
      const int pixels = cv::countNonZero(own);
      if (cv::countNonZero(own & inside(piece)) < kNestedShare * pixels) {
        continue;
      }
      (*labels)(piece).setTo(b, own);
      box |= piece;
      piece = cv::Rect();
    }
  }
  return n;
}

// The top of a blob seen under overhead light: its brighter part, when
// an Otsu split of its lightness gives two parts that differ clearly
// (by top_contrast levels or by a quarter), cut along the Canny edges
// inside the blob. Leaves *top as is otherwise (a top seen alone).
void SplitBrighterPart(const cv::Mat& blob,
                       const cv::Mat& lab,
                       const cv::Mat& edges,
                       const DetectOptions& o,
                       cv::Mat* top) {
  std::vector<float> lightness;
  for (int y = 0; y < blob.rows; ++y) {
    for (int x = 0; x < blob.cols; ++x) {
      if (blob.at<uchar>(y, x)) lightness.push_back(lab.at<cv::Vec3f>(y, x)[0]);
    }
  }
  const double t = OtsuThreshold(lightness);
  double hi = 0, lo = 0;
  int n_hi = 0, n_lo = 0;
  for (float v : lightness) {
    if (v >= t) {
      hi += v;
      ++n_hi;
    } else {
      lo += v;
      ++n_lo;
    }
  }
  if (n_hi == 0 || n_lo == 0) return;
  hi /= n_hi;
  lo /= n_lo;
  // Clearly apart: by top_contrast levels, or by a quarter and half of
  // them (a dark top's sides are darker still, by few levels; a black
  // top's anti-aliased rim alone is a quarter brighter, but by less).
  if (hi - lo < o.top_contrast &&
      !(hi >= 1.25 * lo && hi - lo >= 0.5 * o.top_contrast)) {
    return;
  }
  for (int y = 0; y < blob.rows; ++y) {
    for (int x = 0; x < blob.cols; ++x) {
      if (lab.at<cv::Vec3f>(y, x)[0] < t) top->at<uchar>(y, x) = 0;
    }
  }
  const cv::Mat k3 = cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3});
  const cv::Mat k5 = cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5});
  cv::Mat cut, inner;
  cv::dilate(edges, cut, k3);
  cv::erode(blob, inner, k5);
  top->setTo(0, cut & inner);  // cut along inner edges only
  cv::morphologyEx(*top, *top, cv::MORPH_OPEN, k3);
}

// What stands off the table (`off`, from the plane's parallax) with the
// colour model's outlines where the two agree: each blob of `off` takes
// the colour foreground near it when that covers at least 60 % of the blob
// and no more than 120 % of its area (a coloured object: the colour
// outline is the sharper; the parallax one is widened by its closing and
// by the other view's occlusions beside it, which take a cylinder's blob
// past 80 %: on the 10 rendered flat-colour stages, class accuracy 0.815
// at 80 %, 1.000 at 60 %), else keeps its own (a white object on a white
// table, whose colour says nothing, or one with its shadow, whose colour
// says too much).
cv::Mat FuseForegrounds(const cv::Mat& off, const cv::Mat& colour) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(
      off, labels, stats, centroids, 8, CV_32S);
  cv::Mat out = cv::Mat::zeros(off.size(), CV_8U);
  const cv::Mat k = cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5});
  for (int b = 1; b < n; ++b) {
    const cv::Rect roi = cv::Rect(stats.at<int>(b, cv::CC_STAT_LEFT) - 3,
                                  stats.at<int>(b, cv::CC_STAT_TOP) - 3,
                                  stats.at<int>(b, cv::CC_STAT_WIDTH) + 6,
                                  stats.at<int>(b, cv::CC_STAT_HEIGHT) + 6) &
                         cv::Rect(0, 0, off.cols, off.rows);
    const cv::Mat blob = labels(roi) == b;
    cv::Mat near;
    cv::dilate(blob, near, k);
    const cv::Mat c = colour(roi) & near;
    const double area = stats.at<int>(b, cv::CC_STAT_AREA);
    const double covered = cv::countNonZero(c & blob);
    const double colour_area = cv::countNonZero(c);
    const bool agree = covered >= 0.6 * area && colour_area <= 1.2 * area;
    out(roi) |= agree ? c : blob;
  }
  return out;
}

}  // namespace

std::vector<Detection> DetectObjects(const cv::Mat& image,
                                     const DetectOptions& o,
                                     const DetectCues& cues,
                                     DebugImages* debug) {
  const cv::Mat& height_mm = cues.height_mm;
  CheckOptionsOrThrow(o);
  if (image.empty() || image.depth() != CV_8U ||
      (image.channels() != 1 && image.channels() != 3)) {
    throw InvalidInput("the image must be 8-bit gray or colour");
  }
  STEREOCELL_CHECK(height_mm.empty() || (height_mm.type() == CV_32F &&
                                         height_mm.size() == image.size()));
  for (const cv::Mat* m : {&cues.foreground, &cues.seen, &cues.evidence}) {
    STEREOCELL_CHECK(m->empty() ||
                     (m->type() == CV_8U && m->size() == image.size()));
  }
  cv::Mat bgr;
  if (image.channels() == 1) {
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  } else {
    bgr = image;
  }
  const double scale = std::min(
      1.0, static_cast<double>(o.work_max_side) / std::max(bgr.cols, bgr.rows));
  cv::Mat work;
  if (scale < 1) {
    cv::resize(bgr, work, cv::Size(), scale, scale, cv::INTER_AREA);
  } else {
    work = bgr;
  }
  // 1. Meanshift.
  cv::Mat filtered;
  cv::pyrMeanShiftFiltering(
      work, filtered, o.meanshift_spatial, o.meanshift_colour, 1);
  cv::Mat lab;
  filtered.convertTo(lab, CV_32F, 1 / 255.0);
  cv::cvtColor(lab, lab, cv::COLOR_BGR2Lab);
  cv::Mat gray;
  cv::cvtColor(filtered, gray, cv::COLOR_BGR2GRAY);
  cv::Mat edges;
  cv::Canny(gray, edges, o.canny_low, o.canny_high);
  // 2. Foreground.
  auto to_work = [&](const cv::Mat& full) {
    cv::Mat m;
    if (scale < 1) {
      cv::resize(full, m, work.size(), 0, 0, cv::INTER_NEAREST);
    } else {
      m = full.clone();
    }
    return m;
  };
  cv::Mat foreground(work.size(), CV_8U);
  const cv::Vec3f table = DominantColour(lab);
  {
    for (int y = 0; y < lab.rows; ++y) {
      const auto* l = lab.ptr<cv::Vec3f>(y);
      auto* f = foreground.ptr<uchar>(y);
      for (int x = 0; x < lab.cols; ++x) {
        f[x] = ColourDistance(l[x], table) > o.table_colour_distance ? 255 : 0;
      }
    }
  }
  if (!cues.foreground.empty()) {
    foreground = FuseForegrounds(to_work(cues.foreground), foreground);
  }
  const cv::Mat evidence =
      cues.evidence.empty() ? cv::Mat() : to_work(cues.evidence);
  // Outside what was seen, and a pixel into it: a blob there is cut off.
  cv::Mat unseen;
  if (!cues.seen.empty()) {
    cv::dilate(~to_work(cues.seen), unseen, cv::Mat::ones(3, 3, CV_8U));
  }
  cv::Mat height;  // at the working scale
  if (!height_mm.empty()) {
    if (scale < 1) {
      cv::resize(height_mm, height, work.size(), 0, 0, cv::INTER_NEAREST);
    } else {
      height = height_mm;
    }
    foreground |= height > o.min_height_mm;  // NaN compares false
  }
  const cv::Mat k3 = cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3});
  const cv::Mat k5 = cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5});
  cv::morphologyEx(foreground, foreground, cv::MORPH_OPEN, k3);
  cv::morphologyEx(foreground, foreground, cv::MORPH_CLOSE, k5);
  const double min_area = o.min_area_share * work.total();
  // Where a blob may be cut off, not a whole top: the image's border, and
  // what was not seen.
  cv::Mat cut_off =
      unseen.empty() ? cv::Mat::zeros(work.size(), CV_8U) : unseen.clone();
  cut_off.row(0).setTo(255);
  cut_off.row(cut_off.rows - 1).setTo(255);
  cut_off.col(0).setTo(255);
  cut_off.col(cut_off.cols - 1).setTo(255);
  cv::Mat labels;
  std::vector<cv::Rect> boxes;
  const int n = GroupNested(foreground, cut_off, min_area, &labels, &boxes);
  // HoughCircles on the filtered image: the paper's circle detector,
  // here the confirmation of round tops.
  std::vector<cv::Vec3f> circles;
  cv::HoughCircles(gray,
                   circles,
                   cv::HOUGH_GRADIENT,
                   1.5,
                   std::max(8.0, std::sqrt(min_area)),
                   static_cast<double>(o.canny_high),
                   30.0,
                   static_cast<int>(std::sqrt(min_area / CV_PI)),
                   std::max(work.cols, work.rows) / 4);
  std::vector<Detection> out;
  cv::Mat tops_debug = filtered.clone();
  for (int b = 1; b < n; ++b) {
    const cv::Rect roi = boxes[static_cast<std::size_t>(b)];
    if (roi.empty()) continue;  // cut off, or taken by the blob around it
    // The blob: its foreground and that of the pieces it took.
    const cv::Mat blob = (labels(roi) == b) & foreground(roi);
    const int area = cv::countNonZero(blob);
    if (area < min_area) continue;
    // 3. The top: the brighter part, when it stands out. (Cutting it by
    // height instead, where the matcher covered the blob, gave worse
    // shapes: the matcher fattens edges. Measured on the 10 textured
    // stages: class accuracy 0.69 against 0.94.)
    cv::Mat top = blob.clone();
    SplitBrighterPart(blob, lab(roi), edges(roi), o, &top);
    std::vector<cv::Point> outline;
    cv::Mat filled = LargestFilled(top, &outline);
    // A split that leaves less than a quarter of the blob took the top
    // apart (a patterned or dark top, edges everywhere): the whole blob.
    // So did one of the table's colour whose pixels mostly do not stand
    // off the table themselves (cues.evidence): the table seen within a
    // loop of cable, not a top. (A flat-colour top stands off along its
    // outline only: its colour tells it from the table.)
    auto table_within = [&] {
      if (evidence.empty()) return false;
      const int pixels = cv::countNonZero(filled);
      if (cv::countNonZero(evidence(roi) & filled) >= kTopEvidence * pixels) {
        return false;
      }
      const cv::Scalar m = cv::mean(lab(roi), filled);
      const cv::Vec3f colour(static_cast<float>(m[0]),
                             static_cast<float>(m[1]),
                             static_cast<float>(m[2]));
      return ColourDistance(colour, table) < o.table_colour_distance;
    };
    // The blob's main piece, against which a top counts as cut: the
    // pieces it took in through its hull lie beside it (the outline is
    // the main piece's), those in its holes within it.
    std::vector<cv::Point> main_outline;
    const cv::Mat main = LargestFilled(blob, &main_outline);
    const int main_area = cv::countNonZero(blob & main);
    bool top_cut = true;
    if (cv::countNonZero(filled) < main_area / 4 || table_within()) {
      filled = main;
      outline = main_outline;
      top_cut = false;
    }
    // A top cut out of its blob: clearly less than the whole of it.
    top_cut = top_cut && cv::countNonZero(filled) < 0.9 * main_area;
    if (outline.size() < 5 || cv::contourArea(outline) < min_area) continue;
    // Close again what the edge cut opened, then the final outline.
    cv::dilate(filled, filled, k3);
    cv::Mat padded;
    cv::copyMakeBorder(filled, padded, 2, 2, 2, 2, cv::BORDER_CONSTANT, 0);
    std::vector<cv::Point> work_outline;
    LargestFilled(padded, &work_outline);
    Detection d;
    d.top_cut = top_cut;
    // Back to full resolution, pixel centres aligned.
    auto to_full = [&](const std::vector<cv::Point>& contour,
                       cv::Point shift,
                       std::vector<cv::Point>* out) {
      out->reserve(contour.size());
      for (const cv::Point& p : contour) {
        const double x = (p.x + shift.x + 0.5) / scale - 0.5;
        const double y = (p.y + shift.y + 0.5) / scale - 0.5;
        out->emplace_back(cvRound(x), cvRound(y));
      }
    };
    to_full(work_outline, roi.tl() - cv::Point(2, 2), &d.outline);
    std::vector<cv::Point> blob_outline;
    LargestFilled(blob, &blob_outline);
    to_full(blob_outline, roi.tl(), &d.blob_outline);
    if (!cues.evidence.empty()) {
      const cv::Rect full = cv::boundingRect(d.blob_outline) &
                            cv::Rect(0, 0, image.cols, image.rows);
      d.evidence = cues.evidence(full).clone();
    }
    d.shape = ClassifyOutline(d.outline, o.shape);
    const cv::Scalar mean = cv::mean(work(roi), filled);
    d.colour = cv::Vec3b(cv::saturate_cast<uchar>(mean[0]),
                         cv::saturate_cast<uchar>(mean[1]),
                         cv::saturate_cast<uchar>(mean[2]));
    if (d.shape.shape == ShapeClass::kCircle ||
        d.shape.shape == ShapeClass::kEllipse) {
      for (const cv::Vec3f& c : circles) {
        const cv::Point2d centre((c[0] + 0.5) / scale - 0.5,
                                 (c[1] + 0.5) / scale - 0.5);
        const double r = c[2] / scale;
        if (cv::norm(centre - d.shape.centre) < 0.15 * r &&
            std::abs(r - d.shape.size.width / 2) < 0.2 * r) {
          d.hough_confirmed = true;
          d.shape.confidence = std::max(d.shape.confidence, 0.9);
        }
      }
    }
    if (debug != nullptr) {
      std::vector<std::vector<cv::Point>> c = {work_outline};
      for (auto& p : c[0]) p += cv::Point(roi.x - 2, roi.y - 2);
      cv::drawContours(tops_debug, c, 0, cv::Scalar(0, 0, 255), 2);
    }
    out.push_back(std::move(d));
  }
  // Left to right, top to bottom: a stable order.
  std::sort(out.begin(), out.end(), [](const Detection& a, const Detection& b) {
    return std::make_pair(a.shape.centre.y, a.shape.centre.x) <
           std::make_pair(b.shape.centre.y, b.shape.centre.x);
  });
  if (debug != nullptr) {
    (*debug)["meanshift"] = filtered;
    (*debug)["edges"] = edges;
    (*debug)["foreground"] = foreground;
    (*debug)["tops"] = tops_debug;
    cv::Mat hough = filtered.clone();
    for (const cv::Vec3f& c : circles) {
      cv::circle(hough,
                 cv::Point(cvRound(c[0]), cvRound(c[1])),
                 cvRound(c[2]),
                 cv::Scalar(0, 255, 255),
                 2);
    }
    std::vector<cv::Vec4i> lines;
    cv::HoughLinesP(
        edges, lines, 1, CV_PI / 180, 40, std::sqrt(min_area) / 2, 3);
    for (const cv::Vec4i& l : lines) {
      cv::line(hough, {l[0], l[1]}, {l[2], l[3]}, cv::Scalar(255, 0, 255), 1);
    }
    (*debug)["hough"] = hough;
  }
  return out;
}

cv::Mat WarpToRight(const cv::Mat& values, const cv::Mat& disparity) {
  STEREOCELL_CHECK(values.type() == CV_32F && disparity.type() == CV_32F &&
                   values.size() == disparity.size());
  cv::Mat out(values.size(), CV_32F, cv::Scalar(NAN));
  for (int y = 0; y < values.rows; ++y) {
    const float* v = values.ptr<float>(y);
    const float* d = disparity.ptr<float>(y);
    float* o = out.ptr<float>(y);
    for (int x = 0; x < values.cols; ++x) {
      if (!std::isfinite(v[x]) || !std::isfinite(d[x])) continue;
      // Both pixels the shifted one overlaps.
      const float xr = static_cast<float>(x) - d[x];
      for (const int t : {static_cast<int>(std::floor(xr)),
                          static_cast<int>(std::ceil(xr))}) {
        if (t < 0 || t >= values.cols) continue;
        if (!(o[t] >= v[x])) o[t] = v[x];  // NaN or lower: replace
      }
    }
  }
  return out;
}

cv::Mat DrawDetections(const cv::Mat& image,
                       const std::vector<Detection>& detections,
                       const std::vector<std::string>& labels) {
  cv::Mat out;
  if (image.channels() == 1) {
    cv::cvtColor(image, out, cv::COLOR_GRAY2BGR);
  } else {
    out = image.clone();
  }
  const int thick = std::max(1, out.cols / 500);
  for (std::size_t i = 0; i < detections.size(); ++i) {
    const Detection& d = detections[i];
    std::vector<std::vector<cv::Point>> c = {d.outline};
    cv::drawContours(out, c, 0, cv::Scalar(0, 0, 255), thick);
    cv::circle(
        out, d.shape.centre, 3 * thick, cv::Scalar(0, 255, 255), cv::FILLED);
    const std::string text =
        i < labels.size() ? labels[i] : ShapeClassName(d.shape.shape);
    cv::putText(out,
                text,
                d.shape.centre + cv::Point2d(6 * thick, -6 * thick),
                cv::FONT_HERSHEY_SIMPLEX,
                0.45 * thick,
                cv::Scalar(0, 0, 0),
                3 * thick);
    cv::putText(out,
                text,
                d.shape.centre + cv::Point2d(6 * thick, -6 * thick),
                cv::FONT_HERSHEY_SIMPLEX,
                0.45 * thick,
                cv::Scalar(255, 255, 255),
                thick);
  }
  return out;
}

}  // namespace stereocell::objects

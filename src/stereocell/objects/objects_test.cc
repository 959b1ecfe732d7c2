#include "stereocell/objects/assignment.h"
#include "stereocell/objects/detection.h"
#include "stereocell/objects/matching.h"
#include "stereocell/objects/shape.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace stereocell::objects {
namespace {

// The assignment's total cost equals the brute-force minimum over every
// permutation, on random square and rectangular matrices with forbidden
// pairs.
TEST(Assignment, MatchesBruteForceMinimum) {
  cv::RNG rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    const int rows = 1 + trial % 5, cols = 1 + (trial / 5) % 6;
    std::vector<std::vector<double>> cost(rows, std::vector<double>(cols));
    for (auto& row : cost) {
      for (double& c : row) {
        c = rng.uniform(0.0, 1.0) < 0.2 ? 1e6 : rng.uniform(0.0, 10.0);
      }
    }
    const std::vector<int> got = SolveAssignment(cost, 1e6);
    auto total = [&](const std::vector<int>& a, int* pairs) {
      double t = 0;
      *pairs = 0;
      for (int i = 0; i < rows; ++i) {
        if (a[i] >= 0) {
          t += cost[i][a[i]];
          ++*pairs;
        }
      }
      return t;
    };
    // Brute force: the most pairs first, then the least cost.
    std::vector<int> perm(std::max(rows, cols));
    std::iota(perm.begin(), perm.end(), 0);
    int best_pairs = -1;
    double best = 0;
    do {
      std::vector<int> a(rows, -1);
      for (int i = 0; i < rows; ++i) {
        if (perm[i] < cols && cost[i][perm[i]] < 1e6) a[i] = perm[i];
      }
      int pairs = 0;
      const double t = total(a, &pairs);
      if (pairs > best_pairs || (pairs == best_pairs && t < best - 1e-12)) {
        best_pairs = pairs;
        best = t;
      }
    } while (std::next_permutation(perm.begin(), perm.end()));
    int pairs = 0;
    const double t = total(got, &pairs);
    ASSERT_EQ(pairs, best_pairs) << "trial " << trial;
    ASSERT_NEAR(t, best, 1e-9) << "trial " << trial;
    std::vector<int> used;
    for (int j : got) {
      if (j >= 0) used.push_back(j);
    }
    std::sort(used.begin(), used.end());
    ASSERT_TRUE(std::adjacent_find(used.begin(), used.end()) == used.end());
  }
}

// Outlines drawn at odd sizes and angles: the class, and the centroid
// within half a pixel of the drawn centre.
TEST(Shape, ClassifiesDrawnOutlines) {
  struct Case {
    ShapeClass expected;
    std::vector<cv::Point2d> polygon;  // empty: an ellipse
    cv::RotatedRect ellipse;
  };
  auto regular = [](cv::Point2d c, double r, int n, double a0) {
    std::vector<cv::Point2d> p;
    for (int k = 0; k < n; ++k) {
      const double a = a0 + 2 * CV_PI * k / n;
      p.emplace_back(c.x + r * std::cos(a), c.y + r * std::sin(a));
    }
    return p;
  };
  auto rect = [](cv::Point2d c, double w, double h, double a) {
    const cv::RotatedRect r(cv::Point2f(c), cv::Size2f(w, h), a);
    cv::Point2f v[4];
    r.points(v);
    return std::vector<cv::Point2d>(v, v + 4);
  };
  const std::vector<Case> cases = {
      {ShapeClass::kCircle, {}, {{201.3f, 151.7f}, {83, 83}, 0}},
      {ShapeClass::kEllipse, {}, {{180.5f, 140.2f}, {120, 70}, 23}},
      {ShapeClass::kSquare, rect({150.4, 160.6}, 91, 91, 17), {}},
      {ShapeClass::kRectangle, rect({170.2, 150.9}, 131, 77, 61), {}},
      {ShapeClass::kTriangle, regular({160.7, 150.3}, 60, 3, 0.4), {}},
      {ShapeClass::kOther, regular({160.2, 150.8}, 60, 6, 0.1), {}},
  };
  for (const Case& c : cases) {
    cv::Mat image = cv::Mat::zeros(320, 400, CV_8U);
    cv::Point2d centre;
    constexpr int kShift = 4;  // sub-pixel drawing
    if (c.polygon.empty()) {
      cv::ellipse(image, c.ellipse, cv::Scalar(255), cv::FILLED, cv::LINE_8);
      centre = c.ellipse.center;
    } else {
      std::vector<cv::Point> p;
      for (const auto& v : c.polygon) {
        p.emplace_back(cvRound(v.x * (1 << kShift)),
                       cvRound(v.y * (1 << kShift)));
        centre += v;
      }
      centre *= 1.0 / c.polygon.size();
      cv::fillPoly(image,
                   std::vector<std::vector<cv::Point>>{p},
                   cv::Scalar(255),
                   cv::LINE_8,
                   kShift);
    }
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(image, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    ASSERT_EQ(contours.size(), 1u);
    const Shape s = ClassifyOutline(contours[0], {});
    EXPECT_EQ(ShapeClassName(s.shape), ShapeClassName(c.expected));
    EXPECT_LT(cv::norm(s.centre - centre), 0.5) << ShapeClassName(c.expected);
  }
}

// Two views of flat coloured tops on a grey table, the right one shifted
// by a known disparity: every top found in both, matched to its partner,
// with the shift as its disparity (the matcher's rows, range and class
// rules, and the detector's background model, on exact pictures).
TEST(Detection, FindsAndMatchesShiftedTops) {
  auto scene = [](int shift) {
    cv::Mat im(480, 640, CV_8UC3, cv::Scalar(140, 145, 150));
    cv::circle(im, {150 - shift, 120}, 40, cv::Scalar(200, 60, 30), cv::FILLED);
    cv::rectangle(im,
                  cv::Rect(380 - shift, 90, 120, 70),
                  cv::Scalar(40, 200, 60),
                  cv::FILLED);
    const std::vector<cv::Point> triangle = {
        {300 - shift, 300}, {380 - shift, 300}, {340 - shift, 231}};
    cv::fillPoly(im,
                 std::vector<std::vector<cv::Point>>{triangle},
                 cv::Scalar(50, 40, 210));
    return im;
  };
  const auto left = DetectObjects(scene(0), {});
  const auto right = DetectObjects(scene(37), {});
  ASSERT_EQ(left.size(), 3u);
  ASSERT_EQ(right.size(), 3u);
  MatchOptions o;
  o.min_disparity_px = 10;
  o.max_disparity_px = 60;
  const MatchResult m = MatchObjects(left, right, o);
  ASSERT_EQ(m.matches.size(), 3u);
  EXPECT_TRUE(m.unmatched_left.empty());
  for (const ObjectMatch& match : m.matches) {
    EXPECT_EQ(left[match.left].shape.shape, right[match.right].shape.shape);
    EXPECT_NEAR(match.disparity_px, 37, 0.3);
  }
  // Outside the range: nothing matches, and all are reported.
  o.min_disparity_px = 40;
  const MatchResult none = MatchObjects(left, right, o);
  EXPECT_TRUE(none.matches.empty());
  EXPECT_EQ(none.unmatched_left.size(), 3u);
  EXPECT_EQ(none.unmatched_right.size(), 3u);
}

// Seen from above, what lies within an object's outline is on it: a
// piece of foreground inside an open ring's convex hull (a lying mug's
// highlight inside the ring of its rim and sides) joins the ring; the
// same piece outside it stays an object of its own, as does a disc
// beside the ring. The ring's top is then not cut (it is the whole of its
// main piece).
TEST(Detection, APieceWithinAnOpenRingIsPartOfIt) {
  auto scene = [](cv::Point piece, cv::Point ring = {220, 240}) {
    cv::Mat im(480, 640, CV_8UC3, cv::Scalar(140, 145, 150));
    const cv::Scalar red(40, 50, 200);
    cv::ellipse(im, ring, {110, 110}, 0, 40, 320, red, 28);
    cv::rectangle(
        im, cv::Rect(piece.x - 20, piece.y - 45, 40, 90), red, cv::FILLED);
    cv::circle(im, {520, 120}, 45, cv::Scalar(200, 60, 30), cv::FILLED);
    return im;
  };
  const auto inside = DetectObjects(scene({215, 240}), {});
  ASSERT_EQ(inside.size(), 2u);
  for (const Detection& d : inside) {
    EXPECT_FALSE(d.top_cut);  // the ring's top is the ring: nothing cut
  }
  EXPECT_EQ(DetectObjects(scene({520, 360}), {}).size(), 3u);  // apart
  // A ring cut off by the image's border is no object and takes nothing
  // in: the piece within it stays an object of its own.
  EXPECT_EQ(DetectObjects(scene({100, 240}, {60, 240}), {}).size(), 2u);
}

// A top cut out of its blob must stand off the table: a coil of black
// cable on a white table stands off as a ring (its evidence), the
// foreground filled within it; the brighter part inside is the table seen
// within the loop, of the table's colour and not standing off itself, so
// the object is the whole coil. A flat-colour disc stands off along its
// outline only as well, but its colour is not the table's: its top is the
// disc.
TEST(Detection, TheTableWithinALoopIsNotItsTop) {
  const cv::Scalar table(200, 200, 205);
  cv::Mat im(480, 640, CV_8UC3, table);
  cv::circle(im, {200, 240}, 80, cv::Scalar(25, 25, 25), 24);  // the coil
  cv::circle(im, {470, 240}, 70, cv::Scalar(180, 70, 160), cv::FILLED);
  DetectCues cues;
  cues.foreground = cv::Mat::zeros(im.size(), CV_8U);
  cv::circle(cues.foreground, {200, 240}, 92, cv::Scalar(255), cv::FILLED);
  cv::circle(cues.foreground, {470, 240}, 70, cv::Scalar(255), cv::FILLED);
  cues.evidence = cv::Mat::zeros(im.size(), CV_8U);
  cv::circle(cues.evidence, {200, 240}, 80, cv::Scalar(255), 24);
  cv::circle(cues.evidence, {470, 240}, 66, cv::Scalar(255), 8);
  const auto found = DetectObjects(im, {}, cues);
  ASSERT_EQ(found.size(), 2u);
  const Detection& coil = found[0].shape.centre.x < 300 ? found[0] : found[1];
  const Detection& disc = found[0].shape.centre.x < 300 ? found[1] : found[0];
  // The coil's outline is the coil's (radius 92), not the loop's inside
  // (radius 68).
  EXPECT_NEAR(std::sqrt(cv::contourArea(coil.outline) / CV_PI), 92, 6);
  EXPECT_FALSE(coil.top_cut);
  EXPECT_NEAR(std::sqrt(cv::contourArea(disc.outline) / CV_PI), 70, 5);
  EXPECT_EQ(disc.shape.shape, ShapeClass::kCircle);
}

}  // namespace
}  // namespace stereocell::objects

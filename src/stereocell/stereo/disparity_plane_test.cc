#include "stereocell/stereo/disparity_plane.h"

#include "stereocell/core/error.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>

namespace stereocell::stereo {
namespace {

// A faint continuous pattern, as a plain table shows: a smooth field of
// a few grey levels (bilinear over a coarse random grid) over a shading
// ramp, so that any sub-pixel position can be sampled.
class Pattern {
 public:
  Pattern(int w, int h, double cell, double amplitude, unsigned seed)
      : cell_(cell) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> n(0, static_cast<float>(amplitude));
    grid_.create(
        static_cast<int>(h / cell) + 3, static_cast<int>(w / cell) + 3, CV_32F);
    for (int y = 0; y < grid_.rows; ++y) {
      for (int x = 0; x < grid_.cols; ++x) grid_.at<float>(y, x) = n(rng);
    }
  }
  double At(double x, double y) const {
    const double gx = std::clamp(x / cell_ + 1, 0.0, grid_.cols - 1.001);
    const double gy = std::clamp(y / cell_ + 1, 0.0, grid_.rows - 1.001);
    const int x0 = static_cast<int>(gx), y0 = static_cast<int>(gy);
    const double tx = gx - x0, ty = gy - y0;
    const double v = (1 - ty) * ((1 - tx) * grid_.at<float>(y0, x0) +
                                 tx * grid_.at<float>(y0, x0 + 1)) +
                     ty * ((1 - tx) * grid_.at<float>(y0 + 1, x0) +
                           tx * grid_.at<float>(y0 + 1, x0 + 1));
    return 180 + 0.02 * x + v;  // a shading ramp under the pattern
  }

 private:
  double cell_;
  cv::Mat grid_;
};

struct Box {
  cv::Rect left_rect;  // where it shows in the left image
  double disparity;
  double brightness;
};

// A rectified pair of a plane with the pattern, boxes standing off it (a
// constant disparity each, a brighter pattern of their own), a gain
// between the cameras and sensor noise.
std::pair<cv::Mat, cv::Mat> RenderPair(cv::Size size,
                                       const DisparityPlane& plane,
                                       const std::vector<Box>& boxes,
                                       double amplitude,
                                       double noise,
                                       unsigned seed) {
  const Pattern table(size.width, size.height, 6, amplitude, seed);
  const Pattern top(size.width, size.height, 3, 4 * amplitude, seed + 7);
  const DisparityPlane right_plane = plane.InRightImage();
  cv::Mat l(size, CV_8U), r(size, CV_8U);
  std::mt19937 rng(seed + 1);
  std::normal_distribution<double> n(0, noise);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      double vl = table.At(x, y), vr = table.At(x + right_plane.At(x, y), y);
      for (const Box& b : boxes) {
        if (b.left_rect.contains({x, y})) vl = b.brightness + top.At(x, y);
        const cv::Rect in_right =
            b.left_rect - cv::Point(cvRound(b.disparity), 0);
        if (in_right.contains({x, y})) {
          vr = b.brightness + top.At(x + b.disparity, y);
        }
      }
      l.at<uchar>(y, x) = cv::saturate_cast<uchar>(vl + n(rng));
      r.at<uchar>(y, x) = cv::saturate_cast<uchar>(0.9 * vr + 8 + n(rng));
    }
  }
  return {l, r};
}

double CentreError(const DisparityPlaneFit& fit,
                   const DisparityPlane& truth,
                   cv::Size size) {
  // The largest difference over the image's corners and centre.
  double worst = 0;
  for (const cv::Point2d p :
       {cv::Point2d(0, 0),
        cv::Point2d(size.width - 1, 0),
        cv::Point2d(0, size.height - 1),
        cv::Point2d(size.width - 1, size.height - 1),
        cv::Point2d(size.width / 2.0, size.height / 2.0)}) {
    worst =
        std::max(worst, std::abs(fit.plane.At(p.x, p.y) - truth.At(p.x, p.y)));
  }
  return worst;
}

TEST(DisparityPlane, InRightImageMapsEveryPointOfThePlane) {
  const DisparityPlane p{0.03, 0.05, 120};
  const DisparityPlane q = p.InRightImage();
  for (const double x : {0.0, 300.0, 911.5}) {
    for (const double y : {0.0, 480.0}) {
      const double d = p.At(x, y);
      EXPECT_NEAR(q.At(x - d, y), d, 1e-9);
    }
  }
}

TEST(DisparityPlane, TiltedFaintPlaneOnAnOddSizeWithObjects) {
  // 641 x 479, tilted both ways (about 15 degrees at B = Z / 5), a
  // pattern of 2 grey levels under noise of 1, a gain of 0.9 between the
  // cameras, and two boxes (a fifth of the image) standing off the plane.
  const cv::Size size(641, 479);
  const DisparityPlane truth{0.012, 0.051, 71.3};
  const std::vector<Box> boxes = {{{150, 100, 140, 110}, 118.0, 120},
                                  {{400, 260, 120, 130}, 101.5, 60}};
  const auto [l, r] = RenderPair(size, truth, boxes, 2.0, 1.0, 3);
  DisparityPlaneOptions o;
  o.min_disparity = 20;
  o.max_disparity = 200;
  const DisparityPlaneFit fit = FitDisparityPlane(l, r, o);
  EXPECT_LT(CentreError(fit, truth, size), 0.1)
      << fit.plane.a << " " << fit.plane.b << " " << fit.plane.c;
  EXPECT_GT(fit.support, 0.5);
  // The uncertainty is reported and not absurd (its calibration is
  // checked below): the true error within three of its sigmas.
  EXPECT_GT(fit.centre_sd_px, 0);
  EXPECT_LT(fit.centre_sd_px, 0.15);
  EXPECT_LT(std::abs(fit.centre_disparity_px - truth.At(320, 239)),
            3 * fit.centre_sd_px);
}

TEST(DisparityPlane, RefinedFromANearbyPlaneItIsTheFitsPlane) {
  // The live cell refines the last frame's plane instead of fitting
  // afresh: from a start 0.8 px off at the corners (a table a few mm
  // away), the refinement lands where the full fit does, on a pair of an
  // odd size with boxes on the plane; with the uncertainty, as the fit
  // reports it; a start beyond the basin is not this test's business.
  const cv::Size size(641, 479);
  const DisparityPlane truth{0.012, 0.051, 71.3};
  const std::vector<Box> boxes = {{{150, 100, 140, 110}, 118.0, 120},
                                  {{400, 260, 120, 130}, 101.5, 60}};
  const auto [l, r] = RenderPair(size, truth, boxes, 2.0, 1.0, 5);
  DisparityPlaneOptions o;
  o.min_disparity = 20;
  o.max_disparity = 200;
  const DisparityPlaneFit fit = FitDisparityPlane(l, r, o);
  const DisparityPlane start{truth.a + 0.0008, truth.b - 0.001, truth.c + 0.5};
  const DisparityPlaneFit refined = RefineDisparityPlane(l, r, start, o);
  // Both stop at a step under 0.01 px: they agree to a few hundredths.
  EXPECT_LT(CentreError(refined, fit.plane, size), 0.06);
  EXPECT_LT(CentreError(refined, truth, size), 0.1);
  EXPECT_NEAR(refined.centre_sd_px, fit.centre_sd_px, 0.2 * fit.centre_sd_px);
  EXPECT_EQ(refined.coarse_matches, 0);
  // Without the uncertainty: the same plane, no sigma.
  const DisparityPlaneFit bare = RefineDisparityPlane(l, r, start, o, false);
  EXPECT_LT(CentreError(bare, refined.plane, size), 1e-9);
  EXPECT_EQ(bare.centre_sd_px, 0);
  // A coarser finest level (the live cell's check, half size): within a
  // quarter of a pixel still (measured 0.17).
  DisparityPlaneOptions coarse = o;
  coarse.finest_level = 2;
  EXPECT_LT(CentreError(
                RefineDisparityPlane(l, r, start, coarse, false), truth, size),
            0.25);
  // A mismatched pair: InvalidInput.
  EXPECT_THROW(RefineDisparityPlane(l, r(cv::Rect(0, 0, 640, 479)), start, o),
               InvalidInput);
}

TEST(DisparityPlane, TheReportedUncertaintyCoversTheTrueError) {
  // Eight faint tilted tables (a pattern at the noise level, each its own
  // pattern, noise, sub-pixel offset and a low box a pixel above the
  // table): the true error at the centre within two reported sigmas on
  // most of them, as for a normal error (95 %), and the sigma no larger
  // than the errors warrant.
  // (Coarse level at half resolution: at full resolution so faint a
  // pattern gives too few confident matches to find the plane at all.)
  const cv::Size size(561, 421);
  int within = 0, fits = 0;
  double sd_sum = 0, err2_sum = 0;
  for (unsigned seed = 1; seed <= 8; ++seed) {
    const DisparityPlane truth{
        0.01 + 0.002 * seed, 0.04 - 0.001 * seed, 60.0 + 0.37 * seed};
    const std::vector<Box> boxes = {
        {{70 + 7 * static_cast<int>(seed), 60, 90, 75},
         truth.At(115, 97) + 1.0,
         150}};
    const auto [l, r] = RenderPair(size, truth, boxes, 1.5, 1.0, 100 + seed);
    DisparityPlaneOptions o;
    o.min_disparity = 20;
    o.max_disparity = 150;
    o.ransac_iterations = 500;
    o.seed = seed;
    DisparityPlaneFit fit;
    try {
      fit = FitDisparityPlane(l, r, o);
    } catch (const NotConverged&) {
      continue;
    }
    ++fits;
    const double cx = (size.width - 1) / 2.0, cy = (size.height - 1) / 2.0;
    const double err = fit.centre_disparity_px - truth.At(cx, cy);
    within += std::abs(err) <= 2 * fit.centre_sd_px;
    sd_sum += fit.centre_sd_px;
    err2_sum += err * err;
  }
  ASSERT_GE(fits, 7);
  EXPECT_GE(within, fits - 1) << within << " of " << fits;
  // Not covered by inflating it: the mean sigma at most three times the
  // rms error (or the floor where the fits are exact).
  EXPECT_LT(sd_sum / fits, std::max(3 * std::sqrt(err2_sum / fits), 0.05));
}

TEST(DisparityPlane, TheTableWinsOverALargeFlatTop) {
  // A box covering a third of the image, with far more texture than the
  // table: its top has the most confident matches, but the table explains
  // more of the image.
  const cv::Size size(480, 360);
  const DisparityPlane truth{0.0, 0.04, 60};
  const std::vector<Box> boxes = {{{140, 90, 200, 180}, 95.0, 100}};
  const auto [l, r] = RenderPair(size, truth, boxes, 1.5, 0.8, 5);
  DisparityPlaneOptions o;
  o.min_disparity = 10;
  o.max_disparity = 160;
  const DisparityPlaneFit fit = FitDisparityPlane(l, r, o);
  EXPECT_LT(CentreError(fit, truth, size), 0.2);
}

TEST(DisparityPlane, NoStructureIsNotConvergedAndBadPairsAreRejected) {
  const cv::Mat flat(240, 320, CV_8U, cv::Scalar(128));
  DisparityPlaneOptions o;
  o.min_disparity = 5;
  o.max_disparity = 100;
  EXPECT_THROW(FitDisparityPlane(flat, flat, o), NotConverged);
  EXPECT_THROW(FitDisparityPlane(flat, cv::Mat(241, 320, CV_8U), o),
               InvalidInput);
  o.window = 4;
  EXPECT_THROW(FitDisparityPlane(flat, flat, o), InvalidConfiguration);
}

TEST(DisparityPlane, WarpByPlaneAlignsTheRightImageWithTheLeft) {
  const cv::Size size(320, 240);
  const DisparityPlane truth{0.01, 0.03, 40};
  const auto [l, r] = RenderPair(size, truth, {}, 6.0, 0.0, 9);
  const cv::Mat warped = WarpByPlane(r, truth);
  // Where the right image sees it, the warp is the left image up to the
  // gain and the pattern's interpolation.
  cv::Mat lf, wf;
  l.convertTo(lf, CV_32F);
  warped.convertTo(wf, CV_32F, 1 / 0.9, -8 / 0.9);
  const cv::Rect inside(60, 0, 260, 240);
  EXPECT_LT(cv::norm(lf(inside), wf(inside), cv::NORM_INF), 2.5);
}

}  // namespace
}  // namespace stereocell::stereo

// The disparity of one plane over a whole rectified pair, fitted to the
// images rather than to matched points: for rectified cameras a plane's
// disparity is affine in the pixel, d(x, y) = a x + b y + c, so the right
// image sampled at x - d(x, y) equals the left one on every pixel of the
// plane. A plain work table gives a local matcher almost nothing (a few
// per cent of it is measured), but its faint shading, stains, shadows and
// the lines where objects touch it, taken over the whole image, fix these
// three numbers well.
//
// 1. Coarse: both images at a width of about coarse_width px, band-passed
//    (a difference of Gaussians: structure, not brightness, so exposure,
//    gain and vignetting do not count), zero-mean normalised correlation
//    over window x window blocks at every disparity of the range; the
//    confident matches (a clear, unique peak) vote by RANSAC for planes.
// 2. The few best distinct planes are each refined by direct alignment
//    (Gauss-Newton on the band-passed intensity difference under Tukey's
//    loss, so objects and highlights, which do not lie on the plane, drop
//    out). The table is one with (almost) nothing behind it (not the flat
//    top of a large object), those ordered by the smallest median
//    difference.
// 3. Up to three distinct ones of them are refined again at finer levels
//    (coarse to fine), and compared where the left image has structure
//    (the top 5 % of its gradient: on a plain table every other pixel is
//    noise for any plane).
// 3b. Nothing is seen through a table: at the next finer level, the
//    confident matches of a sweep about the chosen plane; of the planes
//    near it, the one with significantly fewer of them behind it replaces
//    it (a plane through the tops of low objects leaves their contact
//    lines behind it).
// 4. The plane is refined to the finest level and then over all levels at
//    once; its covariance is cluster-robust (the cost's curvature and the
//    scores of 128 px tiles, each one measurement: neighbouring pixels'
//    residuals are not independent), its spread the difference between
//    fits to the left and right halves.
//
// Knows nothing about cameras: the caller turns the plane into millimetres
// with the rig (cloud::PlaneOfDisparity).
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace stereocell::stereo {

// d(x, y) = a x + b y + c over left rectified pixels (d = x_left - x_right).
struct DisparityPlane {
  double a = 0, b = 0, c = 0;
  double At(double x, double y) const { return a * x + b * y + c; }
  // The same plane as a function of right-image pixels: d = a' x_r + b' y +
  // c' with x_left = x_r + d.
  DisparityPlane InRightImage() const;
};

struct DisparityPlaneOptions {
  double min_disparity = 0;    // px, full resolution: where to search
  double max_disparity = 256;  // px
  int coarse_width = 320;      // px: the coarse level's width (about)
  int window = 9;              // px at the coarse level, odd
  double min_zncc = 0.6;       // a confident match correlates this well
  double min_margin = 0.1;     // over the best match elsewhere (> 1 px off)
  // Largest disparity slope (px per px) in x and y: 0.25 is a plane tilted
  // by about 60 degrees at a baseline a fifth of its distance.
  double max_slope = 0.25;
  int ransac_iterations = 2000;
  // At the coarse level: about the precision of a coarse match (ZNCC with
  // a parabola through its peak). Looser, a plane tilted about the objects
  // gathers the matches fattened around their outlines on a table that
  // has none of its own (a rendered plain table at 15 degrees: 12 degrees
  // off at 1.0, exact at 0.35; the 18 real tables: the same planes).
  double ransac_inlier_px = 0.35;
  int candidates = 6;  // distinct planes refined and compared
  // A table has at most this share of the confident matches behind it
  // (mismatches); a plane through the objects' tops has the table's.
  double max_behind = 0.05;
  int finest_level = 1;  // 1: refine at full resolution
  unsigned seed = 1;
  bool Check(std::string* error) const;
};

struct DisparityPlaneFit {
  DisparityPlane plane;
  // Of (a, b, c), px^2: cluster-robust over tiles of the image.
  cv::Matx33d covariance = cv::Matx33d::zeros();
  // The plane's disparity at the image centre, its standard uncertainty
  // (the covariance's, half the halves' spread and a floor of 0.04 px for
  // the pull of pixels near the plane, in quadrature: calibrated on
  // rendered tables, 96 % of the true errors within two of it), and the
  // difference between fits to the left and right halves of the image.
  double centre_disparity_px = 0;
  double centre_sd_px = 0;
  double halves_spread_px = 0;
  // Share of the image (where both views see it) within the noise of the
  // plane: weight above one half under the robust loss at residual_sigma.
  double support = 0;
  double residual_sigma = 0;  // robust sigma of the band-passed difference
  int coarse_matches = 0;     // confident coarse matches
  int coarse_inliers = 0;     // of them, on the chosen plane
};

// `left`, `right`: a rectified 8-bit pair (grey or colour), same size.
// Throws InvalidInput for a mismatched pair and NotConverged when the
// coarse level has no 30 confident matches on one plane (nothing to match).
DisparityPlaneFit FitDisparityPlane(const cv::Mat& left,
                                    const cv::Mat& right,
                                    const DisparityPlaneOptions& options);

// The plane of a pair near `start` (the last frame's, in a sequence from a
// fixed rig, where the table stays put): step 4 of FitDisparityPlane alone,
// every level at once from `start`, with the same uncertainty figures; no
// coarse matches (coarse_matches and coarse_inliers 0). A start farther
// than a coarse pixel or two from the pair's plane may end in another
// plane: the caller compares the result with `start`. Without
// `uncertainty` the plane alone (covariance, centre_sd_px and
// halves_spread_px 0; a third of the time). Throws InvalidInput for a
// mismatched pair and NotConverged when no pixel aligns.
DisparityPlaneFit RefineDisparityPlane(const cv::Mat& left,
                                       const cv::Mat& right,
                                       const DisparityPlane& start,
                                       const DisparityPlaneOptions& options,
                                       bool uncertainty = true);

// `right` (any type remap takes) sampled at (x - d(x, y), y): aligned with
// the left image wherever the plane is; `border` where that falls outside.
cv::Mat WarpByPlane(const cv::Mat& right,
                    const DisparityPlane& plane,
                    const cv::Scalar& border = cv::Scalar::all(0));

}  // namespace stereocell::stereo

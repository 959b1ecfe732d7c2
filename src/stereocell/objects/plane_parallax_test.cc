#include "stereocell/objects/plane_parallax.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace stereocell::objects {
namespace {

// A white disc standing on a white table, 7 grey levels lighter than it,
// its shadow cast on the table beside it (a dark crescent), noise of one
// grey level in each view; the table's disparity 40 px, the disc's 46.
// Rendered per view from the surfaces, so the right image is the true
// one, occlusions included.
struct WhiteOnWhite {
  cv::Mat left, right;
  cv::Mat disc, shadow;  // masks over the left image
};

// `top`: the disc's grey level (207: white on the white table).
WhiteOnWhite Render(double top = 207) {
  const cv::Size size(640, 480);
  const cv::Point2d centre(330, 250), shadow_centre(285, 220);
  const double radius = 60, table_d = 40, disc_d = 46;
  WhiteOnWhite s;
  auto in_disc = [&](double x, double y) {
    return std::hypot(x - centre.x, y - centre.y) < radius;
  };
  auto in_shadow = [&](double x, double y) {
    return std::hypot(x - shadow_centre.x, y - shadow_centre.y) < radius &&
           !in_disc(x, y);
  };
  // The table's colour at left pixel (x, y), under the disc too (the
  // right camera sees some of that); the shadow reaches under the disc.
  auto table_colour = [&](double x, double y) {
    if (std::hypot(x - shadow_centre.x, y - shadow_centre.y) < radius) {
      return 110.0;
    }
    return 198.0 + 4.0 * x / size.width;  // a lamp's gentle falloff
  };
  // The left view's pixel (x, y); the right view sees it at x - d.
  auto colour = [&](double x, double y) {
    return in_disc(x, y) ? top : table_colour(x, y);
  };
  cv::RNG rng(7);
  s.left.create(size, CV_8UC3);
  s.right.create(size, CV_8UC3);
  s.disc = cv::Mat::zeros(size, CV_8U);
  s.shadow = cv::Mat::zeros(size, CV_8U);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const double l = colour(x, y) + rng.gaussian(1.0);
      s.left.at<cv::Vec3b>(y, x) = cv::Vec3b::all(cv::saturate_cast<uchar>(l));
      if (in_disc(x, y)) s.disc.at<uchar>(y, x) = 255;
      if (in_shadow(x, y)) s.shadow.at<uchar>(y, x) = 255;
      // Right pixel x: the disc when it covers it, else the table there.
      const double v =
          in_disc(x + disc_d, y) ? top : table_colour(x + table_d, y);
      s.right.at<cv::Vec3b>(y, x) =
          cv::Vec3b::all(cv::saturate_cast<uchar>(v + rng.gaussian(1.0)));
    }
  }
  return s;
}

double Share(const cv::Mat& found, const cv::Mat& of) {
  return cv::countNonZero(found & of) / double(cv::countNonZero(of));
}

// The disc of `s` found (90 % of it) and its shadow left out, with the
// options `o`; without the step that `off` turns off, at most 60 % of
// the disc.
void ExpectTheDiscNotItsShadow(const WhiteOnWhite& s,
                               const ParallaxOptions& o,
                               const ParallaxOptions& off) {
  const stereo::DisparityPlane table{0, 0, 40};
  const ParallaxForeground f =
      PlaneParallaxForeground(s.left, s.right, table, 1.0, o);
  // Beside the disc (within the closing, 12 px here) the shadow is what
  // the right view does not see: the foreground may take it.
  cv::Mat beside, near;
  cv::dilate(s.disc, beside, cv::Mat::ones(25, 25, CV_8U));
  cv::dilate(s.disc | s.shadow, near, cv::Mat::ones(25, 25, CV_8U));
  EXPECT_GT(Share(f.left, s.disc), 0.9);
  EXPECT_LT(Share(f.left, s.shadow & ~beside), 0.05);
  EXPECT_LT(Share(f.left, ~near), 0.001);
  const ParallaxForeground without =
      PlaneParallaxForeground(s.left, s.right, table, 1.0, off);
  EXPECT_LT(Share(without.left, s.disc), 0.6);
}

// The disc's parallax shows only where its outline has contrast against
// the shadow and across the parallax (not along its horizontal tangents);
// the image's own edges close it, and the shadow, darker than the table,
// stays table. Without the edges (edge_sigmas too high for any) the disc
// is the crescent along its shadow.
TEST(PlaneParallax, WhiteTopOnWhiteTableClosedByItsEdgesShadowLeftOut) {
  ParallaxOptions off;
  off.edge_sigmas = 1e4;
  ExpectTheDiscNotItsShadow(Render(), ParallaxOptions(), off);
}

// A black disc (a mouse, a laptop's screen) shows parallax along its
// outline only, and is not lighter than the table: it is taken because it
// is darker than any shadow (below shadow_floor of the table's light,
// here 30 against 198; its shadow is 110, 0.56 of it, and stays table).
// Without that step (shadow_floor 0) only its outline is found.
TEST(PlaneParallax, BlackTopDarkerThanAnyShadowShadowLeftOut) {
  ParallaxOptions off;
  off.shadow_floor = 0;
  ExpectTheDiscNotItsShadow(Render(30), ParallaxOptions(), off);
}

TEST(PlaneParallax, OptionsCheckNamesTheField) {
  ParallaxOptions o;
  o.edge_sigmas = 0;
  std::string error;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("edge_sigmas"), std::string::npos) << error;
  o = ParallaxOptions();
  o.shadow_floor = 1;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("shadow_floor"), std::string::npos) << error;
}

}  // namespace
}  // namespace stereocell::objects

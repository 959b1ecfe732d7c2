// What stands off the table, whatever its colour, from the table plane's
// own parallax: the other image warped by the plane's disparity matches
// this one on every table pixel (its shading, stains and the shadows cast
// on it included) and differs where something stands above it, on the
// object's edges, texture and shading, even white on white.
//
// For each view:
// 1. The other view warped onto it by the plane; a local gain between the
//    two (a wide blur's ratio) taken out; the per-pixel colour difference.
// 2. Off the plane: a difference above threshold_sigmas robust sigmas of
//    the image's own differences (the table's noise), closed over gaps of
//    closing_mm on the table.
// 3. Where the other view is occluded by an object (beside it, on the side
//    away from the other camera), the warp shows the object over a table
//    pixel: those pixels look like the table (its colour, smoothly
//    interpolated from around, within table_sigmas, and no texture beyond
//    texture_factor times the table's) and are given back to it.
// 4. Grown into what differs from the table in chroma (by table_sigmas)
//    where it touches the above: a horizontal edge shows no parallax, so a
//    coloured top's outline can stay open there; shadows differ in
//    lightness, not chroma.
// 4b. Closed by the image's own edges (Canny at edge_sigmas times the
//    table's median gradient) that touch the above, where what they
//    enclose is lighter than the table around it by table_sigmas: a white
//    top on a white table, whose outline shows parallax only against its
//    shadow. A shadow enclosed by its outline is darker.
// 4c. Grown into what is darker than any shadow (below shadow_floor of the
//    table's local lightness) where it touches the above: a black top
//    (a mouse, a laptop's screen) shows parallax only along its outline,
//    and differs from the table in lightness alone.
// 5. Holes filled (a mug's inside), then what looks like the table and
//    reaches the table through such pixels peeled off again (what 4b
//    closed excepted).
#pragma once

#include "stereocell/stereo/disparity_plane.h"

#include <opencv2/core.hpp>

#include <string>

namespace stereocell::objects {

struct ParallaxOptions {
  int work_max_side = 700;      // px: the working scale's long side (about)
  double threshold_sigmas = 4;  // off the plane above this
  double closing_mm = 12;       // gaps closed, on the table
  double table_sigmas = 4;      // colour within this of the table's
  double texture_factor = 3;    // edges up to this times the table's
  double gain_window_mm = 15;   // the local gain's blur, on the table
  double edge_sigmas = 3;       // Canny's low threshold, x the table's
                                // median gradient (the high one twice it)
  // A shadow keeps at least this share of the table's light around it
  // (the room's light reaches it): what is darker and touches what stands
  // off the table is an object's (step 4c).
  double shadow_floor = 0.4;
  bool Check(std::string* error) const;
};

struct ParallaxForeground {
  cv::Mat left, right;  // CV_8U, full resolution: 255 off the table
  // The same before holes are filled: where the pixel itself differs from
  // the table (by parallax, by chroma where touching such, or enclosed by
  // edges and lighter, 4b), so not a mug's inside or the table within a
  // loop of cable.
  cv::Mat left_evidence, right_evidence;
  // Where the other camera sees the pixel's table point (CV_8U, 255): the
  // foreground is only decided there.
  cv::Mat left_seen, right_seen;
  cv::Mat left_difference, right_difference;  // CV_8U pictures (debug)
  double left_sigma = 0, right_sigma = 0;     // grey levels
};

// `left`, `right`: the rectified 8-bit pair; `plane`: the table's
// disparity over left pixels; `px_per_mm`: image pixels per millimetre on
// the table (f / distance), for the windows given in mm.
ParallaxForeground PlaneParallaxForeground(const cv::Mat& left,
                                           const cv::Mat& right,
                                           const stereo::DisparityPlane& plane,
                                           double px_per_mm,
                                           const ParallaxOptions& options);

}  // namespace stereocell::objects

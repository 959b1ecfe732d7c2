// Objects on the stage in one rectified image, seen from above: the tops
// of objects, found by the method of the top-down stereo paper (meanshift
// filtering, which removes noise and texture without blurring contours;
// Canny edges; contours; Hough transforms), made robust with a colour
// model of the table and, where a dense height map exists, the regions
// that stand above the table plane.
//
// 1. pyrMeanShiftFiltering at a working scale (long side <= 800 px).
// 2. Foreground: what stands off the table by the plane's parallax, when
//    given; else pixels whose filtered colour is far from the table's (the
//    dominant colour; lightness counts half, so table texture and shading
//    stay table); or, given heights, higher than min_height_mm.
// 3. Each foreground blob is one object: its top plus the sides the camera
//    sees, and what lies within its outline seen from above (the pieces in
//    its holes, and those mostly inside its convex hull). The top is the
//    brighter part under overhead light: an Otsu split of the blob's
//    lightness when the two parts differ clearly, cut along Canny edges.
//    Largest piece, holes filled. Not a top: a part of the table's colour
//    that does not stand off the table itself (the table within a loop of
//    cable); the whole blob is then the object.
// 4. The top's outline (at full resolution) is classified (shape.h);
//    HoughCircles confirms round tops.
#pragma once

#include "stereocell/objects/shape.h"

#include <opencv2/core.hpp>

#include <map>
#include <string>
#include <vector>

namespace stereocell::objects {

struct DetectOptions {
  int work_max_side = 800;            // px, the working scale's long side
  double meanshift_spatial = 10;      // px at the working scale
  double meanshift_colour = 24;       // colour window
  double table_colour_distance = 20;  // Lab distance, lightness weighted 0.5
  double min_area_share = 0.0008;     // smallest top, share of the image
  double top_contrast = 12;           // lightness levels between top and sides
  double min_height_mm = 8;           // height cue threshold
  int canny_low = 30, canny_high = 90;
  ShapeOptions shape;
  bool Check(std::string* error) const;
};

struct Detection {
  Shape shape;                     // full-resolution pixels
  std::vector<cv::Point> outline;  // of the top, full resolution
  // Of the whole blob the top was cut from (the top and the sides seen),
  // full resolution.
  std::vector<cv::Point> blob_outline;
  // The blob's pixels that stand off the table themselves (DetectCues::
  // evidence), full resolution, as a mask over the bounding box of
  // blob_outline; empty when not known.
  cv::Mat evidence;
  cv::Vec3b colour;              // mean BGR of the top
  bool hough_confirmed = false;  // a Hough circle matches a round top
  // The top was cut out of its blob (the brighter part): a top of its own,
  // not the whole of what was seen.
  bool top_cut = false;
};

// Intermediate pictures by name ("meanshift", "edges", "foreground",
// "tops", "hough"), for --debug-images.
using DebugImages = std::map<std::string, cv::Mat>;

// What else tells object from table, each of the image's size and each
// optional (empty).
struct DetectCues {
  cv::Mat height_mm;  // CV_32F: height above the table, NaN unknown
  // CV_8U, 255 = stands off the table (plane_parallax.h): replaces the
  // colour model of step 2 when given.
  cv::Mat foreground;
  // CV_8U, 255 where the cues could be decided: a blob touching the rest
  // is cut off, as one touching the image border.
  cv::Mat seen;
  // CV_8U, 255 where the pixel itself stands off the table (the
  // foreground before its holes were filled): the pixels whose height
  // counts. Passed on to each Detection.
  cv::Mat evidence;
};

// `image`: 8-bit BGR or gray.
std::vector<Detection> DetectObjects(const cv::Mat& image,
                                     const DetectOptions& options,
                                     const DetectCues& cues = {},
                                     DebugImages* debug = nullptr);

// A map of the left rectified image (CV_32F, NaN unknown) seen from the
// right camera: each left pixel moves to x - disparity; where two land on
// one pixel the higher value (the nearer surface, for heights) wins.
cv::Mat WarpToRight(const cv::Mat& left_values, const cv::Mat& disparity);

// Draws detections (outline, class, index) over a copy of `image`.
cv::Mat DrawDetections(const cv::Mat& image,
                       const std::vector<Detection>& detections,
                       const std::vector<std::string>& labels);

}  // namespace stereocell::objects

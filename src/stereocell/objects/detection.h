// Objects on the stage in one rectified image, seen from above: the tops
// of objects, found by the method of the top-down stereo paper (meanshift
// filtering, which removes noise and texture without blurring contours;
// Canny edges; contours; Hough transforms), made robust with a colour
// model of the table and, where a dense height map exists, the regions
// that stand above the table plane.
//
// 1. pyrMeanShiftFiltering at a working scale (long side <= 800 px).
// 2. Foreground: pixels whose filtered colour is far from the table's
//    (the dominant colour; lightness counts half, so table texture and
//    shading stay table) or, given heights, higher than min_height_mm.
// 3. Each foreground blob is one object: its top plus the sides the camera
//    sees. The top is the brighter part under overhead light: an Otsu
//    split of the blob's lightness when the two parts differ clearly,
//    cut along Canny edges. Largest piece, holes filled.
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
  cv::Vec3b colour;                // mean BGR of the top
  bool hough_confirmed = false;    // a Hough circle matches a round top
};

// Intermediate pictures by name ("meanshift", "edges", "foreground",
// "tops", "hough"), for --debug-images.
using DebugImages = std::map<std::string, cv::Mat>;

// `image`: 8-bit BGR or gray. `height_mm` (may be empty): CV_32F of the
// image's size, height above the table, NaN unknown.
std::vector<Detection> DetectObjects(const cv::Mat& image,
                                     const DetectOptions& options,
                                     const cv::Mat& height_mm = cv::Mat(),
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

// The whole objects step of a rectified pair, as `stereocell objects` and
// the demo run it: the disparity range of the stage, the dense disparity
// and the table plane fitted to it (kept only when it is the table: a
// tenth of the image and little behind it), the heights above it as a
// cue, the tops in both images, their left/right assignment, and the
// objects in 3D.
#pragma once

#include "stereocell/objects/detection.h"
#include "stereocell/objects/matching.h"
#include "stereocell/objects/stage_objects.h"
#include "stereocell/stereo/matcher.h"

#include <optional>
#include <utility>

namespace stereocell::objects {

struct StagePipelineOptions {
  double stage_distance_mm = 0;  // 0: measure the table plane
  // The table plane measured before (left rectified frame), e.g. from a
  // board lying on it or `clean --json`: used instead of a fitted one.
  std::optional<cloud::Plane> table_plane;
  double max_height_mm = 300;   // tallest object, for the range
  bool dense = true;            // false: shape cue only (needs a distance)
  stereo::MatcherSpec matcher;  // its range is replaced unless fixed_range
  bool fixed_range = false;
  DetectOptions detect;
  // The dense disparity, already computed over StageDisparityRange with
  // StageMatcherSpec (CV_32F, NaN where unmeasured); empty: matched here.
  cv::Mat disparity;
  bool debug = false;  // keep the intermediate pictures
  bool quiet = true;   // no progress on stderr
  bool Check(std::string* error) const;
};

struct StagePipelineResult {
  std::vector<Detection> left, right;
  MatchResult matches;
  StageModel stage;
  StageObjects objects;
  cv::Mat disparity;  // dense, left rectified, NaN unmeasured (may be empty)
  double min_disparity_px = 0, max_disparity_px = 0;
  DebugImages debug_left, debug_right;
};

// The disparities a stage can produce for `rig` (rectified): from a
// little beyond the table to max_height_mm above it, or 250 mm to 3 m
// without a distance. Throws InvalidConfiguration (naming `name`) when
// they miss the image.
std::pair<double, double> StageDisparityRange(const StereoRig& rig,
                                              const StagePipelineOptions& o,
                                              int image_width,
                                              const std::string& name);
// The matcher over that range (unless o.fixed_range).
stereo::MatcherSpec StageMatcherSpec(const StagePipelineOptions& o,
                                     std::pair<double, double> range);

// `left`, `right`: the rectified pair; `rig` rectified. Throws
// InvalidConfiguration when the stage's disparities miss the image, and
// InvalidInput (naming `name`) when the table cannot be measured and no
// distance was given.
StagePipelineResult FindStageObjects(const cv::Mat& left,
                                     const cv::Mat& right,
                                     const StereoRig& rig,
                                     const StagePipelineOptions& options,
                                     const std::string& name);

// The overlays of both images: every top outlined, a matched one labelled
// "index class height mm", an unmatched one "class ?".
std::pair<cv::Mat, cv::Mat> DrawStageOverlays(const cv::Mat& left_image,
                                              const cv::Mat& right_image,
                                              const StagePipelineResult& r);

}  // namespace stereocell::objects

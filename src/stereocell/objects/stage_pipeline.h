// The whole objects step of a rectified pair, as `stereocell objects` and
// the demo run it: the disparity range of the stage, the dense disparity
// and the table plane fitted to it (kept only when it is the table: a
// tenth of the image and little behind it), the heights above it as a
// cue, the tops in both images, their left/right assignment, and the
// objects in 3D.
#pragma once

#include "stereocell/objects/detection.h"
#include "stereocell/objects/matching.h"
#include "stereocell/objects/plane_parallax.h"
#include "stereocell/objects/stage_objects.h"
#include "stereocell/objects/table_plane.h"
#include "stereocell/objects/table_tracker.h"
#include "stereocell/stereo/matcher.h"

#include <memory>
#include <optional>
#include <string>
#include <utility>

namespace stereocell::objects {

// The last matcher made, kept between calls (the live cell): its buffers
// (the SGM's sum and cost volumes, hundreds of MB at 1280x960) are reused
// instead of allocated and faulted in again every frame. Not thread-safe.
class MatcherCache {
 public:
  stereo::Matcher& Get(const stereo::MatcherSpec& spec);

 private:
  std::string key_;
  std::unique_ptr<stereo::Matcher> matcher_;
};

struct StagePipelineOptions {
  double stage_distance_mm = 0;  // 0: measure the table plane
  // The table plane measured before (left rectified frame), e.g. from a
  // board lying on it or `clean --json`: used instead of a fitted one.
  std::optional<cloud::Plane> table_plane;
  // The same with how it was measured (a registered table, or the chain's
  // own fit): wins over table_plane.
  std::optional<TablePlane> table;
  TablePlaneOptions table_fit;  // the plane of the pair, when not given
  // A sequence of pairs (not owned; may be null): the plane of the pair
  // refined from the last frame's, fitted afresh when it moved.
  TableTracker* table_tracker = nullptr;
  // A sequence of pairs (not owned; may be null): the matcher kept.
  MatcherCache* matcher_cache = nullptr;
  // The table is known to be plain (the live cell, after a frame that
  // found it so): while its plane is kept (table_tracker "kept") or given
  // by the pair, no test of its texture, and the dense disparity matched
  // only over the rows of the left tops (DisparityOverTops).
  bool plain_table = false;
  ParallaxOptions parallax;  // the foreground, once the plane is known
  // The tallest object: sets the disparity range above the table (a tool
  // case on its end is about 400 mm).
  double max_height_mm = 450;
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
  std::optional<TablePlane> table;  // how the table was measured, if it was
  std::string table_note;           // why a fit failed, when one did
  std::vector<Detection> left, right;
  MatchResult matches;
  StageModel stage;
  StageObjects objects;
  cv::Mat disparity;  // dense, left rectified, NaN unmeasured (may be empty)
  double min_disparity_px = 0, max_disparity_px = 0;
  DebugImages debug_left, debug_right;
  // Where the time went, ms, in order: "table", "match", "cloud_plane",
  // "foreground", "detect", "locate".
  std::vector<std::pair<std::string, double>> timings_ms;
};

// The table plane for FindStageObjects: the one given (o.table, then
// o.table_plane), else the plane of the pair (method "pair"); nullopt,
// with the reason in *note, when the pair shows none.
std::optional<TablePlane> MeasureTable(const cv::Mat& left,
                                       const cv::Mat& right,
                                       const StereoRig& rig,
                                       const StagePipelineOptions& o,
                                       const std::string& name,
                                       std::string* note);

// The disparities a stage can produce for `rig` (rectified): from a
// little beyond the table to max_height_mm above it, over the whole image
// when the table plane is known, else from the stage distance, or 250 mm
// to 3 m without either. Throws InvalidConfiguration (naming `name`) when
// they miss the image.
std::pair<double, double> StageDisparityRange(
    const StereoRig& rig,
    const StagePipelineOptions& o,
    int image_width,
    const std::string& name,
    const TablePlane* table = nullptr);
// The dense disparity of a rectified pair for `spec` (CV_32F, NaN where
// not measured). A range wider than 256 disparities (a tall stage near the
// cameras: a 1280 px pair 840 mm over the table with objects up to 450 mm
// spans 430) is matched at half size and scaled back: the matcher's time
// grows with pixels times disparities, and the heights it gives there (a
// blob's highest pixels) need no sub-pixel of the full size.
// `cache` (may be null) keeps the matcher for the next call.
cv::Mat ComputeStageDisparity(const cv::Mat& left,
                              const cv::Mat& right,
                              const stereo::MatcherSpec& spec,
                              MatcherCache* cache = nullptr);

// The dense disparity of the rows the tops span (their blobs' bounding
// boxes and kTopsMarginRows above and below), NaN elsewhere: on a plain
// table nothing else of it is used.
cv::Mat DisparityOverTops(const cv::Mat& left,
                          const cv::Mat& right,
                          const std::vector<Detection>& tops,
                          const stereo::MatcherSpec& spec,
                          MatcherCache* cache = nullptr);

// The matcher over that range (unless o.fixed_range).
stereo::MatcherSpec StageMatcherSpec(const StagePipelineOptions& o,
                                     std::pair<double, double> range);

// `left`, `right`: the rectified pair; `rig` rectified. Throws
// InvalidConfiguration when the stage's disparities miss the image, and
// InvalidInput (naming `name` and the ways out: --table, --stage-distance-mm)
// when the table cannot be measured and no distance was given. A table
// with nothing on it is no error: 0 objects.
StagePipelineResult FindStageObjects(const cv::Mat& left,
                                     const cv::Mat& right,
                                     const StereoRig& rig,
                                     const StagePipelineOptions& options,
                                     const std::string& name);

// objects.json of a run: StageObjectsJson, plus "status" ("ok", or "empty"
// for a table with nothing on it), "table" (TablePlaneJson, when measured)
// and "disparity_range_px".
nlohmann::json StagePipelineJson(const StagePipelineResult& r,
                                 const StereoRig& rig);

// The overlays of both images: every top outlined, a matched one labelled
// "index class height mm", an unmatched one "class ?".
std::pair<cv::Mat, cv::Mat> DrawStageOverlays(const cv::Mat& left_image,
                                              const cv::Mat& right_image,
                                              const StagePipelineResult& r);

}  // namespace stereocell::objects

// The live cell's work on one frame of a sequence from a fixed rig: the
// pair rectified with maps built once, the objects found on the table
// (the table plane kept from frame to frame while a check finds it in
// place: objects::TableTracker), the scene model and its pick list, and
// what changed since the last frame that had a scene. `stereocell live`
// feeds it frames and writes what it gives; the live benchmark times it.
#pragma once

#include "stereocell/core/stereo_rig.h"
#include "stereocell/objects/stage_pipeline.h"
#include "stereocell/objects/table_tracker.h"
#include "stereocell/rectify/rectification.h"
#include "stereocell/scene/scene_changes.h"
#include "stereocell/scene/stage_model.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <memory>
#include <optional>
#include <string>

namespace stereocell::pipeline {

struct LiveCellOptions {
  bool rectified = false;  // the pairs come rectified
  // The objects' options (stage distance, table, heights, matcher); unless
  // a table or a plane is given, the plane of the pairs is tracked.
  objects::StagePipelineOptions objects;
  objects::TableTrackOptions track;
  scene::ChangeOptions changes;
  // The picks through this transform (in_robot_frame) or in the table's.
  cv::Matx44d robot_from_table = cv::Matx44d::eye();
  bool in_robot_frame = false;
  double clearance_mm = 10;
  bool Check(std::string* error) const;
};

// NOLINTNEXTLINE(bugprone-exception-escape): nlohmann::json members.
struct LiveFrame {
  // The frames.jsonl line but for latency_ms: frame, source, status
  // ("ok", "empty" or "error" with "error"), objects (class, height_mm,
  // centre_mm), changes (once a scene came before), table (how, moved_mm,
  // when tracked), stages_ms.
  nlohmann::json line;
  nlohmann::json scene;  // the frame's objects.json; null when it failed
  nlohmann::json picks;  // pick.json; null when it failed
};

class LiveCell {
 public:
  // `rig`: as read (rectified here when it has no rectification).
  // Throws InvalidConfiguration for bad options.
  LiveCell(const StereoRig& rig, const LiveCellOptions& options);
  // One pair (BGR or grey, as the rig's images; rectified only when
  // options.rectified). A frame that fails (no table, a broken pair) is
  // reported in its line, not thrown; the cell goes on with the next.
  LiveFrame Process(const cv::Mat& left,
                    const cv::Mat& right,
                    int index,
                    const nlohmann::json& source,
                    const std::string& name);

 private:
  StereoRig rig_;
  LiveCellOptions options_;
  std::unique_ptr<rectify::RectifyMaps> maps_;
  objects::TableTracker tracker_;
  objects::MatcherCache matchers_;
  bool track_ = false;
  std::optional<scene::StageScene> last_scene_;
};

}  // namespace stereocell::pipeline

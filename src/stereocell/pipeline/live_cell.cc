#include "stereocell/pipeline/live_cell.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"
#include "stereocell/core/process_memory.h"

#include <chrono>
#ifdef __GLIBC__
#endif

namespace stereocell::pipeline {

namespace {

double MsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now() - t)
      .count();
}

}  // namespace

bool LiveCellOptions::Check(std::string* error) const {
  if (!(clearance_mm >= 0)) {
    return ViolatedConstraint(error,
                              "LiveCellOptions",
                              "clearance_mm",
                              clearance_mm,
                              "clearance_mm >= 0");
  }
  return objects.Check(error) && track.Check(error) && changes.Check(error);
}

LiveCell::LiveCell(const StereoRig& rig, const LiveCellOptions& options)
    : rig_(rig), options_(options), tracker_(options.track) {
  CheckOptionsOrThrow(options_);
  // Every frame allocates the same large buffers (images, disparities,
  // masks, pyramids): kept in the process (glibc's heap, not handed back
  // to the system and faulted in again, zeroed, at the next frame: 10 %
  // of a frame's time was spent in the kernel on the real tables, and the
  // foreground step took 110 ms instead of 55). Process-wide, harmless to
  // the rest: freed memory stays for reuse.
  KeepFreedMemory();
  if (!rig_.has_rectification) rig_ = rectify::WithRectification({}, rig_);
  if (!options_.rectified) {
    maps_ =
        std::make_unique<rectify::RectifyMaps>(rectify::BuildRectifyMaps(rig_));
  }
  objects::StagePipelineOptions& o = options_.objects;
  track_ = !o.table && !o.table_plane && o.dense;
  o.table_tracker = track_ ? &tracker_ : nullptr;
  o.matcher_cache = &matchers_;
  o.quiet = true;
}

LiveFrame LiveCell::Process(const cv::Mat& left_image,
                            const cv::Mat& right_image,
                            int index,
                            const nlohmann::json& source,
                            const std::string& name) {
  LiveFrame out;
  out.line = {{"frame", index}, {"source", source}};
  nlohmann::json stages = nlohmann::json::object();
  try {
    cv::Mat left = left_image, right = right_image;
    if (maps_) {
      const auto t = std::chrono::steady_clock::now();
      const auto rect =
          rectify::RectifyPair(*maps_, left_image, right_image, name, name);
      left = rect.left;
      right = rect.right;
      stages["rectify"] = MsSince(t);
    }
    const auto t = std::chrono::steady_clock::now();
    const objects::StagePipelineResult run =
        objects::FindStageObjects(left, right, rig_, options_.objects, name);
    stages["objects"] = MsSince(t);
    for (const auto& [step, ms] : run.timings_ms) stages[step] = ms;
    // A table the pair's plane measured and the matcher did not (plain):
    // so it stays in this cell, until a frame's table is another.
    if (run.table) {
      options_.objects.plain_table = run.table->method == "pair";
    }
    if (track_) {
      out.line["table"] = {{"how", tracker_.how()},
                           {"moved_mm", tracker_.moved_mm()}};
    }
    const auto ts = std::chrono::steady_clock::now();
    out.scene = objects::StagePipelineJson(run, rig_);
    out.scene["frame"] = index;
    out.scene["source"] = source;
    const scene::StageScene model =
        scene::SceneFromObjectsJson(out.scene, name);
    out.picks = scene::PickFile(model,
                                options_.robot_from_table,
                                options_.in_robot_frame,
                                options_.clearance_mm);
    if (last_scene_) {
      out.line["changes"] = scene::SceneChangesJson(
          scene::CompareScenes(*last_scene_, model, options_.changes));
    }
    last_scene_ = model;
    stages["scene"] = MsSince(ts);
    out.line["status"] = out.scene["status"];
    nlohmann::json found = nlohmann::json::array();
    for (const auto& o : out.scene["objects"]) {
      found.push_back({{"class", o["class"]},
                       {"height_mm", o["height_mm"]},
                       {"centre_mm", o["centre_mm"]}});
    }
    out.line["objects"] = found;
  } catch (const std::exception& e) {
    // One bad frame (a table that cannot be measured, a pair of another
    // size than the rig's, OpenCV failing on it) does not end a live run:
    // its line says why.
    out.line["status"] = "error";
    out.line["error"] = e.what();
    out.scene = nullptr;
    out.picks = nullptr;
  }
  out.line["stages_ms"] = stages;
  return out;
}

}  // namespace stereocell::pipeline

// What changed on the table between two frames of the live cell: each
// object of the new frame paired with one of the last frame's (the same
// class within max_pair_mm, or any class in place: within moved_mm and
// height_mm; the nearest top centres first), then
// "moved" (paired, its centre more than moved_mm away or its height more
// than height_mm off), "added" (not paired) and "removed" (a last frame's
// object not paired). Where both objects have their top's centre in the
// camera frame (objects.json's top_centre_camera_mm) the distance is taken
// there: the table frame follows the table plane, and a plane fitted
// afresh moves every centre in it a little (a degree of tilt: 10 mm at
// 600 mm); else in the table frame. from_mm and to_mm are table frame.
#pragma once

#include "stereocell/scene/stage_model.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace stereocell::scene {

struct ChangeOptions {
  // Farther than this an object is another one (removed there, added
  // here): about a footprint of the smallest objects a robot picks.
  double max_pair_mm = 150;
  // Moved: beyond the frame-to-frame noise of a top's centre (about 2 mm
  // on the real tables) and within a gripper's tolerance.
  double moved_mm = 10;
  double height_mm = 10;  // its height changed (turned over, stacked)
  bool Check(std::string* error) const;
};

struct ObjectChange {
  std::string kind;   // "added", "removed", "moved"
  int object = -1;    // index in the new frame (-1: removed)
  int previous = -1;  // index in the last frame (-1: added)
  std::string cls;
  cv::Point2d from_mm, to_mm;  // top centres, table frame
  double height_mm = 0;        // now (removed: then)
};

struct SceneChanges {
  std::vector<ObjectChange> changes;  // moved, added, removed, in order
  int unchanged = 0;
  // For each object of the new frame, the last frame's it is (-1: added).
  std::vector<int> previous_of;
};

SceneChanges CompareScenes(const StageScene& previous,
                           const StageScene& current,
                           const ChangeOptions& options = {});

// [{"kind", "object", "previous", "class", "from_mm", "to_mm",
//   "height_mm"}, ...] (from_mm absent when added, to_mm when removed).
nlohmann::json SceneChangesJson(const SceneChanges& changes);

}  // namespace stereocell::scene

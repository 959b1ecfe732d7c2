// Random work stages and chessboard views for a synthetic rig, and the
// ground truth that describes them.
#pragma once

#include "stereocell/calib/board.h"
#include "stereocell/synth/scene.h"
#include "stereocell/synth/synthetic_rig.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <vector>

namespace stereocell::synth {

struct StageOptions {
  int objects = 5;
  TextureKind texture = TextureKind::kHigh;
  bool walls = false;
  // The first white_objects objects take the table's own colour (a white
  // mug on a white table).
  int white_objects = 0;
  // board_cols x board_rows inner corners > 0: a printed board lying flat
  // on the table (board_thickness_mm thick) in the middle of the view, the
  // objects around it.
  int board_cols = 0, board_rows = 0;
  double board_square_mm = 25;
  double board_thickness_mm = 0.5;
  // Another board than a chessboard (its cols, rows and square_mm are
  // those above).
  std::optional<calib::BoardSpec> board_spec;
  bool Check(std::string* error) const;
};

// Objects (boxes, cylinders, prisms) placed without overlap where both
// cameras see the table, with random sizes (footprint 40-110 mm, height
// 15-120 mm), yaws and colours.
Scene RandomStage(const StageOptions& options,
                  const SynthRig& rig,
                  uint32_t seed);

// A sequence of stages on one table, for the live cell: RandomStage's
// objects (options.objects of them), then one change every other frame in
// turn (frames 2, 4, 6): another object put down, one object moved by
// 40-80 mm to where it overlaps nothing, one taken away; the frames
// between show the same stage. Throws NotConverged when the table has no
// room for the object put down or for the move.
struct SequenceChange {
  std::string kind;  // "added", "moved", "removed"
  int id = -1;       // the object's id in the frames' scenes' truth
};
struct SequenceFrame {
  Scene scene;
  std::vector<int> ids;  // of scene.objects: their ids over the sequence
  std::vector<SequenceChange> changes;  // since the frame before
};
std::vector<SequenceFrame> StageSequence(const StageOptions& options,
                                         const SynthRig& rig,
                                         uint32_t seed,
                                         int frames);

struct BoardViewOptions {
  int views = 12;
  int cols = 9, rows = 6;  // inner corners
  double square_mm = 25;
  // Another board than a chessboard (cols, rows, square_mm as its spec).
  std::optional<calib::BoardSpec> board;
  // Every other view with part of the board out of both images (at least
  // half of its points inside): for ChArUco, whose corners are identified.
  bool partly_out_of_view = false;
  bool Check(std::string* error) const;
};

// Board poses (table_from_board) over a plain table, each fully inside both
// images (or partly, above), tilted up to 40 degrees, 300-600 mm from the
// cameras, spread over the image. The returned scenes share the table and
// differ in the board.
std::vector<Scene> RandomBoardScenes(const BoardViewOptions& options,
                                     const SynthRig& rig,
                                     uint32_t seed);

// truth.json of a stage: the rig pose, the table plane in the left camera
// frame, and every object (type, top shape, centre and top centre in the
// table frame, size, height, yaw), millimetres and degrees.
nlohmann::json StageTruthJson(const Scene& scene, const SynthRig& rig);

}  // namespace stereocell::synth

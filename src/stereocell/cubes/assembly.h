// The assembly of a cube model by cube robots, planned on the cube lattice.
//
// The motion model is the sliding-cube model. A moving cube
//   - slides to a face neighbour along two solid cells (cubes, or the
//     table, which is solid under the floor layer): it keeps touching the
//     structure or the table;
//   - or turns a convex corner around a cube (the pivot), passing through
//     the empty cell beside it;
// one cube step per time step. It never enters an occupied cell and climbs
// one level at a time.
//
// Cubes enter at an entry cell on the floor, one every
// `release_interval` steps, and are placed in an order that
//   - is bottom-up: the floor layer first (its cubes are the beacons the
//     next ones climb), and far from the entry first within a layer;
//   - keeps the partial structure standing after every step: each cube is
//     on the table, on a cube, or held by the build rule (a cube may stand
//     `build_rule.max_overhang` cubes out from a grounded one while the
//     structure grows), and through them reaches the table;
//   - never inserts a cube between two occupied opposite neighbours;
//   - never blocks a later cube: the order and paths are those of a
//     disassembly of the finished structure, reversed, so that every cube's
//     path exists in the structure as it stands when the cube sets out.
// Where the finished model has overhangs beyond the build rule (a chair's
// seat between its legs), temporary scaffold columns are built under them
// and taken away, top first, once the structure is complete; the finished
// structure must satisfy `final_rule` (the repair's rule).
#pragma once

#include "stereocell/cubes/cube_model.h"
#include "stereocell/cubes/lattice.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace stereocell::cubes {

struct AssemblyOptions {
  // The entry cell (i, j) on the floor. Default: the middle of the model's
  // -j side, one cell outside it.
  bool entry_given = false;
  cv::Vec2i entry{0, 0};
  int release_interval = 1;  // steps between two cubes entering
  SupportRule build_rule{2};
  SupportRule final_rule{-1};
  bool quiet = true;
  bool Check(std::string* error) const;
};

// One cube's trip: to its target (a placement) or, for a scaffold cube
// leaving, from it back to the entry (a removal).
struct CubeTrip {
  Cell target;
  bool scaffold = false;
  bool removal = false;
  std::vector<Cell> path;  // one cell per time step, path.front() at start
  int start = 0;
  int End() const { return start + static_cast<int>(path.size()) - 1; }
};

struct AssemblyStats {
  int placed = 0;  // model cubes in the finished structure
  int total = 0;   // model cubes
  int scaffold = 0;
  int scaffold_left = 0;  // scaffold cubes that could not be taken away
  long long moves = 0;    // cube steps over all trips
  int makespan_steps = 0;
  int max_moving = 0;  // cubes in motion at once, at most
  double plan_s = 0;
};

struct AssemblyPlan {
  Cell entry;
  std::vector<CubeTrip> trips;  // placements in order, then removals
  std::vector<Cell> scaffold;
  AssemblyStats stats;
};

// Throws InvalidInput when the model is not one face-connected part held
// by options.final_rule (run the repair first), or when the entry lies in
// the model; NotConverged when no cube of what is left can move (not seen
// on any test shape; the message names a cube).
AssemblyPlan PlanAssembly(const CubeModel& model,
                          const AssemblyOptions& options);

// The stats as JSON (placed, total, scaffold, scaffold_left, moves,
// makespan_steps, max_moving, plan_s).
nlohmann::json AssemblyStatsJson(const AssemblyStats& stats);

// plan.json: entry, order ([i, j, k] in placement order), paths (one per
// placement), timeline ([start, end] per placement), scaffold (cells),
// removals ({cell, path, start, end}) and stats.
nlohmann::json AssemblyPlanJson(const CubeModel& model,
                                const AssemblyPlan& plan);
// The inverse (for the checker and the viewer); throws InvalidInput.
AssemblyPlan AssemblyPlanFromJson(const nlohmann::json& j,
                                  const std::string& name);

}  // namespace stereocell::cubes

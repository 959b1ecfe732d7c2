// Repair of a cube model so that cube robots can build it: the cube
// paper's gap filling, removal of isolated specks, bridges that join the
// parts into one face-connected structure, and support columns under cubes
// that would float. Each step is optional and counted.
#pragma once

#include "stereocell/cubes/cube_model.h"
#include "stereocell/cubes/lattice.h"

#include <nlohmann/json.hpp>

#include <string>

namespace stereocell::cubes {

struct RepairOptions {
  // Gap filling (the cube paper, section 4.4): each cube is joined to its
  // `gap_neighbours` nearest cubes by an axis-aligned path of cubes. Only
  // neighbours within `gap_max_cells` (centre distance, in cubes) are
  // joined, so that separate objects are left to the bridges. 0 = off.
  int gap_neighbours = 10;
  double gap_max_cells = 3;
  // Parts of fewer cubes are removed (never the largest). 0 = off.
  int min_part_cubes = 3;
  // Joins the parts by shortest axis-aligned bridges.
  bool bridges = true;
  // Adds columns under cubes the support rule does not hold.
  bool support = true;
  SupportRule rule;
  bool Check(std::string* error) const;
};

struct RepairSummary {
  int parts_before = 0;
  int gap_cubes = 0;
  int specks_removed = 0;  // parts
  int speck_cubes_removed = 0;
  int bridges = 0;
  int bridge_cubes = 0;
  int support_columns = 0;
  int support_cubes = 0;
  int parts_after = 0;
  int CubesAdded() const { return gap_cubes + bridge_cubes + support_cubes; }
};

nlohmann::json RepairSummaryJson(const RepairSummary& s);

// The repaired model on the same lattice (origin and cube size unchanged;
// dims may grow only where a bridge needs room, which it never does: every
// step stays inside the model's box).
CubeModel RepairCubeModel(const CubeModel& model,
                          const RepairOptions& options,
                          RepairSummary* summary = nullptr);

// The support columns `rule` asks for under `model`, without changing
// it (the assembly's scaffold): the cells the support step would add.
std::vector<Cell> SupportColumns(const CubeModel& model,
                                 const SupportRule& rule);

// Whether `model` is one face-connected part and every cube is held by
// `rule`; on false, *why names the first cube that breaks it.
bool IsBuildable(const CubeModel& model,
                 const SupportRule& rule,
                 std::string* why = nullptr);

}  // namespace stereocell::cubes

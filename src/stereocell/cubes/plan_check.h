// An independent replay of an assembly plan that checks every invariant at
// every step, written apart from the planner (hash sets, not its grid) so
// that the two check each other:
//   - every placement starts at the entry no earlier than its release, and
//     every removal ends there;
//   - every step of every trip is a sliding-cube move (a slide along two
//     solid cells, or a corner turn around a placed cube through an empty
//     cell), leaning only on cubes already placed;
//   - no two cubes share a cell or swap cells, and no cube enters a placed
//     cell or a cell another cube passes through;
//   - no cube is inserted between two occupied opposite neighbours;
//   - after every step the structure stands: each cube is on the table, on
//     a cube, or held by the build rule (the final rule while the scaffold
//     goes), and each reaches the table through placed cubes;
//   - at the end the structure is the model, with no scaffold left.
#pragma once

#include "stereocell/cubes/assembly.h"

#include <string>

namespace stereocell::cubes {

// "" when the plan keeps every invariant, else the first violation, with
// its step and cube.
std::string CheckAssemblyPlan(const CubeModel& model,
                              const AssemblyPlan& plan,
                              const AssemblyOptions& rules);

}  // namespace stereocell::cubes

// Minimum-cost assignment (the Hungarian method, O(n^3)) for a rectangular
// cost matrix. No library in the stack offers it.
#pragma once

#include <vector>

namespace stereocell::objects {

// cost[i][j] for row i, column j (all rows the same length); entries at
// or above `forbidden` are never assigned. Returns, per row, its column or
// -1.
std::vector<int> SolveAssignment(const std::vector<std::vector<double>>& cost,
                                 double forbidden);

}  // namespace stereocell::objects

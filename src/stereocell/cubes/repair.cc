#include "stereocell/cubes/repair.h"

#include "stereocell/core/options.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <queue>
#include <string>
#include <tuple>

namespace stereocell::cubes {

bool RepairOptions::Check(std::string* error) const {
  if (gap_neighbours < 0) {
    return ViolatedConstraint(error,
                              "RepairOptions",
                              "gap_neighbours",
                              gap_neighbours,
                              "gap_neighbours >= 0 (0 = no gap filling)");
  }
  if (!(gap_max_cells >= 1) || gap_max_cells > 16) {
    return ViolatedConstraint(error,
                              "RepairOptions",
                              "gap_max_cells",
                              gap_max_cells,
                              "1 <= gap_max_cells <= 16");
  }
  if (min_part_cubes < 0) {
    return ViolatedConstraint(error,
                              "RepairOptions",
                              "min_part_cubes",
                              min_part_cubes,
                              "min_part_cubes >= 0 (0 = keep every part)");
  }
  return true;
}

nlohmann::json RepairSummaryJson(const RepairSummary& s) {
  return {{"parts_before", s.parts_before},
          {"gap_cubes", s.gap_cubes},
          {"specks_removed", s.specks_removed},
          {"speck_cubes_removed", s.speck_cubes_removed},
          {"bridges", s.bridges},
          {"bridge_cubes", s.bridge_cubes},
          {"support_columns", s.support_columns},
          {"support_cubes", s.support_cubes},
          {"cubes_added", s.CubesAdded()},
          {"parts_after", s.parts_after}};
}

namespace {

std::vector<Cell> OccupiedCells(const CellGrid& g) {
  std::vector<Cell> cells;
  // Index order is (k, j, i): deterministic.
  for (std::size_t n = 0; n < g.Cells(); ++n) {
    if (g.Occupied(g.CellOf(n))) cells.push_back(g.CellOf(n));
  }
  return cells;
}

// The offsets within `radius` cells, nearest first (ties in a fixed
// order), without the cell itself.
std::vector<Cell> OffsetsByDistance(double radius) {
  const int r = static_cast<int>(std::floor(radius));
  std::vector<std::pair<int, Cell>> offsets;
  for (int k = -r; k <= r; ++k) {
    for (int j = -r; j <= r; ++j) {
      for (int i = -r; i <= r; ++i) {
        const int d2 = i * i + j * j + k * k;
        if (d2 == 0 || d2 > radius * radius) continue;
        offsets.emplace_back(d2, Cell(i, j, k));
      }
    }
  }
  std::stable_sort(offsets.begin(), offsets.end(), [](auto& a, auto& b) {
    return a.first < b.first;
  });
  std::vector<Cell> out;
  out.reserve(offsets.size());
  for (const auto& o : offsets) out.push_back(o.second);
  return out;
}

// The cells of an axis-aligned path from a to b (the paper joins x, then
// y, then z). Of the six axis orders we take the one that adds the fewest
// cubes and, among those, the lowest: a path through cubes already there
// adds nothing, so a handle or a heightmap step stays as it is, and a
// real gap is filled at the lower end's level rather than above it.
std::vector<Cell> GapPath(const CellGrid& g, const Cell& a, const Cell& b) {
  static const int kOrders[6][3] = {
      {0, 1, 2}, {1, 0, 2}, {2, 0, 1}, {2, 1, 0}, {0, 2, 1}, {1, 2, 0}};
  std::vector<Cell> best;
  bool first = true;
  int best_added = 0, best_height = 0;
  for (const auto& order : kOrders) {
    std::vector<Cell> path;
    Cell p = a;
    for (int axis : order) {
      while (p[axis] != b[axis]) {
        p[axis] += p[axis] < b[axis] ? 1 : -1;
        path.push_back(p);
      }
    }
    path.pop_back();  // b itself
    int added = 0, height = 0;
    for (const auto& q : path) {
      if (!g.Occupied(q)) {
        ++added;
        height += q[2];
      }
    }
    if (first || added < best_added ||
        (added == best_added && height < best_height)) {
      first = false;
      best = path;
      best_added = added;
      best_height = height;
    }
  }
  return best;
}

int FillGaps(CellGrid* g, const RepairOptions& o) {
  if (o.gap_neighbours == 0) return 0;
  const std::vector<Cell> cubes = OccupiedCells(*g);
  const std::vector<Cell> offsets = OffsetsByDistance(o.gap_max_cells);
  // Neighbours are found among the model's own cubes, before any is
  // added, so the result does not depend on the order of the cubes.
  const CellGrid original = *g;
  int added = 0;
  for (const auto& c : cubes) {
    int found = 0;
    for (const auto& off : offsets) {
      if (found == o.gap_neighbours) break;
      const Cell q = c + off;
      if (!original.Occupied(q)) continue;
      ++found;
      if (std::abs(off[0]) + std::abs(off[1]) + std::abs(off[2]) == 1) {
        continue;  // touching already
      }
      for (const auto& p : GapPath(*g, c, q)) {
        if (!g->Occupied(p)) {
          g->Set(p, true);
          ++added;
        }
      }
    }
  }
  return added;
}

void RemoveSpecks(CellGrid* g, const RepairOptions& o, RepairSummary* s) {
  const std::vector<Cell> cells = OccupiedCells(*g);
  int parts = 0;
  const std::vector<int> label = ComponentLabels(*g, cells, &parts);
  s->parts_before = parts;
  if (o.min_part_cubes == 0 || parts <= 1) return;
  std::vector<int> size(parts, 0);
  for (int l : label) ++size[l];
  const int largest = static_cast<int>(
      std::max_element(size.begin(), size.end()) - size.begin());
  for (int p = 0; p < parts; ++p) {
    if (p != largest && size[p] < o.min_part_cubes) {
      ++s->specks_removed;
      s->speck_cubes_removed += size[p];
    }
  }
  for (std::size_t n = 0; n < cells.size(); ++n) {
    if (label[n] != largest && size[label[n]] < o.min_part_cubes) {
      g->Set(cells[n], false);
    }
  }
}

// Joins the parts one at a time: a Dijkstra search from the largest part
// through empty cells of the box to the nearest other part, shortest
// first and, among the shortest, lowest (a bridge on the table needs no
// support).
void Bridge(CellGrid* g, RepairSummary* s) {
  using Cost = std::int64_t;
  constexpr Cost kStep = Cost{1} << 24;
  for (;;) {
    const std::vector<Cell> cells = OccupiedCells(*g);
    int parts = 0;
    const std::vector<int> label = ComponentLabels(*g, cells, &parts);
    if (parts <= 1) return;
    std::vector<int> size(parts, 0);
    for (int l : label) ++size[l];
    const int main = static_cast<int>(
        std::max_element(size.begin(), size.end()) - size.begin());
    std::vector<int> part(g->Cells(), -1);
    for (std::size_t n = 0; n < cells.size(); ++n) {
      part[g->Index(cells[n])] = label[n];
    }
    std::vector<Cost> cost(g->Cells(), std::numeric_limits<Cost>::max());
    std::vector<std::int64_t> from(g->Cells(), -1);
    using Item = std::pair<Cost, std::size_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
    for (std::size_t n = 0; n < cells.size(); ++n) {
      if (label[n] != main) continue;
      const std::size_t at = g->Index(cells[n]);
      cost[at] = 0;
      queue.emplace(0, at);
    }
    std::int64_t end = -1;
    while (!queue.empty() && end < 0) {
      const auto [c, at] = queue.top();
      queue.pop();
      if (c > cost[at]) continue;
      const Cell p = g->CellOf(at);
      for (const Cell& d : FaceDirections()) {
        const Cell q = p + d;
        if (!g->Inside(q)) continue;
        const std::size_t qi = g->Index(q);
        if (part[qi] >= 0 && part[qi] != main && c > 0) {
          end = static_cast<std::int64_t>(at);  // p touches another part
          break;
        }
        if (part[qi] >= 0) continue;
        const Cost nc = c + kStep + q[2];
        if (nc < cost[qi]) {
          cost[qi] = nc;
          from[qi] = static_cast<std::int64_t>(at);
          queue.emplace(nc, qi);
        }
      }
    }
    if (end < 0) return;  // cannot happen inside a box; stop rather than loop
    ++s->bridges;
    for (std::int64_t at = end; at >= 0 && part[at] < 0; at = from[at]) {
      g->Set(g->CellOf(static_cast<std::size_t>(at)), true);
      ++s->bridge_cubes;
    }
  }
}

// Adds a column under `c`, down to the table or the first cube.
int Column(CellGrid* g, Cell c) {
  int added = 0;
  for (--c[2]; c[2] >= 0 && !g->Occupied(c); --c[2]) {
    g->Set(c, true);
    ++added;
  }
  return added;
}

// Layer by layer from the top (a column added for a high cube grounds the
// cubes it passes), a search from the layer's grounded cubes: a cube the
// rule does not hold gets a column. With a limit the first cube beyond it
// gets the column, so columns stand every max_overhang + 1 cubes along a
// long overhang; a part of a layer with no grounded cube gets one column,
// the shortest.
void Support(CellGrid* g, const SupportRule& rule, RepairSummary* s) {
  const Cell lo = g->lo(), size = g->size();
  for (int k = lo[2] + size[2] - 1; k >= 1; --k) {
    std::vector<Cell> layer;
    for (int j = lo[1]; j < lo[1] + size[1]; ++j) {
      for (int i = lo[0]; i < lo[0] + size[0]; ++i) {
        if (g->Occupied({i, j, k})) layer.emplace_back(i, j, k);
      }
    }
    if (layer.empty()) continue;
    std::vector<int> slot(static_cast<std::size_t>(size[0]) * size[1], -1);
    auto flat = [&](const Cell& c) {
      return static_cast<std::size_t>(c[1] - lo[1]) * size[0] + (c[0] - lo[0]);
    };
    for (std::size_t n = 0; n < layer.size(); ++n) {
      slot[flat(layer[n])] = static_cast<int>(n);
    }
    constexpr int kFar = std::numeric_limits<int>::max();
    std::vector<int> dist(layer.size(), kFar);
    using Item = std::pair<int, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
    auto ground = [&](int n) {
      ++s->support_columns;
      s->support_cubes += Column(g, layer[n]);
      dist[n] = 0;
      queue.emplace(0, n);
    };
    for (std::size_t n = 0; n < layer.size(); ++n) {
      if (Grounded(*g, layer[n])) {
        dist[n] = 0;
        queue.emplace(0, static_cast<int>(n));
      }
    }
    std::size_t settled = 0;
    std::vector<char> done(layer.size(), 0);
    for (;;) {
      while (!queue.empty()) {
        const auto [d, n] = queue.top();
        queue.pop();
        if (d > dist[n] || done[n]) continue;
        done[n] = 1;
        ++settled;
        for (int a = 0; a < kLateral; ++a) {
          const Cell q = layer[n] + FaceDirections()[a];
          if (!g->Inside(q)) continue;
          const int m = slot[flat(q)];
          if (m < 0 || done[m]) continue;
          if (!rule.Holds(d + 1) && !rule.Holds(dist[m])) {
            ground(m);
          } else if (d + 1 < dist[m]) {
            dist[m] = d + 1;
            queue.emplace(d + 1, m);
          }
        }
      }
      if (settled == layer.size()) break;
      // A part of the layer nothing grounds: its shortest column.
      int best = -1, best_len = kFar;
      for (std::size_t n = 0; n < layer.size(); ++n) {
        if (done[n]) continue;
        int len = 0;
        for (Cell c = layer[n] + Cell(0, 0, -1); c[2] >= 0 && !g->Occupied(c);
             --c[2]) {
          ++len;
        }
        if (len < best_len) {
          best_len = len;
          best = static_cast<int>(n);
        }
      }
      ground(best);
    }
  }
}

}  // namespace

CubeModel RepairCubeModel(const CubeModel& model,
                          const RepairOptions& o,
                          RepairSummary* summary) {
  CheckOptionsOrThrow(o);
  RepairSummary s;
  CubeModel out = model;
  if (model.cubes.empty()) {
    if (summary != nullptr) *summary = s;
    return out;
  }
  CellGrid g(Cell(0, 0, 0),
             Cell(std::max(1, model.dims[0]),
                  std::max(1, model.dims[1]),
                  std::max(1, model.dims[2])));
  for (const auto& c : model.cubes) g.Set(c, true);
  s.gap_cubes = FillGaps(&g, o);
  RemoveSpecks(&g, o, &s);
  if (o.bridges) Bridge(&g, &s);
  if (o.support) Support(&g, o.rule, &s);
  out.cubes = OccupiedCells(g);
  int parts = 0;
  ComponentLabels(g, out.cubes, &parts);
  s.parts_after = parts;
  if (summary != nullptr) *summary = s;
  return out;
}

std::vector<Cell> SupportColumns(const CubeModel& model,
                                 const SupportRule& rule) {
  if (model.cubes.empty()) return {};
  CellGrid g = GridAround(model.cubes, 0, 0);
  const CellGrid before = g;
  RepairSummary ignored;
  Support(&g, rule, &ignored);
  std::vector<Cell> added;
  for (const auto& c : OccupiedCells(g)) {
    if (!before.Occupied(c)) added.push_back(c);
  }
  return added;
}

bool IsBuildable(const CubeModel& model,
                 const SupportRule& rule,
                 std::string* why) {
  if (model.cubes.empty()) return true;
  const CellGrid g = GridAround(model.cubes, 0, 0);
  int parts = 0;
  ComponentLabels(g, model.cubes, &parts);
  if (parts != 1) {
    if (why != nullptr) *why = std::to_string(parts) + " parts";
    return false;
  }
  const std::vector<int> d = OverhangDistances(g, model.cubes);
  for (std::size_t n = 0; n < d.size(); ++n) {
    if (!rule.Holds(d[n])) {
      if (why != nullptr) {
        const Cell& c = model.cubes[n];
        *why = "cube [" + std::to_string(c[0]) + ", " + std::to_string(c[1]) +
               ", " + std::to_string(c[2]) + "] is not held (overhang " +
               std::to_string(d[n]) + ")";
      }
      return false;
    }
  }
  return true;
}

}  // namespace stereocell::cubes

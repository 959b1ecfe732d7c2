#include "stereocell/cubes/lattice.h"

#include "stereocell/core/error.h"

#include <algorithm>
#include <deque>
#include <string>

namespace stereocell::cubes {

CellGrid::CellGrid(const Cell& lo, const Cell& size) : lo_(lo), size_(size) {
  const long long n = static_cast<long long>(size[0]) * size[1] * size[2];
  if (size[0] <= 0 || size[1] <= 0 || size[2] <= 0 || n > kMaxLatticeCells) {
    throw InvalidInput("the cube model spans " + std::to_string(size[0]) +
                       " x " + std::to_string(size[1]) + " x " +
                       std::to_string(size[2]) + " cells (at most " +
                       std::to_string(kMaxLatticeCells) +
                       "): use larger cubes");
  }
  v_.assign(static_cast<std::size_t>(n), 0);
}

Cell CellGrid::CellOf(std::size_t index) const {
  const auto sx = static_cast<std::size_t>(size_[0]);
  const auto sy = static_cast<std::size_t>(size_[1]);
  return {lo_[0] + static_cast<int>(index % sx),
          lo_[1] + static_cast<int>((index / sx) % sy),
          lo_[2] + static_cast<int>(index / (sx * sy))};
}

CellGrid GridAround(const std::vector<Cell>& cells, int margin, int extra_top) {
  Cell lo(0, 0, 0), hi(0, 0, 0);
  if (!cells.empty()) {
    lo = hi = cells[0];
    for (const auto& c : cells) {
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], c[a]);
        hi[a] = std::max(hi[a], c[a]);
      }
    }
  }
  lo -= Cell(margin, margin, margin);
  hi += Cell(margin, margin, margin + extra_top);
  lo[2] = 0;  // down to the table: support columns reach it
  CellGrid g(lo, hi - lo + Cell(1, 1, 1));
  for (const auto& c : cells) g.Set(c, true);
  return g;
}

std::vector<int> OverhangDistances(const CellGrid& g,
                                   const std::vector<Cell>& cells) {
  // A breadth-first search per layer from its grounded cubes, over a
  // scratch index of the cells asked about.
  std::vector<int> distance(cells.size(), -1);
  std::vector<int> slot(g.Cells(), -1);
  for (std::size_t n = 0; n < cells.size(); ++n) {
    slot[g.Index(cells[n])] = static_cast<int>(n);
  }
  std::deque<int> queue;
  for (std::size_t n = 0; n < cells.size(); ++n) {
    if (Grounded(g, cells[n])) {
      distance[n] = 0;
      queue.push_back(static_cast<int>(n));
    }
  }
  const auto& dirs = FaceDirections();
  while (!queue.empty()) {
    const int n = queue.front();
    queue.pop_front();
    for (int d = 0; d < kLateral; ++d) {
      const Cell q = cells[n] + dirs[d];
      if (!g.Occupied(q)) continue;
      const int m = slot[g.Index(q)];
      if (m < 0 || distance[m] >= 0) continue;
      distance[m] = distance[n] + 1;
      queue.push_back(m);
    }
  }
  return distance;
}

std::vector<int> ComponentLabels(const CellGrid& g,
                                 const std::vector<Cell>& cells,
                                 int* components) {
  std::vector<int> label(cells.size(), -1);
  std::vector<int> slot(g.Cells(), -1);
  for (std::size_t n = 0; n < cells.size(); ++n) {
    slot[g.Index(cells[n])] = static_cast<int>(n);
  }
  int count = 0;
  std::vector<int> stack;
  for (std::size_t s = 0; s < cells.size(); ++s) {
    if (label[s] >= 0) continue;
    label[s] = count;
    stack.assign(1, static_cast<int>(s));
    while (!stack.empty()) {
      const int n = stack.back();
      stack.pop_back();
      for (const Cell& d : FaceDirections()) {
        const Cell q = cells[n] + d;
        if (!g.Occupied(q)) continue;
        const int m = slot[g.Index(q)];
        if (m < 0 || label[m] >= 0) continue;
        label[m] = count;
        stack.push_back(m);
      }
    }
    ++count;
  }
  if (components != nullptr) *components = count;
  return label;
}

}  // namespace stereocell::cubes

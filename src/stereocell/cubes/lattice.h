// The cube lattice shared by the repair steps and the assembly planner: a
// dense occupancy grid over a box of cells, the face neighbours, and the
// support rule that says when a cube stands.
//
// Cells are (i, j, k) with k = 0 on the table; the table itself is the
// layer k = -1, solid everywhere. A dense grid, not a hash set: the
// planner's path search reads it a few hundred million times on a
// 10,000-cube model, and the dense read is ~10x faster than an
// unordered_set lookup here.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace stereocell::cubes {

using Cell = cv::Vec3i;

// The six face directions: -x, +x, -y, +y, -z, +z.
inline const std::array<Cell, 6>& FaceDirections() {
  static const std::array<Cell, 6> d = {Cell(-1, 0, 0),
                                        Cell(1, 0, 0),
                                        Cell(0, -1, 0),
                                        Cell(0, 1, 0),
                                        Cell(0, 0, -1),
                                        Cell(0, 0, 1)};
  return d;
}
// The four lateral directions (the first four face directions).
constexpr int kLateral = 4;

// Largest box, in cells, a grid may cover (about 100 MB).
constexpr long long kMaxLatticeCells = 100'000'000LL;

class CellGrid {
 public:
  CellGrid() = default;
  // Covers the cells lo .. lo + size - 1 on each axis; throws InvalidInput
  // when that box holds more than kMaxLatticeCells.
  CellGrid(const Cell& lo, const Cell& size);

  bool Inside(const Cell& c) const {
    return c[0] >= lo_[0] && c[1] >= lo_[1] && c[2] >= lo_[2] &&
           c[0] < lo_[0] + size_[0] && c[1] < lo_[1] + size_[1] &&
           c[2] < lo_[2] + size_[2];
  }
  std::size_t Index(const Cell& c) const {
    return (static_cast<std::size_t>(c[2] - lo_[2]) * size_[1] +
            (c[1] - lo_[1])) *
               size_[0] +
           (c[0] - lo_[0]);
  }
  Cell CellOf(std::size_t index) const;
  // Outside the box counts as empty.
  bool Occupied(const Cell& c) const { return Inside(c) && v_[Index(c)] != 0; }
  // Occupied, or the table (k < 0).
  bool Solid(const Cell& c) const { return c[2] < 0 || Occupied(c); }
  void Set(const Cell& c, bool occupied) { v_[Index(c)] = occupied ? 1 : 0; }
  std::size_t Cells() const { return v_.size(); }
  const Cell& lo() const { return lo_; }
  const Cell& size() const { return size_; }

 private:
  Cell lo_{0, 0, 0};
  Cell size_{0, 0, 0};
  std::vector<std::uint8_t> v_;
};

// The smallest grid that holds `cells` grown by `margin` cells on every
// side and down to the table (k = 0), with `cells` set.
CellGrid GridAround(const std::vector<Cell>& cells, int margin, int extra_top);

// A cube stands on the table (k = 0) or on a cube.
inline bool Grounded(const CellGrid& g, const Cell& c) {
  return g.Solid(c + Cell(0, 0, -1));
}

// The support rule. A cube with nothing under it is held by a cube beside
// it in its layer (the handle of a chair) when, through the cubes of its
// layer, it is at most `max_overhang` cubes from a grounded one;
// max_overhang < 0 is the cube paper's rule: any such lateral chain holds
// it, however long.
struct SupportRule {
  int max_overhang = -1;
  bool Holds(int distance) const {
    return distance >= 0 && (max_overhang < 0 || distance <= max_overhang);
  }
};

// For each of `cells` (occupied in `g`), its distance in lateral steps
// within its layer to the nearest grounded cube (0 when grounded), or -1
// when its layer component holds no grounded cube.
std::vector<int> OverhangDistances(const CellGrid& g,
                                   const std::vector<Cell>& cells);

// The occupied cells' face-connected components: a label per cell of
// `cells` (0, 1, ...), the count in *components.
std::vector<int> ComponentLabels(const CellGrid& g,
                                 const std::vector<Cell>& cells,
                                 int* components);

}  // namespace stereocell::cubes

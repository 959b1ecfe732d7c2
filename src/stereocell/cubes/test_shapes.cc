#include "stereocell/cubes/test_shapes.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <tuple>

namespace stereocell::cubes {

CubeModel ModelOf(const std::vector<cv::Vec3i>& cells, double cube_mm) {
  std::set<std::tuple<int, int, int>> unique;
  for (const auto& c : cells) unique.insert({c[0], c[1], c[2]});
  CubeModel m;
  m.cube_mm = cube_mm;
  for (const auto& [i, j, k] : unique) {
    m.cubes.emplace_back(i, j, k);
    m.dims[0] = std::max(m.dims[0], i + 1);
    m.dims[1] = std::max(m.dims[1], j + 1);
    m.dims[2] = std::max(m.dims[2], k + 1);
  }
  return m;
}

namespace {

using Cells = std::vector<cv::Vec3i>;

void Box(Cells* c, int x0, int y0, int z0, int nx, int ny, int nz) {
  for (int k = z0; k < z0 + nz; ++k) {
    for (int j = y0; j < y0 + ny; ++j) {
      for (int i = x0; i < x0 + nx; ++i) c->emplace_back(i, j, k);
    }
  }
}

}  // namespace

std::vector<NamedShape> TestShapes() {
  std::vector<NamedShape> shapes;
  auto add = [&](const std::string& name, const Cells& c) {
    shapes.push_back({name, ModelOf(c)});
  };
  Cells c;
  Box(&c, 0, 0, 0, 1, 1, 1);
  add("single cube", c);
  c.clear();
  Box(&c, 0, 0, 0, 4, 3, 2);
  add("box 4x3x2", c);
  c.clear();
  Box(&c, 0, 0, 0, 6, 6, 6);
  add("solid box 6x6x6", c);
  c.clear();
  for (int k = 0; k < 4; ++k) Box(&c, k, k, k, 7 - 2 * k, 7 - 2 * k, 1);
  add("stepped pyramid", c);
  c.clear();
  Box(&c, 0, 0, 0, 6, 2, 3);
  Box(&c, 0, 2, 0, 2, 4, 3);
  add("L shape", c);
  c.clear();
  Box(&c, 0, 0, 0, 7, 2, 2);
  Box(&c, 2, 2, 0, 3, 4, 2);
  add("T shape", c);
  c.clear();
  Box(&c, 0, 0, 0, 2, 6, 3);
  Box(&c, 5, 0, 0, 2, 6, 3);
  Box(&c, 2, 0, 0, 3, 2, 3);
  add("U shape", c);
  c.clear();
  for (int k = 0; k < 4; ++k) {
    for (int j = 0; j < 6; ++j) {
      for (int i = 0; i < 6; ++i) {
        if (i == 0 || j == 0 || i == 5 || j == 5) c.emplace_back(i, j, k);
      }
    }
  }
  add("hollow square tower", c);
  c.clear();
  for (int s = 0; s < 6; ++s) Box(&c, s, 0, 0, 1, 3, s + 1);
  add("staircase", c);
  c.clear();
  Box(&c, 0, 0, 0, 1, 2, 3);
  Box(&c, 6, 0, 0, 1, 2, 3);
  Box(&c, 0, 0, 3, 7, 2, 1);
  add("arch (span of 5 over the table)", c);
  c.clear();
  for (int i : {0, 5}) {
    for (int j : {0, 4}) Box(&c, i, j, 0, 1, 1, 3);
  }
  Box(&c, 0, 0, 3, 6, 5, 1);
  add("table", c);
  c.clear();
  // A chair: four legs, a seat, a back, and a handle out of the back's
  // side, over nothing.
  for (int i : {0, 4}) {
    for (int j : {0, 4}) Box(&c, i, j, 0, 1, 1, 3);
  }
  Box(&c, 0, 0, 3, 5, 5, 1);
  Box(&c, 0, 4, 4, 5, 1, 4);
  Box(&c, 5, 4, 6, 3, 1, 1);
  add("chair with a handle", c);
  c.clear();
  Box(&c, 3, 3, 0, 1, 1, 4);
  Box(&c, 0, 0, 4, 7, 7, 1);
  add("mushroom (wide top on one column)", c);
  c.clear();
  Box(&c, 0, 0, 0, 3, 3, 2);
  Box(&c, 7, 1, 0, 2, 2, 3);
  add("two boxes apart", c);
  c.clear();
  Box(&c, 0, 0, 0, 3, 3, 1);
  Box(&c, 1, 1, 4, 1, 1, 1);
  add("cube floating over a box", c);
  c.clear();
  {
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> h(0, 5);
    for (int j = 0; j < 12; ++j) {
      for (int i = 0; i < 12; ++i) Box(&c, i, j, 0, 1, 1, h(rng));
    }
  }
  add("random terrain 12x12", c);
  c.clear();
  for (int k = 0; k < 4; ++k) {
    for (int j = 0; j < 6; ++j) {
      for (int i = 0; i < 6; ++i) {
        const bool wall = i == 0 || j == 0 || i == 5 || j == 5;
        const bool door = j == 0 && (i == 2 || i == 3) && k < 2;
        if ((wall && !door) || k == 3) c.emplace_back(i, j, k);
      }
    }
  }
  add("hut with a door and a roof", c);
  c.clear();
  Box(&c, 3, 0, 0, 2, 8, 2);
  Box(&c, 0, 3, 0, 8, 2, 2);
  add("plus shape", c);
  c.clear();
  for (int s = 0; s < 5; ++s) {
    Box(&c, 2 * s, s % 2 == 0 ? 0 : 2, 0, 2, 1, 3);
    Box(&c, 2 * s + 1, 0, 0, 1, 3, 3);
  }
  add("zigzag wall", c);
  c.clear();
  {
    std::mt19937 rng(11);
    std::uniform_int_distribution<int> x(0, 9), z(0, 4);
    for (int n = 0; n < 60; ++n) c.emplace_back(x(rng), x(rng), z(rng));
  }
  add("scattered cells", c);
  c.clear();
  Box(&c, 0, 0, 0, 1, 1, 10);
  add("thin tower", c);
  c.clear();
  Box(&c, 0, 0, 0, 1, 1, 5);
  Box(&c, 1, 0, 4, 5, 1, 1);
  add("handle out of a column", c);
  c.clear();
  for (int j = 0; j < 6; ++j) {
    for (int i = 0; i < 6; ++i) {
      if ((i + j) % 2 == 0) Box(&c, i, j, 0, 1, 1, 1 + (i + j) % 3);
    }
  }
  add("checkerboard of columns", c);
  c.clear();
  for (int k = 0; k <= 8; ++k) {
    for (int j = 0; j <= 8; ++j) {
      for (int i = 0; i <= 8; ++i) {
        const double r = std::sqrt((i - 4) * (i - 4) + (j - 4) * (j - 4) +
                                   (k - 4) * (k - 4));
        if (r > 3.2 && r <= 4.2 && k <= 4) c.emplace_back(i, j, k);
      }
    }
  }
  add("bowl (half a sphere shell)", c);
  return shapes;
}

}  // namespace stereocell::cubes

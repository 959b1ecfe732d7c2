#include "stereocell/cubes/cube_model.h"

#include "stereocell/core/error.h"

#include <gtest/gtest.h>

#include <set>
#include <tuple>

namespace stereocell::cubes {
namespace {

// What a top-down rig sees of a 40 x 30 x 28 mm box on a table: its top
// and two sides, and the table around it, every 1 mm.
PointSet BoxOnTable() {
  PointSet c;
  c.frame = "table";
  for (int y = -20; y <= 50; ++y) {
    for (int x = -20; x <= 60; ++x) {
      const bool top = x >= 0 && x < 40 && y >= 0 && y < 30;
      c.points.emplace_back(x + 0.5f, y + 0.5f, top ? 28.0f : 0.0f);
    }
  }
  for (int z = 1; z < 28; ++z) {
    for (int x = 0; x < 40; ++x) c.points.emplace_back(x + 0.5f, 0.0f, z);
    for (int y = 0; y < 30; ++y) c.points.emplace_back(40.0f, y + 0.5f, z);
  }
  return c;
}

TEST(CubeModel, HeightmapFillsTheColumnsUnderTheTop) {
  CubeModelOptions o;
  o.cube_mm = 10;
  CubeSummary summary;
  const CubeModel m = BuildCubeModel(BoxOnTable(), o, &summary);
  // 4 x 3 columns over the footprint, 28 mm -> 3 cubes each (2.8 rounds
  // up); the table alone (z = 0) gives none. The lattice starts at the
  // points' corner (x, y = 0 .. 40 of the box, side points at x = 40 fall
  // in a fifth column of 1 cube: its top, 27 mm, also rounds to 3).
  std::set<std::tuple<int, int, int>> cells;
  for (const auto& c : m.cubes) cells.insert({c[0], c[1], c[2]});
  EXPECT_EQ(m.origin_mm[2], 0);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) {
        EXPECT_TRUE(cells.count({i, j, k})) << i << " " << j << " " << k;
      }
    }
  }
  for (const auto& c : m.cubes) EXPECT_LT(c[2], 3);
  EXPECT_EQ(m.dims[2], 3);
  const CubeFidelity fidelity = MeasureFidelity(m, BoxOnTable());
  EXPECT_GT(fidelity.points_inside_share, 0.9);
  EXPECT_LT(fidelity.chamfer_mm, 10.0);
  EXPECT_EQ(summary.coarsenings, 0);
}

TEST(CubeModel, OccupancyKeepsTheSurfacesOnly) {
  CubeModelOptions o;
  o.cube_mm = 10;
  o.mode = CubeMode::kOccupancy;
  const CubeModel m = BuildCubeModel(BoxOnTable(), o);
  std::set<std::tuple<int, int, int>> cells;
  for (const auto& c : m.cubes) cells.insert({c[0], c[1], c[2]});
  // The top layer (z = 28 -> k = 2) over the whole footprint ...
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 3; ++j) EXPECT_TRUE(cells.count({i, j, 2}));
  }
  // ... but not the inside under it, which nothing saw.
  EXPECT_FALSE(cells.count({1, 1, 1}));
}

// The surfaces of a 50 x 50 x 50 mm box every 1 mm: its lid and walls,
// or without the lid, an open cup.
PointSet BoxShell(bool lid) {
  PointSet c;
  c.frame = "table";
  for (int a = 0; a < 50; ++a) {
    for (int b = 0; b < 50; ++b) {
      const float u = a + 0.5f, v = b + 0.5f;
      if (lid) c.points.emplace_back(u, v, 49.5f);
      c.points.emplace_back(0.5f, u, v);
      c.points.emplace_back(49.5f, u, v);
      c.points.emplace_back(u, 0.5f, v);
      c.points.emplace_back(u, 49.5f, v);
    }
  }
  return c;
}

TEST(CubeModel, OccupancyFillsTheInsideOfAClosedShellOnly) {
  CubeModelOptions o;
  o.mode = CubeMode::kOccupancy;
  o.fill_interior = true;
  CubeSummary summary;
  // Closed (the table is its floor): the 3 x 3 x 4 cells inside fill.
  const CubeModel closed = BuildCubeModel(BoxShell(true), o, &summary);
  EXPECT_EQ(summary.interior_cubes, 3 * 3 * 4);
  EXPECT_EQ(closed.cubes.size(), 5u * 5u * 5u);
  // Open at the top: nothing is closed in.
  const CubeModel cup = BuildCubeModel(BoxShell(false), o, &summary);
  EXPECT_EQ(summary.interior_cubes, 0);
  o.fill_interior = false;
  const CubeModel shell = BuildCubeModel(BoxShell(true), o, &summary);
  EXPECT_EQ(shell.cubes.size(), 5u * 5u * 5u - 3u * 3u * 4u);
  EXPECT_EQ(cup.cubes.size(), 5u * 5u * 5u - 3u * 3u * 4u - 3u * 3u);
}

TEST(CubeModel, MaxCubesCoarsensInsteadOfDropping) {
  CubeModelOptions o;
  o.cube_mm = 5;
  o.max_cubes = 20;
  CubeSummary summary;
  const CubeModel m = BuildCubeModel(BoxOnTable(), o, &summary);
  EXPECT_LE(m.cubes.size(), 20u);
  EXPECT_GT(m.cube_mm, 5.0);
  EXPECT_GT(summary.coarsenings, 0);
  EXPECT_GT(m.cubes.size(), 0u);
}

TEST(CubeModel, JsonRoundTripsAndBadInputIsRefused) {
  const CubeModel m = BuildCubeModel(BoxOnTable(), {});
  const CubeModel back = CubeModelFromJson(CubeModelJson(m), "cubes.json");
  EXPECT_EQ(back.cubes, m.cubes);
  EXPECT_EQ(back.dims, m.dims);
  EXPECT_EQ(back.cube_mm, m.cube_mm);
  nlohmann::json bad = CubeModelJson(m);
  bad["cubes"].push_back({0, 0, 99});
  EXPECT_THROW(CubeModelFromJson(bad, "bad.json"), InvalidInput);
  PointSet flat;
  flat.points = {{0, 0, 0}, {1, 1, -2}, {2, 2, 4}};  // none 5 mm up
  EXPECT_THROW(BuildCubeModel(flat, {}), InvalidInput);
  EXPECT_EQ(CubeCentres(m).size(), m.cubes.size());
}

}  // namespace
}  // namespace stereocell::cubes

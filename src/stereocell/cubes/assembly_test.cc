#include "stereocell/cubes/assembly.h"

#include "stereocell/core/error.h"
#include "stereocell/cubes/cube_mesh.h"
#include "stereocell/cubes/lattice.h"
#include "stereocell/cubes/plan_check.h"
#include "stereocell/cubes/repair.h"
#include "stereocell/cubes/test_shapes.h"

#include <gtest/gtest.h>
#include <open3d/geometry/TriangleMesh.h>

#include <algorithm>
#include <set>
#include <tuple>

namespace stereocell::cubes {
namespace {

std::set<std::tuple<int, int, int>> CellSet(const CubeModel& m) {
  std::set<std::tuple<int, int, int>> s;
  for (const auto& c : m.cubes) s.insert({c[0], c[1], c[2]});
  return s;
}

TEST(Repair, GapFillingFollowsThePapersExampleWithoutRisingAboveTheLowerEnd) {
  // Section 4.4: (1, 2, 3) joined to (2, 6, 5). Our path goes down from
  // the higher end first, then across at level 3: 2 + 4 cubes.
  CubeModel m = ModelOf({{1, 2, 3}, {2, 6, 5}});
  RepairOptions o;
  o.gap_max_cells = 5;
  o.min_part_cubes = 0;
  o.bridges = false;
  o.support = false;
  RepairSummary s;
  const CubeModel r = RepairCubeModel(m, o, &s);
  EXPECT_EQ(s.gap_cubes, 6);
  EXPECT_EQ(r.cubes.size(), 8u);
  int parts = 0;
  ComponentLabels(GridAround(r.cubes, 0, 0), r.cubes, &parts);
  EXPECT_EQ(parts, 1);
  for (const auto& c : r.cubes) EXPECT_LE(c[2], 5);
  const auto cells = CellSet(r);
  EXPECT_TRUE(cells.count({2, 6, 4}));
  EXPECT_TRUE(cells.count({2, 6, 3}));
  for (const auto& c : r.cubes) {
    if (c != cv::Vec3i(2, 6, 5) && c != cv::Vec3i(2, 6, 4)) {
      EXPECT_EQ(c[2], 3);
    }
  }
}

TEST(Repair, GapFillingLeavesAHeightmapStepAlone) {
  // Columns 3 and 1 high side by side: every neighbour path runs at the
  // lower level or down a column, so nothing is added.
  std::vector<cv::Vec3i> cells;
  for (int j = 0; j < 3; ++j) {
    for (int k = 0; k < 3; ++k) cells.emplace_back(0, j, k);
    cells.emplace_back(1, j, 0);
  }
  RepairSummary s;
  RepairCubeModel(ModelOf(cells), RepairOptions{}, &s);
  EXPECT_EQ(s.gap_cubes, 0);
  EXPECT_EQ(s.CubesAdded(), 0);
}

TEST(Repair, SpecksGoBridgesJoinOnTheTableColumnsHoldFloatingCubes) {
  std::vector<cv::Vec3i> cells;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) cells.emplace_back(i, j, 0);
  }
  for (int i = 7; i < 9; ++i) {
    for (int j = 0; j < 2; ++j) cells.emplace_back(i, j, 0);
  }
  cells.emplace_back(20, 20, 0);  // a speck, 1 cube
  cells.emplace_back(1, 1, 4);    // floats 3 cubes over the first box
  RepairOptions o;
  o.gap_neighbours = 0;
  o.min_part_cubes = 2;
  RepairSummary s;
  const CubeModel r = RepairCubeModel(ModelOf(cells), o, &s);
  EXPECT_EQ(s.parts_before, 4);
  EXPECT_EQ(s.specks_removed, 2);  // the far cube and the floating one
  EXPECT_EQ(s.speck_cubes_removed, 2);
  EXPECT_EQ(s.bridges, 1);
  EXPECT_EQ(s.bridge_cubes, 4);  // x = 3 .. 6, on the table
  for (int i = 3; i < 7; ++i) EXPECT_TRUE(CellSet(r).count({i, 0, 0})) << i;
  EXPECT_EQ(s.parts_after, 1);

  // Kept (no speck removal), the floating cube is bridged down and held.
  o.min_part_cubes = 0;
  const CubeModel r2 = RepairCubeModel(ModelOf(cells), o, &s);
  EXPECT_TRUE(IsBuildable(r2, o.rule));
  EXPECT_EQ(s.parts_after, 1);
}

TEST(Repair, SupportPolicyKeepsAHandleOrColumnsItEveryFewCubes) {
  // A column 5 high with an arm of 5 cubes out of its top.
  std::vector<cv::Vec3i> cells;
  cells.reserve(10);
  for (int k = 0; k < 5; ++k) cells.emplace_back(0, 0, k);
  for (int i = 1; i <= 5; ++i) cells.emplace_back(i, 0, 4);
  RepairOptions o;
  RepairSummary s;
  // The paper's rule: the arm has a lateral neighbour, it stays.
  RepairCubeModel(ModelOf(cells), o, &s);
  EXPECT_EQ(s.support_columns, 0);
  // At most 2 out: columns under cubes 3 (and then none is needed for 4
  // and 5, 1 and 2 cubes from it).
  o.rule.max_overhang = 2;
  const CubeModel r = RepairCubeModel(ModelOf(cells), o, &s);
  EXPECT_EQ(s.support_columns, 1);
  EXPECT_EQ(s.support_cubes, 4);
  EXPECT_TRUE(CellSet(r).count({3, 0, 0}));
  EXPECT_TRUE(IsBuildable(r, o.rule));
  // None out: a column under each arm cube.
  o.rule.max_overhang = 0;
  RepairCubeModel(ModelOf(cells), o, &s);
  EXPECT_EQ(s.support_columns, 5);
  EXPECT_EQ(s.support_cubes, 20);
}

TEST(Repair, EveryShapeBecomesOnePartThatTheRuleHolds) {
  for (const auto& shape : TestShapes()) {
    for (int overhang : {-1, 1}) {
      RepairOptions o;
      o.rule.max_overhang = overhang;
      RepairSummary s;
      const CubeModel r = RepairCubeModel(shape.model, o, &s);
      std::string why;
      EXPECT_TRUE(IsBuildable(r, o.rule, &why))
          << shape.name << " (overhang " << overhang << "): " << why;
      EXPECT_EQ(s.parts_after, 1) << shape.name;
      // Nothing of the shape is lost but specks.
      const auto after = CellSet(r);
      int lost = 0;
      for (const auto& c : shape.model.cubes) {
        lost += after.count({c[0], c[1], c[2]}) ? 0 : 1;
      }
      EXPECT_EQ(lost, s.speck_cubes_removed) << shape.name;
    }
  }
}

struct Planned {
  CubeModel model;
  AssemblyPlan plan;
};

Planned RepairAndPlan(const CubeModel& shape, const AssemblyOptions& a) {
  RepairOptions o;
  o.rule = a.final_rule;
  Planned p;
  p.model = RepairCubeModel(shape, o);
  p.plan = PlanAssembly(p.model, a);
  return p;
}

TEST(Assembly, EveryShapeIsBuiltWholeWithEveryInvariantAtEveryStep) {
  const auto shapes = TestShapes();
  ASSERT_GE(shapes.size(), 20u);
  int with_scaffold = 0;
  for (const auto& shape : shapes) {
    for (int interval : {1, 3}) {
      AssemblyOptions a;
      a.release_interval = interval;
      const Planned p = RepairAndPlan(shape.model, a);
      const AssemblyStats& s = p.plan.stats;
      EXPECT_EQ(s.placed, s.total) << shape.name;
      EXPECT_EQ(s.total, static_cast<int>(p.model.cubes.size()));
      EXPECT_EQ(s.scaffold_left, 0) << shape.name;
      EXPECT_EQ(CheckAssemblyPlan(p.model, p.plan, a), "") << shape.name;
      // Bottom-up: no placement below one placed before it... except the
      // scaffold's order, which is the same rule.
      int level = 0;
      for (const auto& t : p.plan.trips) {
        if (t.removal) continue;
        EXPECT_GE(t.target[2], level) << shape.name;
        level = std::max(level, t.target[2]);
      }
      if (interval == 1) with_scaffold += s.scaffold > 0 ? 1 : 0;
      EXPECT_GE(s.max_moving, 1);
      EXPECT_GT(s.makespan_steps, 0);
    }
  }
  // The arch, the table, the chair, the mushroom and the handle overhang
  // more than 2 cubes while they are built.
  EXPECT_GE(with_scaffold, 3);
}

TEST(Assembly, AChairSeatIsHeldByScaffoldThatGoesAtTheEnd) {
  const auto shapes = TestShapes();
  const auto chair = std::find_if(shapes.begin(), shapes.end(), [](auto& s) {
    return s.name == "chair with a handle";
  });
  ASSERT_NE(chair, shapes.end());
  AssemblyOptions a;
  a.build_rule.max_overhang = 1;
  const Planned p = RepairAndPlan(chair->model, a);
  EXPECT_GT(p.plan.stats.scaffold, 0);
  int removals = 0;
  for (const auto& t : p.plan.trips) removals += t.removal ? 1 : 0;
  EXPECT_EQ(removals, p.plan.stats.scaffold);
  EXPECT_EQ(CheckAssemblyPlan(p.model, p.plan, a), "");
}

TEST(Assembly, TheCheckerCatchesABrokenPlan) {
  const auto shapes = TestShapes();
  AssemblyOptions a;
  const Planned p = RepairAndPlan(shapes[3].model, a);  // the pyramid
  ASSERT_EQ(CheckAssemblyPlan(p.model, p.plan, a), "");
  ASSERT_GT(p.plan.trips.size(), 20u);

  {  // A cube of the top level placed first: it floats.
    AssemblyPlan bad = p.plan;
    std::swap(bad.trips.front(), bad.trips[bad.trips.size() - 1]);
    bad.trips.front().start = 0;
    EXPECT_NE(CheckAssemblyPlan(p.model, bad, a), "");
  }
  {  // A jump in a path: not a sliding-cube move.
    AssemblyPlan bad = p.plan;
    for (auto& t : bad.trips) {
      if (t.path.size() > 4) {
        t.path.erase(t.path.begin() + 2);
        t.path.erase(t.path.begin() + 2);
        break;
      }
    }
    EXPECT_NE(CheckAssemblyPlan(p.model, bad, a).find("sliding-cube"),
              std::string::npos);
  }
  {  // Two cubes set out together: they share the entry.
    AssemblyPlan bad = p.plan;
    bad.trips[1].start = bad.trips[0].start;
    EXPECT_NE(CheckAssemblyPlan(p.model, bad, a), "");
  }
  {  // A cube missing.
    AssemblyPlan bad = p.plan;
    bad.trips.pop_back();
    EXPECT_NE(CheckAssemblyPlan(p.model, bad, a).find("never placed"),
              std::string::npos);
  }
  {  // A path through a placed cube.
    AssemblyPlan bad = p.plan;
    CubeTrip& last = bad.trips.back();
    last.path.insert(last.path.end() - 1, bad.trips[0].target);
    EXPECT_NE(CheckAssemblyPlan(p.model, bad, a), "");
  }
  {  // Scaffold never taken away.
    const auto chair = std::find_if(shapes.begin(), shapes.end(), [](auto& s) {
      return s.name == "table";
    });
    const Planned t = RepairAndPlan(chair->model, a);
    ASSERT_GT(t.plan.stats.scaffold, 0);
    AssemblyPlan bad = t.plan;
    bad.trips.pop_back();
    EXPECT_NE(CheckAssemblyPlan(t.model, bad, a).find("scaffold"),
              std::string::npos);
  }
}

TEST(Assembly, ThePlanRoundTripsThroughJson) {
  AssemblyOptions a;
  const auto shapes = TestShapes();
  const Planned p = RepairAndPlan(shapes[10].model, a);  // the table
  const nlohmann::json j = AssemblyPlanJson(p.model, p.plan);
  EXPECT_EQ(j.at("stats").at("placed"), p.plan.stats.total);
  EXPECT_EQ(j.at("order").size(), j.at("paths").size());
  const AssemblyPlan back = AssemblyPlanFromJson(j, "plan.json");
  EXPECT_EQ(CheckAssemblyPlan(p.model, back, a), "");
  EXPECT_EQ(back.trips.size(), p.plan.trips.size());
  nlohmann::json broken = j;
  broken["paths"].erase(0);
  EXPECT_THROW(AssemblyPlanFromJson(broken, "plan.json"), InvalidInput);
}

TEST(Assembly, AnUnrepairedModelIsRefused) {
  const CubeModel floating = ModelOf({{0, 0, 0}, {0, 0, 3}});
  EXPECT_THROW(PlanAssembly(floating, AssemblyOptions{}), InvalidInput);
}

TEST(CubeMesh, OpenThreeDReadsFramedFacesThatFaceOut) {
  const CubeModel m = ModelOf({{0, 0, 0}, {1, 0, 0}, {1, 0, 1}});
  const TriangleMesh mesh = CubeMesh(m);
  // Shown faces: 3 cubes x 6 - 2 shared pairs x 2 - 2 on the table = 12.
  EXPECT_EQ(mesh.faces.size(), 12u * 10u);
  EXPECT_EQ(mesh.vertices.size(), 12u * 12u);
  open3d::geometry::TriangleMesh o3d;
  for (const auto& v : mesh.vertices) o3d.vertices_.emplace_back(v.x, v.y, v.z);
  for (const auto& f : mesh.faces)
    o3d.triangles_.emplace_back(f[0], f[1], f[2]);
  o3d.ComputeTriangleNormals();
  // Every triangle's normal points away from the cube it belongs to.
  for (std::size_t t = 0; t < o3d.triangles_.size(); ++t) {
    const auto& tri = o3d.triangles_[t];
    const Eigen::Vector3d centroid =
        (o3d.vertices_[tri[0]] + o3d.vertices_[tri[1]] +
         o3d.vertices_[tri[2]]) /
        3.0;
    double best = 1e9;
    Eigen::Vector3d owner = Eigen::Vector3d::Zero();
    for (const auto& c : m.cubes) {
      const cv::Point3d q = m.Centre(c);
      const Eigen::Vector3d e(q.x, q.y, q.z);
      if ((e - centroid).norm() < best) {
        best = (e - centroid).norm();
        owner = e;
      }
    }
    EXPECT_GT(o3d.triangle_normals_[t].dot(centroid - owner), 0) << t;
  }
  const double area = o3d.GetSurfaceArea();
  EXPECT_NEAR(area, 12 * 100.0, 1e-6);
}

}  // namespace
}  // namespace stereocell::cubes

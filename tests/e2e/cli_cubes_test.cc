// `stereocell cubes` and `stereocell assemble` end to end: a cloud in the
// table frame to cubes.json, .xyz and the mesh, the cube limit, the plan,
// and bad input.
#include "stereocell/cubes/assembly.h"
#include "stereocell/cubes/plan_check.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/point_cloud_file.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <open3d/io/TriangleMeshIO.h>

#include "tests/testing/cli_runner.h"
#include "tests/testing/testing.h"
#include <filesystem>
#include <fstream>

namespace stereocell {
namespace {

// A 60 x 40 mm top 45 mm above a table, seen from above every 1 mm.
void WriteBox(const std::string& path, float height) {
  PointSet c;
  c.frame = "table";
  for (int y = -30; y < 70; ++y) {
    for (int x = -30; x < 90; ++x) {
      const bool top = x >= 0 && x < 60 && y >= 0 && y < 40;
      c.points.emplace_back(x + 0.5f, y + 0.5f, top ? height : 0.0f);
      c.colours.emplace_back(200, 200, 200);
    }
  }
  io::WritePointSet(path, c, io::CloudFormat::kPlyBinary);
}

TEST(CliCubes, HeightmapOfABoxAndTheCubeLimit) {
  testing::TempDir dir;
  WriteBox(dir / "box.ply", 45);
  const auto run = testing::RunCli({"cubes",
                                    dir / "box.ply",
                                    "--cube-mm",
                                    "10",
                                    "-o",
                                    dir / "cubes.json",
                                    "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json j =
      nlohmann::json::parse(std::ifstream(dir / "cubes.json"));
  // 6 x 4 columns of round(4.5) = 5 cubes (4.5 rounds away from zero).
  EXPECT_EQ(j.at("cubes").size(), 6u * 4u * 5u);
  EXPECT_EQ(j.at("dims")[2].get<int>(), 5);
  EXPECT_EQ(j.at("cube_mm").get<double>(), 10.0);
  EXPECT_DOUBLE_EQ(j.at("fidelity").at("points_inside_share").get<double>(),
                   1.0);
  std::size_t dropped = 0;
  EXPECT_EQ(io::ReadPointSet(dir / "cubes.xyz", &dropped).size(),
            j.at("cubes").size());
  const auto limited = testing::RunCli({"cubes",
                                        dir / "box.ply",
                                        "--cube-mm",
                                        "10",
                                        "--max-cubes",
                                        "30",
                                        "-o",
                                        dir / "few.json",
                                        "--quiet"});
  ASSERT_EQ(limited.exit_code, 0) << limited.err;
  const nlohmann::json few =
      nlohmann::json::parse(std::ifstream(dir / "few.json"));
  EXPECT_LE(few.at("cubes").size(), 30u);
  EXPECT_GT(few.at("cube_mm").get<double>(), 10.0);
}

TEST(CliCubes, BadInputGivesOneLineAndNoOutput) {
  testing::TempDir dir;
  WriteBox(dir / "flat.ply", 0);  // nothing above the table
  std::ofstream(dir / "junk.ply") << "not a ply\n";
  testing::ExpectRejected(
      "cubes",
      {{{dir / "flat.ply"}, 3, "flat.ply"},
       {{dir / "junk.ply"}, 3, "junk.ply"},
       {{dir / "missing.ply"}, 3, "missing.ply"},
       {{dir / "flat.ply", "--cube-mm", "0"}, 2, "cube_mm"}},
      {"-o", dir / "cubes.json", "--quiet"},
      {dir / "cubes.json", dir / "cubes.xyz"});
}

TEST(CliAssemble, TheBoxIsPlannedAndEveryStepChecked) {
  testing::TempDir dir;
  WriteBox(dir / "box.ply", 45);
  ASSERT_EQ(testing::RunCli(
                {"cubes", dir / "box.ply", "-o", dir / "cubes.json", "--quiet"})
                .exit_code,
            0);
  // The mesh: every shown face (top 24, sides 2 x 30 + 2 x 20) a square
  // in a frame, 10 triangles, read back by Open3D from PLY and OBJ.
  for (const char* mesh : {"cubes.ply", "cubes.obj"}) {
    open3d::geometry::TriangleMesh m;
    ASSERT_TRUE(open3d::io::ReadTriangleMesh(dir / mesh, m)) << mesh;
    EXPECT_EQ(m.triangles_.size(), 124u * 10u) << mesh;
    EXPECT_NEAR(m.GetSurfaceArea(), 124 * 100.0, 1e-3) << mesh;
    EXPECT_TRUE(m.HasVertexColors()) << mesh;
  }
  const auto run = testing::RunCli({"assemble",
                                    dir / "cubes.json",
                                    "-o",
                                    dir / "plan.json",
                                    "--check",
                                    "--release-interval",
                                    "2",
                                    "--json",
                                    dir / "stats.json",
                                    "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json stats =
      nlohmann::json::parse(io::ReadFile(dir / "stats.json"));
  EXPECT_EQ(stats.at("placed"), 120);
  EXPECT_EQ(stats.at("total"), 120);
  EXPECT_TRUE(std::filesystem::exists(dir / "plan.png"));
  const auto model = cubes::CubeModelFromJson(
      nlohmann::json::parse(io::ReadFile(dir / "cubes.json")), "cubes.json");
  const auto plan = cubes::AssemblyPlanFromJson(
      nlohmann::json::parse(io::ReadFile(dir / "plan.json")), "plan.json");
  cubes::AssemblyOptions rules;
  rules.release_interval = 2;
  EXPECT_EQ(cubes::CheckAssemblyPlan(model, plan, rules), "");
  EXPECT_EQ(plan.trips.size(), 120u);
}

TEST(CliAssemble, BadInputGivesOneLineAndNoOutput) {
  testing::TempDir dir;
  std::ofstream(dir / "floating.json")
      << R"({"cube_mm": 10, "origin_mm": [0, 0, 0], "dims": [1, 1, 4],)"
      << R"( "cubes": [[0, 0, 0], [0, 0, 3]]})";
  std::ofstream(dir / "one.json")
      << R"({"cube_mm": 10, "origin_mm": [0, 0, 0], "dims": [1, 1, 1],)"
      << R"( "cubes": [[0, 0, 0]]})";
  std::ofstream(dir / "junk.json") << "{not json";
  testing::ExpectRejected(
      "assemble",
      {{{dir / "floating.json"}, 3, "floating.json"},
       {{dir / "junk.json"}, 3, "junk.json"},
       {{dir / "missing.json"}, 3, "missing.json"},
       {{dir / "one.json", "--entry", "0,0"}, 3, "entry"},
       {{dir / "one.json", "--entry", "north"}, 2, "--entry"},
       {{dir / "one.json", "--release-interval", "0"}, 2, "release_interval"}},
      {"-o", dir / "plan.json", "--quiet"},
      {dir / "plan.json", dir / "plan.png"});
}

}  // namespace
}  // namespace stereocell

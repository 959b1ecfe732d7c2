// `stereocell cubes` end to end: a cloud in the table frame to cubes.json
// and cubes.xyz, the cube limit, and bad input.
#include "stereocell/io/point_cloud_file.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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

}  // namespace
}  // namespace stereocell

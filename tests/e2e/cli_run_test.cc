// `stereocell run` end to end: the whole chain on a rendered stage and on
// a Middlebury scene with its calib.txt, every artifact and run.json, the
// plan replayed with every invariant checked; and bad input.
#include "stereocell/cubes/assembly.h"
#include "stereocell/cubes/plan_check.h"
#include "stereocell/io/file_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/testing/cli_runner.h"
#include "tests/testing/testing.h"
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

namespace stereocell {
namespace {

nlohmann::json ReadJson(const std::string& path) {
  return nlohmann::json::parse(io::ReadFile(path));
}

// Every stage's files exist and are not empty; returns the stages by name.
std::map<std::string, nlohmann::json> CheckRunJson(const std::string& dir) {
  const nlohmann::json run = ReadJson(dir + "/run.json");
  std::map<std::string, nlohmann::json> stages;
  for (const auto& s : run.at("stages")) {
    stages[s.at("stage").get<std::string>()] = s;
    for (const auto& f : s.at("outputs")) {
      const std::string path = f.get<std::string>();
      EXPECT_TRUE(std::filesystem::exists(path)) << path;
      if (std::filesystem::exists(path)) {
        EXPECT_GT(std::filesystem::file_size(path), 0u) << path;
      }
    }
  }
  for (const char* name : {"rectify",
                           "disparity",
                           "cloud",
                           "clean",
                           "objects",
                           "scene",
                           "cubes",
                           "assemble"}) {
    EXPECT_TRUE(stages.count(name)) << name;
  }
  return stages;
}

// The plan against the cube model it was made for, replayed step by step.
void CheckPlan(const std::string& dir) {
  const nlohmann::json cubes_json = ReadJson(dir + "/cubes.json");
  const cubes::CubeModel model =
      cubes::CubeModelFromJson(cubes_json, "cubes.json");
  const cubes::AssemblyPlan plan =
      cubes::AssemblyPlanFromJson(ReadJson(dir + "/plan.json"), "plan.json");
  cubes::AssemblyOptions rules;  // the run's defaults
  rules.final_rule.max_overhang =
      cubes_json.at("repair").at("max_overhang").get<int>();
  EXPECT_EQ(plan.stats.placed, plan.stats.total);
  EXPECT_EQ(plan.stats.total, static_cast<int>(model.cubes.size()));
  EXPECT_EQ(plan.stats.scaffold_left, 0);
  EXPECT_EQ(cubes::CheckAssemblyPlan(model, plan, rules), "");
  EXPECT_EQ(cubes_json.at("repair").at("parts_after").get<int>(), 1);
}

TEST(CliRun, RenderedStageWritesEveryArtifactAndABuildablePlan) {
  testing::TempDir dir;
  ASSERT_EQ(
      testing::RunCli(
          {"synth", "stage", "-o", dir / "stage", "--seed", "3", "--quiet"})
          .exit_code,
      0);
  const auto run = testing::RunCli({"run",
                                    dir / "stage/left.png",
                                    dir / "stage/right.png",
                                    "--rig",
                                    dir / "stage/rig.yaml",
                                    "-o",
                                    dir / "run",
                                    "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  auto stages = CheckRunJson(dir / "run");
  for (const auto& [name, s] : stages) {
    EXPECT_EQ(s.at("status"), "ok") << name << ": " << s.at("note");
  }
  // The objects the stage holds, in its truth.
  const nlohmann::json truth = ReadJson(dir / "stage/truth.json");
  const nlohmann::json objects = ReadJson(dir / "run/objects.json");
  EXPECT_EQ(objects.at("objects").size(), truth.at("objects").size());
  // The table found by clean is the rendered one, 650 mm away.
  EXPECT_NEAR(stages["clean"]["summary"]["table_plane"]["offset_mm"], 650, 3);
  // Each object stands in the cube model as a column as tall as the
  // object, to a cube (heights round to whole cubes; the table frame is
  // the fitted table's).
  const nlohmann::json cubes_json = ReadJson(dir / "run/cubes.json");
  const double s = cubes_json.at("cube_mm").get<double>();
  const double x0 = cubes_json.at("origin_mm")[0].get<double>();
  const double y0 = cubes_json.at("origin_mm")[1].get<double>();
  for (const auto& o : truth.at("objects")) {
    const int i = static_cast<int>(
        std::floor((o.at("top_centre_mm")[0].get<double>() - x0) / s));
    const int j = static_cast<int>(
        std::floor((o.at("top_centre_mm")[1].get<double>() - y0) / s));
    int column = 0;
    for (const auto& c : cubes_json.at("cubes")) {
      if (c[0] == i && c[1] == j)
        column = std::max(column, c[2].get<int>() + 1);
    }
    EXPECT_NEAR(column * s, o.at("height_mm").get<double>(), s)
        << "object " << o.at("id");
  }
  EXPECT_GT(stages["cubes"]["summary"]["fidelity"]["points_inside_share"]
                .get<double>(),
            0.4);
  for (const char* f : {"rectified/left_rect.png",
                        "disparity.pfm",
                        "cloud.ply",
                        "clean.ply",
                        "objects.json",
                        "stage.ply",
                        "pick.json",
                        "cubes.json",
                        "cubes.ply",
                        "cubes.obj",
                        "cubes.xyz",
                        "plan.json",
                        "plan.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / ("run/" + std::string(f)))) << f;
  }
  CheckPlan(dir / "run");
}

TEST(CliRun, MiddleburyWithItsCalibGoesOnWithoutObjects) {
  STEREOCELL_REQUIRE_DATA(data, "middlebury/eval3-trainingQ/Teddy");
  testing::TempDir dir;
  // Heightmap (the default) and occupancy, whose surfaces overhang: there
  // the plan needs scaffold.
  for (const std::string mode : {"heightmap", "occupancy"}) {
    const std::string out = dir / mode;
    const auto run = testing::RunCli({"run",
                                      data + "/im0.png",
                                      data + "/im1.png",
                                      "--rig",
                                      data + "/calib.txt",
                                      "--rectified",
                                      "--mode",
                                      mode,
                                      "--max-cubes",
                                      "3000",
                                      "-o",
                                      out,
                                      "--quiet"});
    ASSERT_EQ(run.exit_code, 0) << run.err;
    auto stages = CheckRunJson(out);
    EXPECT_EQ(stages["rectify"]["status"], "skipped");
    // No table under the scene: the plane the pair shows best (Teddy's
    // background, about 1.7 m away and 29 degrees from the optical axis)
    // stands for it, within the 45 degrees a table may be tilted; what
    // stands in front of it are the objects, and the chain goes on to the
    // cubes of what the largest plane holds.
    const nlohmann::json objects =
        nlohmann::json::parse(std::ifstream(out + "/objects.json"));
    EXPECT_EQ(objects["table"]["method"], "pair");
    EXPECT_LE(objects["table"]["tilt_deg"].get<double>(), 45);
    EXPECT_NEAR(objects["table"]["distance_mm"].get<double>(), 1735, 50);
    EXPECT_NE(stages["objects"]["status"], "skipped");
    EXPECT_EQ(stages["scene"]["status"], "ok");
    EXPECT_EQ(stages["cubes"]["status"], "ok");
    EXPECT_LE(stages["cubes"]["summary"]["cubes"].get<int>(), 3000);
    EXPECT_EQ(stages["assemble"]["status"], "ok");
    if (mode == "occupancy") {
      EXPECT_GT(stages["assemble"]["summary"]["scaffold"].get<int>(), 0);
    }
    CheckPlan(out);
  }
}

TEST(CliRun, BadInputGivesOneLineAndNoOutput) {
  testing::TempDir dir;
  ASSERT_TRUE(testing::SynthStage(dir / "stage", 320, 240));
  std::ofstream(dir / "junk.yaml") << "not: [a rig\n";
  const std::string l = dir / "stage/left.png", r = dir / "stage/right.png";
  testing::ExpectRejected(
      "run",
      {{{l, r, "--rig", dir / "junk.yaml"}, 3, "junk.yaml"},
       {{l, dir / "missing.png", "--rig", dir / "stage/rig.yaml"},
        3,
        "missing.png"},
       {{l, r, "--rig", dir / "stage/rig.yaml", "--stage-distance-mm", "-5"},
        2,
        "stage-distance-mm"},
       {{l, r, "--rig", dir / "stage/rig.yaml", "--cube-mm", "0"},
        2,
        "cube_mm"}},
      {"-o", dir / "run", "--quiet"},
      {dir / "run"});
}

}  // namespace
}  // namespace stereocell

#include "apps/stereocell/cmd_cubes.h"

#include "stereocell/core/error.h"
#include "stereocell/cubes/assembly.h"
#include "stereocell/cubes/cube_model.h"
#include "stereocell/cubes/plan_check.h"
#include "stereocell/cubes/repair.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/json_file.h"
#include "stereocell/io/point_cloud_file.h"
#include "stereocell/pipeline/artifacts.h"

#include "apps/stereocell/cli_common.h"
#include <cstdio>
#include <memory>
#include <sstream>

namespace stereocell::cli {

void AddRepairFlags(CLI::App* cmd, cubes::RepairOptions* o, bool* no_repair) {
  cmd->add_flag("--no-repair", *no_repair, "Keep the voxels as they are");
  cmd->add_option("--gap-neighbours",
                  o->gap_neighbours,
                  "Gap filling: join each cube to this many nearest cubes by "
                  "axis-aligned paths (0 = off)")
      ->capture_default_str();
  cmd->add_option("--gap-max-cells",
                  o->gap_max_cells,
                  "Gap filling: only neighbours this close (cubes)")
      ->capture_default_str();
  cmd->add_option("--min-part-cubes",
                  o->min_part_cubes,
                  "Remove parts of fewer cubes (0 = keep all)")
      ->capture_default_str();
  cmd->add_flag("!--no-bridges", o->bridges, "Do not join the parts");
  cmd->add_flag("!--no-support",
                o->support,
                "Add no columns under cubes the rule does not hold");
  cmd->add_option("--max-overhang",
                  o->rule.max_overhang,
                  "Cubes a cube may stand out sideways from one with support "
                  "under it (-1: the cube paper's rule, any chain)")
      ->capture_default_str();
}

cv::Vec2i ParseEntry(const std::string& text) {
  std::stringstream s(text);
  int i = 0, j = 0;
  char comma = 0;
  if (!(s >> i >> comma >> j) || comma != ',' || !s.eof()) {
    throw InvalidConfiguration("--entry '" + text +
                               "': two whole numbers i,j (a floor cell)");
  }
  return {i, j};
}

namespace {

struct CubesArgs {
  std::string cloud;
  cubes::CubeModelOptions model;
  std::string mode = "heightmap";
  cubes::RepairOptions repair;
  bool no_repair = false;
  std::string out = "cubes.json";
  CommonFlags common;
};

void RunCubes(const CubesArgs& args) {
  ApplyCommonFlags(args.common);
  cubes::CubeModelOptions o = args.model;
  o.mode = args.mode == "occupancy" ? cubes::CubeMode::kOccupancy
                                    : cubes::CubeMode::kHeightmap;
  std::string error;
  if (!o.Check(&error) || !args.repair.Check(&error)) {
    throw InvalidConfiguration(error);
  }
  io::OutputSet outputs({args.cloud});
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);
  std::size_t dropped = 0;
  const PointSet cloud = io::ReadPointSet(args.cloud, &dropped);
  cubes::CubeSummary voxels;
  cubes::RepairSummary repair;
  cubes::CubeModel model;
  try {
    model = cubes::BuildCubeModel(cloud, o, &voxels);
    if (!args.no_repair) {
      model = cubes::RepairCubeModel(model, args.repair, &repair);
    }
  } catch (const InvalidInput& e) {
    throw InvalidInput("'" + args.cloud + "': " + e.what());
  }
  const cubes::CubeFidelity fidelity = cubes::MeasureFidelity(model, cloud);
  nlohmann::json j = pipeline::CubesJson(
      model, args.mode, voxels, repair, fidelity, args.repair.rule);
  j["source"] = args.cloud;
  pipeline::WriteCubeFiles(&outputs, args.out, model, j);
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs,
              args.common.json_path,
              {{"cubes", model.cubes.size()},
               {"repair", j["repair"]},
               {"fidelity", j["fidelity"]}});
  }
  CommitAndReport(&outputs);
  char line[400];
  std::snprintf(
      line,
      sizeof line,
      "%zu cubes of %.1f mm (%d x %d x %d); repair added %d (gaps %d, "
      "bridges %d, support %d) and removed %d in specks; %.1f %% of the "
      "%zu points above the table inside a cube, Chamfer %.2f mm",
      model.cubes.size(),
      model.cube_mm,
      model.dims[0],
      model.dims[1],
      model.dims[2],
      repair.CubesAdded(),
      repair.gap_cubes,
      repair.bridge_cubes,
      repair.support_cubes,
      repair.speck_cubes_removed,
      100 * fidelity.points_inside_share,
      fidelity.points,
      fidelity.chamfer_mm);
  Say(args.common, line);
}

struct AssembleArgs {
  std::string cubes;
  std::string out = "plan.json";
  std::string entry;  // i,j
  cubes::AssemblyOptions options;
  bool max_overhang_given = false;
  bool check = false;
  CommonFlags common;
};

void RunAssemble(AssembleArgs args) {
  ApplyCommonFlags(args.common);
  cubes::AssemblyOptions& o = args.options;
  if (!args.entry.empty()) {
    o.entry = ParseEntry(args.entry);
    o.entry_given = true;
  }
  std::string error;
  if (!o.Check(&error)) throw InvalidConfiguration(error);
  io::OutputSet outputs({args.cubes});
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);
  const nlohmann::json j = io::ReadJsonFile(args.cubes);
  const cubes::CubeModel model = cubes::CubeModelFromJson(j, args.cubes);
  // The finished model keeps the rule it was repaired with.
  if (!args.max_overhang_given && j.contains("repair") &&
      j["repair"].contains("max_overhang")) {
    o.final_rule.max_overhang = j["repair"]["max_overhang"].get<int>();
  }
  o.quiet = args.common.quiet;
  cubes::AssemblyPlan plan;
  try {
    plan = cubes::PlanAssembly(model, o);
  } catch (const InvalidInput& e) {
    throw InvalidInput("'" + args.cubes + "': " + e.what());
  }
  std::string checked;
  if (args.check) {
    checked = cubes::CheckAssemblyPlan(model, plan, o);
    if (!checked.empty()) {
      STEREOCELL_CHECK(checked.empty())
          << "the plan breaks an invariant: " << checked;
    }
  }
  pipeline::WritePlanFiles(&outputs, args.out, model, plan);
  const cubes::AssemblyStats& s = plan.stats;
  if (!args.common.json_path.empty()) {
    nlohmann::json stats = cubes::AssemblyStatsJson(s);
    stats["checked"] = args.check;
    WriteJson(&outputs, args.common.json_path, stats);
  }
  CommitAndReport(&outputs);
  char line[400];
  std::snprintf(line,
                sizeof line,
                "placed %d of %d cubes (%d scaffold, %d left), %lld moves, "
                "%d steps, at most %d moving; planned in %.2f s%s",
                s.placed,
                s.total,
                s.scaffold,
                s.scaffold_left,
                s.moves,
                s.makespan_steps,
                s.max_moving,
                s.plan_s,
                args.check ? "; every invariant checked at every step" : "");
  Say(args.common, line);
}

}  // namespace

void SetupCubes(CLI::App* app) {
  auto args = std::make_shared<CubesArgs>();
  CLI::App* cmd = app->add_subcommand(
      "cubes",
      "The cube model of a cleaned cloud in the table frame, repaired -> "
      "cubes.json, .xyz (centres), .ply/.obj (mesh), .png");
  cmd->add_option("cloud",
                  args->cloud,
                  "Cloud in the table frame ('stereocell clean' output)")
      ->required();
  cmd->add_option("--cube-mm", args->model.cube_mm, "Cube edge")
      ->capture_default_str();
  cmd->add_option("--mode",
                  args->mode,
                  "heightmap: each column filled from the table to the top "
                  "seen; occupancy: only the cells the points fall in")
      ->check(CLI::IsMember({"heightmap", "occupancy"}))
      ->capture_default_str();
  cmd->add_flag("--fill",
                args->model.fill_interior,
                "Occupancy mode: fill the cells the surfaces close in");
  cmd->add_option("--max-cubes",
                  args->model.max_cubes,
                  "Largest cube count: the cube size grows (x1.25) until "
                  "met (0 = no limit)")
      ->capture_default_str();
  cmd->add_option("--min-points",
                  args->model.min_points,
                  "Points a cell (occupancy) or column (heightmap) needs")
      ->capture_default_str();
  AddRepairFlags(cmd, &args->repair, &args->no_repair);
  cmd->add_option(
         "-o,--out", args->out, "cubes.json; the other files go next to it")
      ->capture_default_str();
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunCubes(*args); });
}

void SetupAssemble(CLI::App* app) {
  auto args = std::make_shared<AssembleArgs>();
  CLI::App* cmd = app->add_subcommand(
      "assemble",
      "Plans how cube robots build a cube model: order, paths, timeline, "
      "scaffold -> plan.json, plan.png");
  cmd->add_option("cubes", args->cubes, "cubes.json")->required();
  cmd->add_option("-o,--out", args->out, "plan.json")->capture_default_str();
  cmd->add_option("--entry",
                  args->entry,
                  "Floor cell i,j where cubes enter (default: the middle of "
                  "the model's -j side, one cell out)");
  cmd->add_option("--release-interval",
                  args->options.release_interval,
                  "Steps between two cubes entering")
      ->capture_default_str();
  cmd->add_option("--build-overhang",
                  args->options.build_rule.max_overhang,
                  "While building, cubes a cube may stand out sideways from "
                  "one with support under it; beyond, scaffold")
      ->capture_default_str();
  cmd->add_option("--max-overhang",
                  args->options.final_rule.max_overhang,
                  "The finished model's rule (default: the one cubes.json was "
                  "repaired with)")
      ->each([args](const std::string&) { args->max_overhang_given = true; });
  cmd->add_flag("--check",
                args->check,
                "Replay the plan and check every invariant at every step");
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunAssemble(*args); });
}

}  // namespace stereocell::cli

#include "apps/stereocell/cmd_cubes.h"

#include "stereocell/core/error.h"
#include "stereocell/cubes/cube_model.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/point_cloud_file.h"

#include "apps/stereocell/cli_common.h"
#include "apps/stereocell/stereo_input.h"
#include <cstdio>
#include <memory>

namespace stereocell::cli {
namespace {

struct CubesArgs {
  std::string cloud;
  double cube_mm = 10;
  std::string mode = "heightmap";
  int max_cubes = 0;
  int min_points = 1;
  std::string out = "cubes.json";
  CommonFlags common;
};

void RunCubes(const CubesArgs& args) {
  ApplyCommonFlags(args.common);
  cubes::CubeModelOptions o;
  o.cube_mm = args.cube_mm;
  o.mode = args.mode == "occupancy" ? cubes::CubeMode::kOccupancy
                                    : cubes::CubeMode::kHeightmap;
  o.max_cubes = args.max_cubes;
  o.min_points = args.min_points;
  std::string error;
  if (!o.Check(&error)) throw InvalidConfiguration(error);
  io::OutputSet outputs({args.cloud});
  const std::string xyz = WithExtension(args.out, ".xyz");
  outputs.Add(args.out);
  outputs.Add(xyz);
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);
  std::size_t dropped = 0;
  const PointSet cloud = io::ReadPointSet(args.cloud, &dropped);
  cubes::CubeSummary summary;
  cubes::CubeModel model;
  try {
    model = cubes::BuildCubeModel(cloud, o, &summary);
  } catch (const InvalidInput& e) {
    throw InvalidInput("'" + args.cloud + "': " + e.what());
  }
  nlohmann::json j = cubes::CubeModelJson(model);
  j["source"] = args.cloud;
  j["mode"] = args.mode;
  j["fidelity"] = {{"points", summary.points},
                   {"points_inside_share", summary.points_inside_share},
                   {"chamfer_mm", summary.chamfer_mm},
                   {"requested_cube_mm", summary.requested_cube_mm},
                   {"coarsenings", summary.coarsenings}};
  WriteJson(&outputs, args.out, j);
  outputs.Write(xyz, [&](const std::string& t) {
    io::WritePointSet(t, cubes::CubeCentres(model), io::CloudFormat::kXyz);
  });
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs, args.common.json_path, j["fidelity"]);
  }
  CommitAndReport(&outputs);
  char line[256];
  std::snprintf(
      line,
      sizeof line,
      "%zu cubes of %.1f mm (%d x %d x %d); %.1f %% of the %zu points "
      "above the table inside a cube, Chamfer %.2f mm",
      model.cubes.size(),
      model.cube_mm,
      model.dims[0],
      model.dims[1],
      model.dims[2],
      100 * summary.points_inside_share,
      summary.points,
      summary.chamfer_mm);
  Say(args.common, line);
}

}  // namespace

void SetupCubes(CLI::App* app) {
  auto args = std::make_shared<CubesArgs>();
  CLI::App* cmd = app->add_subcommand(
      "cubes",
      "The cube model of a cleaned cloud in the table frame -> cubes.json, "
      "cubes.xyz (centres)");
  cmd->add_option("cloud",
                  args->cloud,
                  "Cloud in the table frame ('stereocell clean' output)")
      ->required();
  cmd->add_option("--cube-mm", args->cube_mm, "Cube edge")
      ->capture_default_str();
  cmd->add_option("--mode",
                  args->mode,
                  "heightmap: each column filled from the table to the top "
                  "seen; occupancy: only the cells the points fall in")
      ->check(CLI::IsMember({"heightmap", "occupancy"}))
      ->capture_default_str();
  cmd->add_option("--max-cubes",
                  args->max_cubes,
                  "Largest cube count: the cube size grows (x1.25) until "
                  "met (0 = no limit)")
      ->capture_default_str();
  cmd->add_option("--min-points",
                  args->min_points,
                  "Points a cell (occupancy) or column (heightmap) needs")
      ->capture_default_str();
  cmd->add_option("-o,--out", args->out, "cubes.json; centres go to .xyz")
      ->capture_default_str();
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunCubes(*args); });
}

}  // namespace stereocell::cli

#include "apps/stereocell/cmd_scene.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/json_file.h"
#include "stereocell/objects/table_plane.h"
#include "stereocell/pipeline/artifacts.h"
#include "stereocell/scene/stage_model.h"

#include "apps/stereocell/cli_common.h"
#include <cstdio>
#include <memory>

namespace stereocell::cli {
namespace {

struct SceneArgs {
  std::string objects;
  std::string out = "scene";
  std::string robot_from_table;
  std::string table;
  double spacing_mm = 2;
  double clearance_mm = 10;
  CommonFlags common;
};

void RunScene(const SceneArgs& args) {
  ApplyCommonFlags(args.common);
  if (!(args.spacing_mm > 0) || !(args.clearance_mm >= 0)) {
    throw InvalidConfiguration(
        "--spacing-mm must be > 0 and --clearance-mm >= 0");
  }
  std::vector<std::string> inputs = {args.objects};
  if (!args.robot_from_table.empty()) inputs.push_back(args.robot_from_table);
  if (!args.table.empty()) inputs.push_back(args.table);
  io::OutputSet outputs(inputs);
  const std::string dir = args.out;
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);
  nlohmann::json objects = io::ReadJsonFile(args.objects);
  if (!args.table.empty()) {
    const objects::TablePlane table =
        objects::ReadTableFile(args.table, nullptr);
    objects = scene::ReframeObjects(objects,
                                    table.frame->first,
                                    table.frame->second,
                                    table.plane.normal,
                                    table.plane.offset_mm,
                                    args.objects);
  }
  cv::Matx44d robot = cv::Matx44d::eye();
  const bool in_robot = !args.robot_from_table.empty();
  if (in_robot) robot = scene::ReadRigidTransform(args.robot_from_table);
  const pipeline::SceneCounts counts =
      pipeline::WriteSceneFiles(&outputs,
                                dir,
                                objects,
                                args.objects,
                                robot,
                                in_robot,
                                args.spacing_mm,
                                args.clearance_mm);
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs,
              args.common.json_path,
              {{"objects", counts.objects},
               {"mesh_triangles", counts.mesh_triangles},
               {"points", counts.points}});
  }
  CommitAndReport(&outputs);
  char line[200];
  std::snprintf(line,
                sizeof line,
                "stage model: %zu objects, %zu triangles, %zu points; picks "
                "in the %s frame",
                counts.objects,
                counts.mesh_triangles,
                counts.points,
                in_robot ? "robot" : "table");
  Say(args.common, line);
}

}  // namespace

void SetupScene(CLI::App* app) {
  auto args = std::make_shared<SceneArgs>();
  CLI::App* cmd = app->add_subcommand(
      "scene",
      "The stage model from 'stereocell objects' output -> scene.json, "
      "stage.ply (solids), stage.xyz, pick.json, stage_top.png");
  cmd->add_option("objects", args->objects, "objects.json")->required();
  cmd->add_option("-o,--out", args->out, "Output folder")
      ->capture_default_str();
  cmd->add_option("--robot-from-table",
                  args->robot_from_table,
                  "4x4 rigid transform (16 numbers, row by row, text or "
                  "JSON): picks in the robot's base frame");
  cmd->add_option("--table",
                  args->table,
                  "The table registered with 'stereocell table' "
                  "(table.yaml): the model, its heights and the picks in "
                  "its board's frame (robot_from_table then starts there)");
  cmd->add_option(
         "--spacing-mm", args->spacing_mm, "Point spacing of stage.xyz")
      ->capture_default_str();
  cmd->add_option("--clearance-mm",
                  args->clearance_mm,
                  "Gripper clearance on each side of an object")
      ->capture_default_str();
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunScene(*args); });
}

}  // namespace stereocell::cli

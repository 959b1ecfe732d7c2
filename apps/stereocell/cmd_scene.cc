#include "apps/stereocell/cmd_scene.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/mesh_file.h"
#include "stereocell/io/point_cloud_file.h"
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
  io::OutputSet outputs(inputs);
  const std::string dir = args.out;
  for (const char* name :
       {"scene.json", "stage.ply", "stage.xyz", "pick.json", "stage_top.png"}) {
    outputs.Add(dir + "/" + name);
  }
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);
  nlohmann::json objects;
  try {
    objects = nlohmann::json::parse(io::ReadFile(args.objects));
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInput("'" + args.objects + "': not JSON (" + e.what() + ")");
  }
  const scene::StageScene stage =
      scene::SceneFromObjectsJson(objects, args.objects);
  cv::Matx44d robot = cv::Matx44d::eye();
  const bool in_robot = !args.robot_from_table.empty();
  if (in_robot) robot = scene::ReadRigidTransform(args.robot_from_table);

  const TriangleMesh mesh = scene::StageMesh(stage);
  outputs.Write(dir + "/stage.ply",
                [&](const std::string& t) { io::WriteMeshPly(t, mesh); });
  const PointSet points = scene::StagePoints(stage, args.spacing_mm);
  outputs.Write(dir + "/stage.xyz", [&](const std::string& t) {
    io::WritePointSet(t, points, io::CloudFormat::kXyz);
  });
  const nlohmann::json picks = scene::PickList(stage, robot, args.clearance_mm);
  nlohmann::json robot_json = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    robot_json.push_back({robot(r, 0), robot(r, 1), robot(r, 2), robot(r, 3)});
  }
  WriteJson(&outputs,
            dir + "/pick.json",
            {{"frame", in_robot ? "robot" : "table"},
             {"robot_from_table", robot_json},
             {"units", "mm"},
             {"picks", picks}});
  outputs.Write(dir + "/stage_top.png", [&](const std::string& t) {
    io::WriteImage(t, scene::TopViewPicture(stage));
  });
  nlohmann::json scene_json = {
      {"units", "mm"},
      {"objects_file", args.objects},
      {"frames",
       {{"table",
         "z up, origin on the table under the left camera centre, "
         "x along the camera's x"},
        {"camera", objects.value("frames", nlohmann::json::object())}}},
      {"table_plane", stage.table_plane},
      {"stage_distance_mm", stage.stage_distance_mm},
      {"objects", objects.at("objects")},
      {"files",
       {{"mesh", dir + "/stage.ply"},
        {"points", dir + "/stage.xyz"},
        {"picks", dir + "/pick.json"},
        {"top_view", dir + "/stage_top.png"}}}};
  WriteJson(&outputs, dir + "/scene.json", scene_json);
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs,
              args.common.json_path,
              {{"objects", stage.objects.size()},
               {"mesh_triangles", mesh.faces.size()},
               {"points", points.size()}});
  }
  CommitAndReport(&outputs);
  char line[200];
  std::snprintf(line,
                sizeof line,
                "stage model: %zu objects, %zu triangles, %zu points; picks "
                "in the %s frame",
                stage.objects.size(),
                mesh.faces.size(),
                points.size(),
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

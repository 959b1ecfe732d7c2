#include "stereocell/pipeline/artifacts.h"

#include "stereocell/core/error.h"
#include "stereocell/cubes/cube_mesh.h"
#include "stereocell/cubes/cube_picture.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/mesh_file.h"
#include "stereocell/io/point_cloud_file.h"
#include "stereocell/scene/stage_model.h"

#include <fstream>
#include <map>
#include <tuple>

namespace stereocell::pipeline {

std::string WithExtension(const std::string& path, const std::string& ext) {
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) {
    return path + ext;
  }
  return path.substr(0, dot) + ext;
}

void WriteJsonFile(io::OutputSet* outputs,
                   const std::string& path,
                   const nlohmann::json& j,
                   int indent) {
  outputs->Write(path, [&](const std::string& t) {
    std::ofstream out(t);
    out << j.dump(indent) << "\n";
    if (!out) throw IoError("cannot write '" + path + "'");
  });
}

nlohmann::json CubesJson(const cubes::CubeModel& model,
                         const std::string& mode,
                         const cubes::CubeSummary& voxels,
                         const cubes::RepairSummary& repair,
                         const cubes::CubeFidelity& fidelity,
                         const cubes::SupportRule& rule) {
  nlohmann::json j = cubes::CubeModelJson(model);
  j["mode"] = mode;
  j["repair"] = cubes::RepairSummaryJson(repair);
  j["repair"]["max_overhang"] = rule.max_overhang;
  j["fidelity"] = {{"points", fidelity.points},
                   {"points_inside_share", fidelity.points_inside_share},
                   {"chamfer_mm", fidelity.chamfer_mm},
                   {"cubes_added_by_repair", repair.CubesAdded()},
                   {"requested_cube_mm", voxels.requested_cube_mm},
                   {"coarsenings", voxels.coarsenings},
                   {"interior_cubes", voxels.interior_cubes}};
  return j;
}

std::vector<std::string> CubeFilePaths(const std::string& json_path) {
  return {json_path,
          WithExtension(json_path, ".xyz"),
          WithExtension(json_path, ".ply"),
          WithExtension(json_path, ".obj"),
          WithExtension(json_path, ".png")};
}

void WriteCubeFiles(io::OutputSet* outputs,
                    const std::string& json_path,
                    const cubes::CubeModel& model,
                    const nlohmann::json& j) {
  if (outputs == nullptr) return;
  const auto paths = CubeFilePaths(json_path);
  for (const auto& p : paths) outputs->Add(p);
  WriteJsonFile(outputs, paths[0], j, -1);
  outputs->Write(paths[1], [&](const std::string& t) {
    io::WritePointSet(t, cubes::CubeCentres(model), io::CloudFormat::kXyz);
  });
  const TriangleMesh mesh = cubes::CubeMesh(model);
  outputs->Write(paths[2],
                 [&](const std::string& t) { io::WriteMeshPly(t, mesh); });
  outputs->Write(paths[3],
                 [&](const std::string& t) { io::WriteMeshObj(t, mesh); });
  outputs->Write(paths[4], [&](const std::string& t) {
    io::WriteImage(t, cubes::DrawCubes(model));
  });
}

std::vector<std::string> PlanFilePaths(const std::string& json_path) {
  return {json_path, WithExtension(json_path, ".png")};
}

void WritePlanFiles(io::OutputSet* outputs,
                    const std::string& json_path,
                    const cubes::CubeModel& model,
                    const cubes::AssemblyPlan& plan) {
  if (outputs == nullptr) return;
  const auto paths = PlanFilePaths(json_path);
  for (const auto& p : paths) outputs->Add(p);
  WriteJsonFile(outputs, paths[0], cubes::AssemblyPlanJson(model, plan), -1);
  // The structure with its scaffold, coloured by when each cube is placed.
  cubes::CubeModel shown = model;
  shown.cubes.clear();
  std::vector<cv::Vec3b> colours;
  const double n = std::max<std::size_t>(1, plan.trips.size());
  int index = 0;
  for (const auto& t : plan.trips) {
    if (t.removal) continue;
    shown.cubes.push_back(t.target);
    const double f = index++ / n;
    colours.push_back(t.scaffold
                          ? cv::Vec3b(170, 170, 170)
                          : cv::Vec3b(static_cast<uchar>(40 + 215 * f),
                                      80,
                                      static_cast<uchar>(255 - 215 * f)));
    for (int a = 0; a < 3; ++a) {
      shown.dims[a] = std::max(shown.dims[a], t.target[a] + 1);
    }
  }
  outputs->Write(paths[1], [&](const std::string& t) {
    io::WriteImage(t, cubes::DrawCubes(shown, 1000, colours));
  });
}

std::vector<std::string> SceneFilePaths(const std::string& dir) {
  std::vector<std::string> paths;
  for (const char* name :
       {"scene.json", "stage.ply", "stage.xyz", "pick.json", "stage_top.png"}) {
    paths.push_back(dir + "/" + name);
  }
  return paths;
}

SceneCounts WriteSceneFiles(io::OutputSet* outputs,
                            const std::string& dir,
                            const nlohmann::json& objects,
                            const std::string& objects_name,
                            const cv::Matx44d& robot,
                            bool in_robot,
                            double spacing_mm,
                            double clearance_mm) {
  const scene::StageScene stage =
      scene::SceneFromObjectsJson(objects, objects_name);
  const TriangleMesh mesh = scene::StageMesh(stage);
  const PointSet points = scene::StagePoints(stage, spacing_mm);
  const nlohmann::json picks =
      scene::PickFile(stage, robot, in_robot, clearance_mm);
  const SceneCounts counts{
      stage.objects.size(), mesh.faces.size(), points.size()};
  if (outputs == nullptr) return counts;
  for (const auto& p : SceneFilePaths(dir)) outputs->Add(p);
  outputs->Write(dir + "/stage.ply",
                 [&](const std::string& t) { io::WriteMeshPly(t, mesh); });
  outputs->Write(dir + "/stage.xyz", [&](const std::string& t) {
    io::WritePointSet(t, points, io::CloudFormat::kXyz);
  });
  WriteJsonFile(outputs, dir + "/pick.json", picks);
  outputs->Write(dir + "/stage_top.png", [&](const std::string& t) {
    io::WriteImage(t, scene::TopViewPicture(stage));
  });
  const nlohmann::json scene_json = {
      {"units", "mm"},
      {"objects_file", objects_name},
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
  WriteJsonFile(outputs, dir + "/scene.json", scene_json);
  return counts;
}

}  // namespace stereocell::pipeline

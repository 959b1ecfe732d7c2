// The files the cube and assembly stages write, shared by `stereocell
// cubes`, `stereocell assemble`, `stereocell run` and the demo: every
// output goes through an io::OutputSet, so that a failed run leaves none.
#pragma once

#include "stereocell/cubes/assembly.h"
#include "stereocell/cubes/cube_model.h"
#include "stereocell/cubes/repair.h"
#include "stereocell/io/file_util.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace stereocell::pipeline {

// Writes `j` to the registered `path`, indented by `indent` (-1: one
// line, for the large cube and plan files).
void WriteJsonFile(io::OutputSet* outputs,
                   const std::string& path,
                   const nlohmann::json& j,
                   int indent = 2);

// cubes.json: the model, its mode, the repair counts and its support
// rule (max_overhang, which `assemble` keeps to), and the fidelity.
nlohmann::json CubesJson(const cubes::CubeModel& model,
                         const std::string& mode,
                         const cubes::CubeSummary& voxels,
                         const cubes::RepairSummary& repair,
                         const cubes::CubeFidelity& fidelity,
                         const cubes::SupportRule& rule);

// The cube files next to `json_path` (x.json): x.json, x.xyz (centres),
// x.ply and x.obj (the framed mesh), x.png (a picture). Registers them in
// `outputs` (nothing is written when it is null; the same for the plan
// and scene files).
std::vector<std::string> CubeFilePaths(const std::string& json_path);
void WriteCubeFiles(io::OutputSet* outputs,
                    const std::string& json_path,
                    const cubes::CubeModel& model,
                    const nlohmann::json& j);

// plan.json and plan.png (the cubes coloured by placement order, blue
// first to red last; scaffold grey).
std::vector<std::string> PlanFilePaths(const std::string& json_path);
void WritePlanFiles(io::OutputSet* outputs,
                    const std::string& json_path,
                    const cubes::CubeModel& model,
                    const cubes::AssemblyPlan& plan);

// The stage model's files in `dir`: scene.json, stage.ply (solids),
// stage.xyz (surface points every spacing_mm), pick.json (through
// robot_from_table) and stage_top.png. `objects_name` names the
// objects.json in messages and in scene.json.
struct SceneCounts {
  std::size_t objects = 0, mesh_triangles = 0, points = 0;
};
std::vector<std::string> SceneFilePaths(const std::string& dir);
SceneCounts WriteSceneFiles(io::OutputSet* outputs,
                            const std::string& dir,
                            const nlohmann::json& objects,
                            const std::string& objects_name,
                            const cv::Matx44d& robot_from_table,
                            bool in_robot,
                            double spacing_mm,
                            double clearance_mm);

// `path` with its extension replaced by (or, without one, followed by) ext.
std::string WithExtension(const std::string& path, const std::string& ext);

}  // namespace stereocell::pipeline

// The whole chain in one process: rectify -> disparity -> cloud -> clean ->
// objects -> scene -> cubes -> assemble, each stage fed by the one before
// in memory (no intermediate is read back), every artifact written into
// one folder with run.json: each stage's status, summary, time and files.
//
// A stage that finds nothing (no table, no objects, nothing above the
// table) says so in run.json and the chain goes on with what is left.
#pragma once

#include "stereocell/cloud/clean.h"
#include "stereocell/core/stereo_rig.h"
#include "stereocell/cubes/assembly.h"
#include "stereocell/cubes/cube_model.h"
#include "stereocell/cubes/repair.h"
#include "stereocell/io/file_util.h"
#include "stereocell/objects/stage_pipeline.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

namespace stereocell::pipeline {

struct ChainOptions {
  bool rectified = false;  // the pair is rectified already
  // The objects' options carry the stage distance, the table plane, the
  // largest height and the matcher (its range follows the stage).
  objects::StagePipelineOptions objects;
  cloud::CleanOptions clean = DefaultClean();
  cubes::CubeModelOptions cubes;
  cubes::RepairOptions repair;
  bool repair_enabled = true;
  cubes::AssemblyOptions assembly;
  bool quiet = true;
  bool Check(std::string* error) const;

  // Voxels of 2 mm, statistical outliers (20 neighbours, 2 sigma), the
  // table plane and the table frame.
  static cloud::CleanOptions DefaultClean();
};

struct StageReport {
  std::string name;
  std::string status = "ok";  // ok, empty (found nothing), skipped
  std::string note;           // why, when not ok
  double ms = 0;
  nlohmann::json summary = nlohmann::json::object();
  std::vector<std::string> outputs;
};

struct ChainResult {  // NOLINT(bugprone-exception-escape): json members
  std::vector<StageReport> stages;
  double total_ms = 0;
  // What later steps (the demo's scores) need, empty where a stage found
  // nothing.
  cv::Mat disparity;       // left rectified, NaN unmeasured
  nlohmann::json objects;  // objects.json
  std::optional<cubes::CubeModel> cubes;
  std::optional<cubes::AssemblyStats> plan_stats;
  nlohmann::json RunJson() const;
};

// Runs the chain on a pair (`left_name` names it in messages) and writes
// into `dir` through `outputs`, which the caller commits (null: nothing
// is written, for the benchmark). Throws only for
// bad input (an unreadable rig, a range that misses the image) and bad
// options; a stage that finds nothing is reported instead.
ChainResult RunChain(const cv::Mat& left,
                     const cv::Mat& right,
                     const StereoRig& rig,
                     const ChainOptions& options,
                     const std::string& dir,
                     io::OutputSet* outputs,
                     const std::string& left_name);

}  // namespace stereocell::pipeline

#include "apps/stereocell/cmd_run.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/rig_file.h"
#include "stereocell/pipeline/artifacts.h"
#include "stereocell/pipeline/chain.h"
#include "stereocell/rectify/rectification.h"

#include "apps/stereocell/cli_common.h"
#include "apps/stereocell/cmd_cubes.h"
#include "apps/stereocell/stereo_input.h"
#include <cstdio>
#include <memory>

namespace stereocell::cli {
namespace {

struct RunArgs {
  std::string left, right, rig;
  std::string out = "out/run";
  bool rectified = false;
  StageFlags stage;
  MatcherFlags matcher;
  double cube_mm = 10;
  std::string mode = "heightmap";
  int max_cubes = 20000;
  cubes::RepairOptions repair;
  bool no_repair = false;
  int build_overhang = 2;
  int release_interval = 1;
  std::string entry;
  CommonFlags common;
};

void RunRun(const RunArgs& args) {
  ApplyCommonFlags(args.common);
  pipeline::ChainOptions o;
  o.rectified = args.rectified;
  const StereoRig rig = io::ReadAnyRig(args.rig);
  ApplyStageFlags(
      args.stage,
      &o.objects,
      rig.has_rectification ? rig : rectify::WithRectification({}, rig));
  o.objects.matcher = ResolveMatcherSpec(args.matcher);
  o.objects.fixed_range = args.matcher.num_option != nullptr &&
                          args.matcher.num_option->count() > 0;
  o.cubes.cube_mm = args.cube_mm;
  o.cubes.mode = args.mode == "occupancy" ? cubes::CubeMode::kOccupancy
                                          : cubes::CubeMode::kHeightmap;
  o.cubes.max_cubes = args.max_cubes;
  o.repair = args.repair;
  o.repair_enabled = !args.no_repair;
  o.assembly.build_rule.max_overhang = args.build_overhang;
  o.assembly.final_rule = args.repair.rule;
  o.assembly.release_interval = args.release_interval;
  if (!args.entry.empty()) {
    o.assembly.entry = ParseEntry(args.entry);
    o.assembly.entry_given = true;
  }
  o.quiet = args.common.quiet;
  std::string error;
  if (!o.Check(&error)) throw InvalidConfiguration(error);

  std::vector<std::string> inputs = {args.left, args.right, args.rig};
  if (!args.matcher.config.empty()) inputs.push_back(args.matcher.config);
  for (const std::string* f : {&args.stage.table_plane, &args.stage.table}) {
    if (!f->empty()) inputs.push_back(*f);
  }
  io::OutputSet outputs(inputs);
  const std::string run_json = args.out + "/run.json";
  outputs.Add(run_json);
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);
  // Read only: the chain rectifies (and times it).
  const StereoPair pair = ReadStereoPair(args.left, args.right, "", true);
  const pipeline::ChainResult result = pipeline::RunChain(
      pair.left, pair.right, rig, o, args.out, &outputs, args.left);
  nlohmann::json j = result.RunJson();
  j["inputs"] = {{"left", args.left}, {"right", args.right}, {"rig", args.rig}};
  WriteJson(&outputs, run_json, j);
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs, args.common.json_path, j);
  }
  CommitAndReport(&outputs);
  std::string text = "\nstage        status    ms      note\n";
  char line[512];
  for (const auto& s : result.stages) {
    std::snprintf(line,
                  sizeof line,
                  "%-12s %-8s %7.1f  %s\n",
                  s.name.c_str(),
                  s.status.c_str(),
                  s.ms,
                  s.note.c_str());
    text += line;
  }
  std::snprintf(line,
                sizeof line,
                "whole chain %.1f ms (with writing the files)\n",
                result.total_ms);
  text += line;
  Say(args.common, text);
}

}  // namespace

void SetupRun(CLI::App* app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app->add_subcommand(
      "run",
      "The whole chain: rectify, disparity, cloud, clean, objects, scene, "
      "cubes, assemble -> every artifact and run.json in one folder");
  AddPairArgs(cmd, &args->left, &args->right, &args->rig);
  cmd->add_option("-o,--out", args->out, "Output folder")
      ->capture_default_str();
  AddRectifiedFlag(cmd, &args->rectified);
  AddStageFlags(cmd, &args->stage);
  AddMatcherFlags(cmd, &args->matcher);
  cmd->add_option("--cube-mm", args->cube_mm, "Cube edge")
      ->capture_default_str();
  cmd->add_option("--mode", args->mode, "Cube model: heightmap or occupancy")
      ->check(CLI::IsMember({"heightmap", "occupancy"}))
      ->capture_default_str();
  cmd->add_option("--max-cubes",
                  args->max_cubes,
                  "Largest cube count: the cube size grows until met")
      ->capture_default_str();
  AddRepairFlags(cmd, &args->repair, &args->no_repair);
  cmd->add_option("--build-overhang",
                  args->build_overhang,
                  "While building, cubes a cube may stand out sideways; "
                  "beyond, scaffold")
      ->capture_default_str();
  cmd->add_option("--release-interval",
                  args->release_interval,
                  "Steps between two cubes entering")
      ->capture_default_str();
  cmd->add_option("--entry", args->entry, "Floor cell i,j where cubes enter");
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunRun(*args); });
}

}  // namespace stereocell::cli

#include "apps/stereocell/cmd_objects.h"

#include "stereocell/cloud/plane_fit.h"
#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/json_file.h"
#include "stereocell/io/rig_file.h"
#include "stereocell/objects/assignment.h"
#include "stereocell/objects/detection.h"
#include "stereocell/objects/score.h"
#include "stereocell/objects/stage_objects.h"
#include "stereocell/objects/stage_pipeline.h"
#include "stereocell/rectify/rectification.h"

#include "apps/stereocell/cli_common.h"
#include "apps/stereocell/cmd_eval_folder.h"
#include "apps/stereocell/stereo_input.h"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>

namespace stereocell::cli {
namespace {

struct ObjectsArgs {
  std::string left, right, rig;
  bool rectified = false;
  StageFlags stage;
  bool no_dense = false;
  MatcherFlags matcher;
  std::string out = "objects.json";
  std::string debug_dir;
  CommonFlags common;
};

void RunObjects(const ObjectsArgs& args) {
  ApplyCommonFlags(args.common);
  std::vector<std::string> inputs = {args.left, args.right, args.rig};
  if (!args.matcher.config.empty()) inputs.push_back(args.matcher.config);
  for (const std::string* f : {&args.stage.table_plane, &args.stage.table}) {
    if (!f->empty()) inputs.push_back(*f);
  }
  io::OutputSet outputs(inputs);
  const std::string left_png = WithExtension(args.out, "_left.png");
  const std::string right_png = WithExtension(args.out, "_right.png");
  outputs.Add(args.out);
  outputs.Add(left_png);
  outputs.Add(right_png);
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);

  StereoRig rig = io::ReadAnyRig(args.rig);
  if (!rig.has_rectification) rig = rectify::WithRectification({}, rig);
  const StereoPair pair =
      ReadStereoPair(args.left, args.right, args.rig, args.rectified);
  objects::StagePipelineOptions options =
      StageOptionsFromFlags(args.stage, args.matcher, rig);
  options.dense = !args.no_dense;
  options.debug = !args.debug_dir.empty();
  options.quiet = args.common.quiet;
  const objects::StagePipelineResult run =
      objects::FindStageObjects(pair.left, pair.right, rig, options, args.left);
  const objects::StageObjects& located = run.objects;
  nlohmann::json j = objects::StagePipelineJson(run, rig);
  j["left_image"] = args.left;
  j["right_image"] = args.right;
  WriteJson(&outputs, args.out, j);
  const auto [left_overlay, right_overlay] =
      objects::DrawStageOverlays(pair.left, pair.right, run);
  outputs.Write(left_png,
                [&](const std::string& t) { io::WriteImage(t, left_overlay); });
  outputs.Write(right_png, [&](const std::string& t) {
    io::WriteImage(t, right_overlay);
  });
  if (options.debug) {
    for (const auto& [side, images] : {std::pair{"left", &run.debug_left},
                                       std::pair{"right", &run.debug_right}}) {
      for (const auto& [name, image] : *images) {
        const std::string path =
            args.debug_dir + "/" + side + "_" + name + ".png";
        outputs.Add(path);
        outputs.Write(path, [&, &im = image](const std::string& t) {
          io::WriteImage(t, im);
        });
      }
    }
  }
  char line[256];
  std::snprintf(
      line,
      sizeof line,
      "%zu objects (%zu left and %zu right tops unmatched); table "
      "%.1f mm from the camera at the image centre (%s)",
      located.objects.size(),
      located.unmatched_left.size(),
      located.unmatched_right.size(),
      run.table ? run.table->distance_mm : located.reference.offset_mm,
      run.table ? ("plane of the " + run.table->method).c_str()
                : "stage distance given");
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs,
              args.common.json_path,
              {{"objects", located.objects.size()},
               {"unmatched_left", located.unmatched_left.size()},
               {"unmatched_right", located.unmatched_right.size()},
               {"objects_json", args.out},
               {"overlays", {left_png, right_png}}});
  }
  CommitAndReport(&outputs);
  Say(args.common, line);
}

struct EvalArgs {
  std::string truth, objects;
  double gate_mm = 25;
  CommonFlags common;
};

void RunEval(const EvalArgs& args) {
  ApplyCommonFlags(args.common);
  io::OutputSet outputs({args.truth, args.objects});
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);
  const nlohmann::json truth = io::ReadJsonFile(args.truth);
  const nlohmann::json found = io::ReadJsonFile(args.objects);
  const nlohmann::json e = objects::ScoreObjects(
      truth, found, args.gate_mm, args.truth, args.objects);
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs, args.common.json_path, e);
  }
  CommitAndReport(&outputs);
  char line[256];
  std::snprintf(line,
                sizeof line,
                "recall %.3f, precision %.3f, class accuracy %.3f, height "
                "error mean %.2f / max %.2f mm, centre error mean %.2f mm",
                e.at("recall").get<double>(),
                e.at("precision").get<double>(),
                e.at("class_accuracy").get<double>(),
                e.at("mean_height_error_mm").get<double>(),
                e.at("max_height_error_mm").get<double>(),
                e.at("mean_centre_error_mm").get<double>());
  Say(args.common, line);
}

}  // namespace

void SetupObjects(CLI::App* app) {
  auto args = std::make_shared<ObjectsArgs>();
  CLI::App* cmd = app->add_subcommand(
      "objects",
      "Objects on the stage seen from above: tops classified, matched left "
      "to right, heights and positions -> objects.json + overlays");
  AddPairArgs(cmd, &args->left, &args->right, &args->rig);
  AddRectifiedFlag(cmd, &args->rectified);
  AddStageFlags(cmd, &args->stage);
  cmd->add_flag("--no-dense",
                args->no_dense,
                "Shape cue only: no dense matching, no table plane "
                "(needs --stage-distance-mm)");
  AddMatcherFlags(cmd, &args->matcher);
  cmd->add_option("-o,--out",
                  args->out,
                  "objects.json; overlays go next to it as _left.png and "
                  "_right.png")
      ->capture_default_str();
  cmd->add_option("--debug-images",
                  args->debug_dir,
                  "Folder for each step's picture (meanshift, edges, "
                  "foreground, tops, Hough candidates) of both images");
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunObjects(*args); });
}

void SetupEval(CLI::App* app) {
  CLI::App* eval =
      app->add_subcommand("eval", "Score results against ground truth");
  eval->require_subcommand(1);
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = eval->add_subcommand(
      "objects",
      "objects.json against a truth.json from 'stereocell synth stage': "
      "recall, precision, class accuracy, height and centre errors");
  cmd->add_option("objects", args->objects, "objects.json")->required();
  cmd->add_option("--truth", args->truth, "truth.json")->required();
  cmd->add_option(
         "--gate-mm", args->gate_mm, "Largest top-centre distance of a match")
      ->capture_default_str();
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunEval(*args); });
  SetupEvalFolder(eval);
}

}  // namespace stereocell::cli

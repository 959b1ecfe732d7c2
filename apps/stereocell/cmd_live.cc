#include "apps/stereocell/cmd_live.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/rig_file.h"
#include "stereocell/objects/stage_pipeline.h"
#include "stereocell/rectify/rectification.h"

#include <nlohmann/json.hpp>

#include "apps/stereocell/cli_common.h"
#include "apps/stereocell/stereo_input.h"
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

namespace stereocell::cli {
// Named: this file shares a unity translation unit with other commands.
namespace live_command {

std::atomic<bool> g_stop{false};
extern "C" void StopLive(int /*signal*/) { g_stop = true; }

struct LiveArgs {
  std::string left_glob, right_glob, rig;
  bool rectified = false;
  StageFlags stage;
  bool no_dense = false;
  MatcherFlags matcher;
  std::string out = "live";
  int max_frames = 0;  // 0: every pair
  CommonFlags common;
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(
      std::ceil(q * static_cast<double>(v.size())) - 1);
  return v[std::min(k, v.size() - 1)];
}

double MsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now() - t)
      .count();
}

void RunLive(const LiveArgs& args) {
  ApplyCommonFlags(args.common);
  const std::vector<std::string> left = io::ExpandGlob(args.left_glob);
  const std::vector<std::string> right = io::ExpandGlob(args.right_glob);
  if (left.size() != right.size()) {
    throw InvalidInput("'" + args.left_glob + "' matches " +
                       std::to_string(left.size()) + " files but '" +
                       args.right_glob + "' matches " +
                       std::to_string(right.size()) +
                       ": left and right images must pair up one to one");
  }
  // The summary goes through the checks every command's outputs get (never
  // one of the inputs, a writable place), before any work.
  std::vector<std::string> inputs = left;
  inputs.insert(inputs.end(), right.begin(), right.end());
  inputs.push_back(args.rig);
  io::OutputSet outputs(inputs);
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);
  namespace fs = std::filesystem;
  if (fs::exists(args.out) && !fs::is_directory(args.out)) {
    throw InvalidInput("'" + args.out + "': -o names a file, not a folder");
  }
  StereoRig rig = io::ReadAnyRig(args.rig);
  if (!rig.has_rectification) rig = rectify::WithRectification({}, rig);
  objects::StagePipelineOptions options =
      StageOptionsFromFlags(args.stage, args.matcher, rig);
  options.dense = !args.no_dense;
  options.quiet = true;
  io::MakeDirectories(args.out);
  const std::string frames_path = args.out + "/frames.jsonl";
  const std::string scene_path = args.out + "/scene.json";
  std::ofstream frames(frames_path, std::ios::trunc);
  if (!frames) throw IoError("'" + frames_path + "': cannot be written");
  // Reused between frames: the rectification maps.
  std::unique_ptr<rectify::RectifyMaps> maps;
  if (!args.rectified) {
    maps =
        std::make_unique<rectify::RectifyMaps>(rectify::BuildRectifyMaps(rig));
  }
  g_stop = false;
  const auto previous_int = std::signal(SIGINT, StopLive);
  const auto previous_term = std::signal(SIGTERM, StopLive);
  std::vector<double> latencies;
  int failed = 0;
  const std::size_t n =
      args.max_frames > 0
          ? std::min(left.size(), static_cast<std::size_t>(args.max_frames))
          : left.size();
  for (std::size_t i = 0; i < n && !g_stop; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    nlohmann::json line = {{"frame", i}, {"source", {left[i], right[i]}}};
    nlohmann::json stages;
    try {
      StereoPair pair = ReadStereoPair(left[i], right[i], "", true);
      stages["read"] = MsSince(t0);
      if (maps) {
        const auto t = std::chrono::steady_clock::now();
        const auto rect = rectify::RectifyPair(
            *maps, pair.left, pair.right, left[i], right[i]);
        pair.left = rect.left;
        pair.right = rect.right;
        stages["rectify"] = MsSince(t);
      }
      const auto t = std::chrono::steady_clock::now();
      const objects::StagePipelineResult run = objects::FindStageObjects(
          pair.left, pair.right, rig, options, left[i]);
      stages["objects"] = MsSince(t);
      nlohmann::json scene = objects::StagePipelineJson(run, rig);
      scene["frame"] = i;
      scene["left_image"] = left[i];
      scene["right_image"] = right[i];
      nlohmann::json found = nlohmann::json::array();
      for (const auto& o : scene["objects"]) {
        found.push_back({{"class", o["class"]},
                         {"height_mm", o["height_mm"]},
                         {"centre_mm", o["centre_mm"]}});
      }
      const auto tw = std::chrono::steady_clock::now();
      io::WriteFileAtomically(scene_path, scene.dump(2) + "\n");
      stages["write"] = MsSince(tw);
      line["status"] = scene["status"];
      line["objects"] = found;
    } catch (const Error& e) {
      // One bad frame (a table that cannot be measured, a broken file)
      // does not end a live run: its line says why.
      ++failed;
      line["status"] = "error";
      line["error"] = e.what();
    }
    const double latency = MsSince(t0);
    line["latency_ms"] = latency;
    line["stages_ms"] = stages;
    latencies.push_back(latency);
    frames << line.dump() << "\n" << std::flush;
    if (!args.common.quiet) {
      std::fprintf(stderr,
                   "frame %zu: %s, %zu objects, %.0f ms\n",
                   i,
                   line["status"].get<std::string>().c_str(),
                   line.contains("objects") ? line["objects"].size() : 0,
                   latency);
    }
  }
  std::signal(SIGINT, previous_int);
  std::signal(SIGTERM, previous_term);
  const nlohmann::json summary = {
      {"frames", latencies.size()},
      {"dropped", 0},
      {"failed", failed},
      {"interrupted", g_stop.load()},
      {"median_latency_ms", Percentile(latencies, 0.5)},
      {"p95_latency_ms", Percentile(latencies, 0.95)},
      {"frames_file", frames_path},
      {"scene_file", scene_path}};
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs, args.common.json_path, summary);
  }
  CommitAndReport(&outputs);
  ReportWritten(frames_path);
  if (fs::exists(scene_path)) ReportWritten(scene_path);
  char text[256];
  std::snprintf(text,
                sizeof(text),
                "%zu frames (%d failed, 0 dropped), latency median %.0f ms, "
                "95th percentile %.0f ms",
                latencies.size(),
                failed,
                Percentile(latencies, 0.5),
                Percentile(latencies, 0.95));
  Say(args.common, text);
}

}  // namespace live_command

void SetupLive(CLI::App* app) {
  auto args = std::make_shared<live_command::LiveArgs>();
  CLI::App* cmd = app->add_subcommand(
      "live",
      "The objects on the table over a sequence of pairs -> frames.jsonl "
      "(one JSON line a frame) and the latest scene.json, rewritten "
      "atomically");
  cmd->add_option("--left",
                  args->left_glob,
                  "Left images, a quoted glob, sorted and paired in order")
      ->required();
  cmd->add_option("--right", args->right_glob, "Right images, a quoted glob")
      ->required();
  cmd->add_option("--rig",
                  args->rig,
                  "Rig: rig.yaml from 'stereocell calibrate' or a Middlebury "
                  "calib.txt")
      ->required();
  AddRectifiedFlag(cmd, &args->rectified);
  AddStageFlags(cmd, &args->stage);
  cmd->add_flag("--no-dense",
                args->no_dense,
                "Shape cue only: no dense matching, no table plane from the "
                "pair (needs --stage-distance-mm or --table)");
  AddMatcherFlags(cmd, &args->matcher);
  cmd->add_option("-o,--out", args->out, "Output folder")
      ->capture_default_str();
  cmd->add_option("--max-frames",
                  args->max_frames,
                  "Stop after this many frames (0: every pair)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { live_command::RunLive(*args); });
}

}  // namespace stereocell::cli

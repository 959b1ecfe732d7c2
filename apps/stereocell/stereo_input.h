// What the commands that match a pair share: the matcher flags (and their
// config file), reading a pair, and rectifying it with a rig.
#pragma once

#include "stereocell/cloud/plane_fit.h"
#include "stereocell/core/stereo_rig.h"
#include "stereocell/objects/stage_pipeline.h"
#include "stereocell/pipeline/artifacts.h"
#include "stereocell/stereo/matcher.h"

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace stereocell::cli {

struct MatcherFlags {
  std::string matcher = "sgm";
  std::string config;  // --matcher-config
  int num_disparities = 128;
  int min_disparity = 0;
  bool wls = false;
  // Set by AddMatcherFlags: which flags the user gave.
  CLI::Option* matcher_option = nullptr;
  CLI::Option* num_option = nullptr;
  CLI::Option* min_option = nullptr;
  CLI::Option* wls_option = nullptr;
};

// Adds --matcher, --num-disparities, --min-disparity, --matcher-config and
// --wls to `command`.
void AddMatcherFlags(CLI::App* command, MatcherFlags* flags);

// The matcher spec: the config file (if any), then the flags given on the
// command line on top.
stereo::MatcherSpec ResolveMatcherSpec(const MatcherFlags& flags);

struct StereoPair {
  cv::Mat left, right;  // 8-bit grey or BGR, rectified when rectified_by
  bool rectified_by_rig = false;
  double f_px = 0, baseline_mm = 0;  // when a rig was given
};

// The positional left and right images and the required --rig of the
// commands that take a pair.
void AddPairArgs(CLI::App* command,
                 std::string* left,
                 std::string* right,
                 std::string* rig);

// Adds --rectified, one meaning in every command: the pair is already
// rectified (by 'stereocell rectify', or Middlebury's), so --rig gives
// only the geometry and nothing is remapped.
void AddRectifiedFlag(CLI::App* command, bool* rectified);

// Reads the pair (same size and type, 16-bit scaled to 8, BGRA to BGR);
// with `rig_path`, rectifies it unless `already_rectified`. `right_path`
// may be empty: then only the left image is read.
StereoPair ReadStereoPair(const std::string& left_path,
                          const std::string& right_path,
                          const std::string& rig_path,
                          bool already_rectified);

// The table plane from a JSON file: `table_plane` {normal, offset_mm} as
// `stereocell clean --json` (with --frame camera) and objects.json write
// it, or those two keys at the top level; left rectified frame.
cloud::Plane ReadTablePlane(const std::string& path);

// --stage-distance-mm, --table-plane and --max-height-mm, shared by the
// objects and run commands.
struct StageFlags {
  double stage_distance_mm = 0;
  double max_height_mm = 450;
  std::string table_plane;  // JSON with the plane
  std::string table;        // table.yaml from 'stereocell table'
};
void AddStageFlags(CLI::App* command, StageFlags* flags);
// Checks the flags and sets them (the plane read from its file) in
// `options`.
void ApplyStageFlags(const StageFlags& flags,
                     objects::StagePipelineOptions* options,
                     const StereoRig& rectified_rig);

// The objects stage's options from its command-line flags: the stage
// flags (ApplyStageFlags), the matcher, and a fixed disparity range when
// --num-disparities was given. Shared by objects, live and eval folder.
objects::StagePipelineOptions StageOptionsFromFlags(
    const StageFlags& stage,
    const MatcherFlags& matcher,
    const StereoRig& rectified_rig);

using pipeline::WithExtension;

}  // namespace stereocell::cli

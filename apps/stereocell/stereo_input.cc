#include "apps/stereocell/stereo_input.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/json_file.h"
#include "stereocell/io/rig_file.h"
#include "stereocell/rectify/rectification.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace stereocell::cli {

void AddMatcherFlags(CLI::App* cmd, MatcherFlags* flags) {
  flags->matcher_option =
      cmd->add_option("--matcher", flags->matcher, "Matcher name")
          ->capture_default_str()
          ->check(CLI::IsMember(stereo::MatcherNames()));
  flags->num_option = cmd->add_option("--num-disparities",
                                      flags->num_disparities,
                                      "Disparities searched (OpenCV "
                                      "matchers: a multiple of 16)")
                          ->capture_default_str()
                          ->check(CLI::Range(1, 1024));
  flags->min_option = cmd->add_option("--min-disparity",
                                      flags->min_disparity,
                                      "Smallest disparity searched")
                          ->capture_default_str();
  cmd->add_option("--matcher-config",
                  flags->config,
                  "Matcher settings saved as JSON (flags given here win)");
  flags->wls_option = cmd->add_flag(
      "--wls", flags->wls, "OpenCV matchers: WLS post-filter (opencv-contrib)");
}

stereo::MatcherSpec ResolveMatcherSpec(const MatcherFlags& flags) {
  stereo::MatcherSpec spec;
  const bool file = !flags.config.empty();
  if (file) spec = stereo::ReadMatcherConfig(flags.config);
  auto given = [](const CLI::Option* o) { return o != nullptr && o->count(); };
  if (!file || given(flags.matcher_option)) spec.name = flags.matcher;
  if (!file || given(flags.num_option)) {
    spec.range.num_disparities = flags.num_disparities;
  }
  if (!file || given(flags.min_option)) {
    spec.range.min_disparity = flags.min_disparity;
  }
  if (given(flags.wls_option)) spec.wls = flags.wls;
  return spec;
}

void AddPairArgs(CLI::App* cmd,
                 std::string* left,
                 std::string* right,
                 std::string* rig) {
  cmd->add_option("left", *left, "Left image")->required();
  cmd->add_option("right", *right, "Right image")->required();
  cmd->add_option("--rig",
                  *rig,
                  "Rig: rig.yaml from 'stereocell calibrate' or a Middlebury "
                  "calib.txt")
      ->required();
}

objects::StagePipelineOptions StageOptionsFromFlags(
    const StageFlags& stage,
    const MatcherFlags& matcher,
    const StereoRig& rectified_rig) {
  objects::StagePipelineOptions options;
  ApplyStageFlags(stage, &options, rectified_rig);
  options.matcher = ResolveMatcherSpec(matcher);
  options.fixed_range =
      matcher.num_option != nullptr && matcher.num_option->count() > 0;
  return options;
}

void AddRectifiedFlag(CLI::App* cmd, bool* rectified) {
  cmd->add_flag("--rectified",
                *rectified,
                "The images are already rectified (by 'stereocell rectify', "
                "or Middlebury's): --rig gives only the geometry");
}

StereoPair ReadStereoPair(const std::string& left_path,
                          const std::string& right_path,
                          const std::string& rig_path,
                          bool already_rectified) {
  StereoPair pair;
  pair.left = io::ReadImage(left_path, io::ImageMode::kUnchanged);
  if (!right_path.empty()) {
    pair.right = io::ReadImage(right_path, io::ImageMode::kUnchanged);
    if (pair.left.type() != pair.right.type()) {
      throw InvalidInput("'" + left_path + "' and '" + right_path +
                         "' have different pixel formats (channels or depth)");
    }
    if (pair.left.size() != pair.right.size()) {
      throw InvalidInput(
          "'" + left_path + "' is " + std::to_string(pair.left.cols) + "x" +
          std::to_string(pair.left.rows) + " but '" + right_path + "' is " +
          std::to_string(pair.right.cols) + "x" +
          std::to_string(pair.right.rows));
    }
  }
  if (!rig_path.empty()) {
    StereoRig rig = io::ReadAnyRig(rig_path);
    if (!rig.has_rectification) rig = rectify::WithRectification({}, rig);
    pair.f_px = rig.rectification.f_px();
    pair.baseline_mm = rig.rectification.baseline_mm();
    if (!already_rectified) {
      const cv::Mat right_or_left = pair.right.empty() ? pair.left : pair.right;
      rectify::CheckPairSize(rig.image_size,
                             pair.left,
                             right_or_left,
                             left_path,
                             right_path.empty() ? left_path : right_path);
      const rectify::RectifiedPair rect =
          rectify::RectifyPair(rectify::BuildRectifyMaps(rig),
                               pair.left,
                               right_or_left,
                               left_path,
                               right_path.empty() ? left_path : right_path);
      pair.left = rect.left;
      if (!pair.right.empty()) pair.right = rect.right;
      pair.rectified_by_rig = true;
    }
  }
  for (cv::Mat* m : {&pair.left, &pair.right}) {
    if (m->empty()) continue;
    if (m->depth() != CV_8U) m->convertTo(*m, CV_8U, 1.0 / 256);
    if (m->channels() == 4) cv::cvtColor(*m, *m, cv::COLOR_BGRA2BGR);
  }
  return pair;
}

// The table plane from a JSON file: `table_plane` {normal, offset_mm} as
// `stereocell clean --json` (with --frame camera) and objects.json write
// it, or those two keys at the top level; left rectified frame.
cloud::Plane ReadTablePlane(const std::string& path) {
  try {
    const nlohmann::json j = io::ReadJsonFile(path);
    const nlohmann::json& p =
        j.contains("table_plane") ? j.at("table_plane") : j;
    cloud::Plane plane;
    for (int k = 0; k < 3; ++k) {
      plane.normal[k] = p.at("normal").at(k).get<double>();
    }
    plane.offset_mm = p.at("offset_mm").get<double>();
    const double n = cv::norm(plane.normal);
    if (!(std::abs(n - 1) < 1e-3) || !(plane.offset_mm > 0) ||
        !(std::abs(plane.normal[2]) > 0.5)) {
      throw InvalidInput("'" + path +
                         "': the table plane needs a unit normal facing "
                         "the cameras and a positive offset_mm");
    }
    return plane;
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInput("'" + path + "': no table plane (" + e.what() + ")");
  }
}

void AddStageFlags(CLI::App* cmd, StageFlags* flags) {
  cmd->add_option("--stage-distance-mm",
                  flags->stage_distance_mm,
                  "Distance from the cameras to the table along the left "
                  "camera's axis (default: the table plane measured from "
                  "the pair, or from its dense cloud where the table has "
                  "texture)");
  cmd->add_option("--table-plane",
                  flags->table_plane,
                  "The table plane measured before (JSON: table_plane "
                  "{normal, offset_mm} in the left rectified frame, as "
                  "'stereocell clean --frame camera --json' writes it)");
  cmd->add_option("--table",
                  flags->table,
                  "The table registered before with 'stereocell table' "
                  "(table.yaml): its plane for the heights, its board's "
                  "frame for the positions");
  cmd->add_option("--max-height-mm",
                  flags->max_height_mm,
                  "Tallest object expected (sets the disparity range with "
                  "the stage distance)")
      ->capture_default_str();
}

void ApplyStageFlags(const StageFlags& flags,
                     objects::StagePipelineOptions* options,
                     const StereoRig& rectified_rig) {
  if (flags.stage_distance_mm < 0 || !(flags.max_height_mm > 0)) {
    throw InvalidConfiguration(
        "--stage-distance-mm must be >= 0 and --max-height-mm > 0");
  }
  options->stage_distance_mm = flags.stage_distance_mm;
  if (!flags.table_plane.empty()) {
    options->table_plane = ReadTablePlane(flags.table_plane);
    if (!(options->stage_distance_mm > 0)) {
      // The range of disparities follows from the plane's distance.
      options->stage_distance_mm = options->table_plane->offset_mm;
    }
  }
  if (!flags.table.empty()) {
    if (!flags.table_plane.empty()) {
      throw InvalidConfiguration(
          "--table and --table-plane both give the table: give one");
    }
    options->table = objects::ReadTableFile(flags.table, &rectified_rig);
  }
  options->max_height_mm = flags.max_height_mm;
}

}  // namespace stereocell::cli

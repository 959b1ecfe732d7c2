#include "apps/stereocell/stereo_input.h"

#include "stereocell/core/error.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/rig_file.h"
#include "stereocell/rectify/rectification.h"

#include <opencv2/imgproc.hpp>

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

std::string WithExtension(const std::string& path, const std::string& ext) {
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) {
    return path + ext;
  }
  return path.substr(0, dot) + ext;
}

}  // namespace stereocell::cli

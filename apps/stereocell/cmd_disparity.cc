#include "apps/stereocell/cmd_disparity.h"

#include "stereocell/core/error.h"
#include "stereocell/core/progress.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/pfm.h"
#include "stereocell/io/rig_file.h"
#include "stereocell/rectify/rectification.h"
#include "stereocell/stereo/matcher.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "apps/stereocell/cli_common.h"
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

namespace stereocell::cli {
namespace {

struct DisparityArgs {
  std::string left, right;
  std::string rig;  // optional: rectify the pair first
  std::string matcher = "sgm";
  std::string matcher_config;
  int num_disparities = 128;
  int min_disparity = 0;
  bool wls = false;
  std::string out = "disp.pfm";
  std::string png;         // default: out with .png
  std::string confidence;  // optional 8-bit PNG
  CommonFlags common;
};

std::string WithExtension(const std::string& path, const std::string& ext) {
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) {
    return path + ext;
  }
  return path.substr(0, dot) + ext;
}

void RunDisparity(const DisparityArgs& args,
                  bool matcher_given,
                  bool range_given,
                  bool min_given,
                  bool wls_given) {
  ApplyCommonFlags(args.common);
  stereo::MatcherSpec spec;
  if (!args.matcher_config.empty()) {
    spec = stereo::ReadMatcherConfig(args.matcher_config);
  }
  // Flags given on the command line override the config file.
  if (matcher_given || args.matcher_config.empty()) spec.name = args.matcher;
  if (range_given || args.matcher_config.empty()) {
    spec.range.num_disparities = args.num_disparities;
  }
  if (min_given || args.matcher_config.empty()) {
    spec.range.min_disparity = args.min_disparity;
  }
  if (wls_given) spec.wls = args.wls;
  std::unique_ptr<stereo::Matcher> matcher = stereo::MakeMatcher(spec);

  const std::string png =
      args.png.empty() ? WithExtension(args.out, ".png") : args.png;
  std::vector<std::string> inputs = {args.left, args.right};
  if (!args.rig.empty()) inputs.push_back(args.rig);
  if (!args.matcher_config.empty()) inputs.push_back(args.matcher_config);
  io::OutputSet outputs(inputs);
  outputs.Add(args.out);
  outputs.Add(png);
  if (!args.confidence.empty()) outputs.Add(args.confidence);
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);

  cv::Mat left = io::ReadImage(args.left, io::ImageMode::kUnchanged);
  cv::Mat right = io::ReadImage(args.right, io::ImageMode::kUnchanged);
  if (left.type() != right.type()) {
    throw InvalidInput("'" + args.left + "' and '" + args.right +
                       "' have different pixel formats (channels or depth)");
  }
  if (left.size() != right.size()) {
    throw InvalidInput("'" + args.left + "' is " + std::to_string(left.cols) +
                       "x" + std::to_string(left.rows) + " but '" + args.right +
                       "' is " + std::to_string(right.cols) + "x" +
                       std::to_string(right.rows));
  }
  double f_px = 0, baseline_mm = 0;
  if (!args.rig.empty()) {
    StereoRig rig = io::ReadAnyRig(args.rig);
    if (!rig.has_rectification) rig = rectify::WithRectification({}, rig);
    rectify::CheckPairSize(rig.image_size, left, right, args.left, args.right);
    const rectify::RectifiedPair rect = rectify::RectifyPair(
        rectify::BuildRectifyMaps(rig), left, right, args.left, args.right);
    left = rect.left;
    right = rect.right;
    f_px = rig.rectification.f_px();
    baseline_mm = rig.rectification.baseline_mm();
  }
  if (left.depth() != CV_8U) {
    left.convertTo(left, CV_8U, 1.0 / 256);
    right.convertTo(right, CV_8U, 1.0 / 256);
  }
  if (left.channels() == 4) {  // matchers take grey or BGR
    cv::cvtColor(left, left, cv::COLOR_BGRA2BGR);
    cv::cvtColor(right, right, cv::COLOR_BGRA2BGR);
  }
  Progress progress("matching (" + spec.name + ")", 1, args.common.quiet);
  const auto t0 = std::chrono::steady_clock::now();
  cv::Mat confidence;
  const cv::Mat disparity = matcher->Compute(
      left, right, args.confidence.empty() ? nullptr : &confidence);
  const double ms = std::chrono::duration<double, std::milli>(
                        std::chrono::steady_clock::now() - t0)
                        .count();
  progress.Done();
  const int valid = cv::countNonZero(disparity == disparity);
  const double coverage =
      100.0 * valid / static_cast<double>(disparity.total());

  outputs.Write(args.out, [&](const std::string& temp) {
    io::WritePfm(temp, disparity);
  });
  const cv::Mat picture = stereo::ColourizeDisparity(
      disparity, spec.range.min_disparity + spec.range.num_disparities);
  outputs.Write(
      png, [&](const std::string& temp) { io::WriteImage(temp, picture); });
  if (!args.confidence.empty()) {
    outputs.Write(args.confidence, [&](const std::string& temp) {
      io::WriteImage(temp, confidence);
    });
  }
  char line[256];
  std::snprintf(line,
                sizeof(line),
                "%s: %dx%d, disparities [%d, %d), %.1f %% of pixels with an "
                "estimate, %.0f ms",
                spec.name.c_str(),
                disparity.cols,
                disparity.rows,
                spec.range.min_disparity,
                spec.range.min_disparity + spec.range.num_disparities,
                coverage,
                ms);
  std::string depth_line;
  if (f_px > 0 && baseline_mm > 0) {
    const int d_far = std::max(1, spec.range.min_disparity);
    const int d_near =
        spec.range.min_disparity + spec.range.num_disparities - 1;
    char depth[160];
    std::snprintf(depth,
                  sizeof(depth),
                  "this range covers depths from %.0f mm to %.0f mm "
                  "(Z = f * B / d, f = %.1f px, B = %.2f mm)",
                  f_px * baseline_mm / d_near,
                  f_px * baseline_mm / d_far,
                  f_px,
                  baseline_mm);
    depth_line = depth;
  }
  if (!args.common.json_path.empty()) {
    nlohmann::json json = {
        {"disparity", args.out},
        {"picture", png},
        {"matcher", stereo::MatcherSpecToJson(spec)},
        {"effective_settings", stereo::MatcherSettings(spec)},
        {"image_size", {disparity.cols, disparity.rows}},
        {"coverage_pct", coverage},
        {"ms", ms}};
    WriteJson(&outputs, args.common.json_path, json);
  }
  CommitAndReport(&outputs);
  Say(args.common, line);
  if (!depth_line.empty()) Say(args.common, depth_line);
}

}  // namespace

void SetupDisparity(CLI::App* app) {
  auto args = std::make_shared<DisparityArgs>();
  CLI::App* cmd = app->add_subcommand(
      "disparity",
      "Dense disparity of a rectified pair -> disp.pfm (float px, NaN = no "
      "estimate) and a colour-mapped disp.png");
  cmd->add_option("left", args->left, "Left rectified image")->required();
  cmd->add_option("right", args->right, "Right rectified image")->required();
  cmd->add_option("--rig",
                  args->rig,
                  "Rectify the pair with this rig first (and report the "
                  "depth range the disparities cover)");
  auto* matcher = cmd->add_option("--matcher", args->matcher, "Matcher name")
                      ->capture_default_str()
                      ->check(CLI::IsMember(stereo::MatcherNames()));
  auto* range = cmd->add_option("--num-disparities",
                                args->num_disparities,
                                "Disparities searched (OpenCV matchers: a "
                                "multiple of 16)")
                    ->capture_default_str()
                    ->check(CLI::Range(1, 1024));
  auto* min = cmd->add_option("--min-disparity",
                              args->min_disparity,
                              "Smallest disparity searched")
                  ->capture_default_str();
  cmd->add_option("--matcher-config",
                  args->matcher_config,
                  "Matcher settings saved as JSON (flags given here win)");
  auto* wls = cmd->add_flag(
      "--wls", args->wls, "OpenCV matchers: WLS post-filter (opencv-contrib)");
  cmd->add_option("-o,--out", args->out, "Disparity map (PFM)")
      ->capture_default_str();
  cmd->add_option("--png", args->png, "Picture (default: --out with .png)");
  cmd->add_option("--confidence",
                  args->confidence,
                  "Confidence picture (8-bit PNG: 0 = not measured, e.g. "
                  "filled; sgm: 255 (S2 - S1) / S2 from its costs; OpenCV: "
                  "255 where valid, the WLS filter's map with --wls)");
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args, matcher, range, min, wls] {
    RunDisparity(*args,
                 matcher->count() > 0,
                 range->count() > 0,
                 min->count() > 0,
                 wls->count() > 0);
  });
}

}  // namespace stereocell::cli

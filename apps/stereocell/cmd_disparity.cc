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
#include "apps/stereocell/stereo_input.h"
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

namespace stereocell::cli {
namespace {

struct DisparityArgs {
  std::string left, right;
  std::string rig;         // optional: rectify the pair first
  bool rectified = false;  // with rig: the pair is rectified already
  MatcherFlags matcher;
  std::string out = "disp.pfm";
  std::string png;         // default: out with .png
  std::string confidence;  // optional 8-bit PNG
  CommonFlags common;
};

void RunDisparity(const DisparityArgs& args) {
  ApplyCommonFlags(args.common);
  const stereo::MatcherSpec spec = ResolveMatcherSpec(args.matcher);
  std::unique_ptr<stereo::Matcher> matcher = stereo::MakeMatcher(spec);

  const std::string png =
      args.png.empty() ? WithExtension(args.out, ".png") : args.png;
  std::vector<std::string> inputs = {args.left, args.right};
  if (!args.rig.empty()) inputs.push_back(args.rig);
  if (!args.matcher.config.empty()) inputs.push_back(args.matcher.config);
  io::OutputSet outputs(inputs);
  outputs.Add(args.out);
  outputs.Add(png);
  if (!args.confidence.empty()) outputs.Add(args.confidence);
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);

  const StereoPair pair =
      ReadStereoPair(args.left, args.right, args.rig, args.rectified);
  const cv::Mat& left = pair.left;
  const cv::Mat& right = pair.right;
  const double f_px = pair.f_px, baseline_mm = pair.baseline_mm;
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
  AddRectifiedFlag(cmd, &args->rectified);
  AddMatcherFlags(cmd, &args->matcher);
  cmd->add_option("-o,--out", args->out, "Disparity map (PFM)")
      ->capture_default_str();
  cmd->add_option("--png", args->png, "Picture (default: --out with .png)");
  cmd->add_option("--confidence",
                  args->confidence,
                  "Confidence picture (8-bit PNG: 0 = not measured, e.g. "
                  "filled; sgm: 255 (S2 - S1) / S2 from its costs; OpenCV: "
                  "255 where valid, the WLS filter's map with --wls)");
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunDisparity(*args); });
}

}  // namespace stereocell::cli

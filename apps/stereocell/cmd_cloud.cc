#include "apps/stereocell/cmd_cloud.h"

#include "stereocell/cloud/point_cloud.h"
#include "stereocell/core/error.h"
#include "stereocell/core/progress.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/pfm.h"
#include "stereocell/io/point_cloud_file.h"
#include "stereocell/io/rig_file.h"
#include "stereocell/rectify/rectification.h"
#include "stereocell/stereo/disparity.h"

#include <opencv2/core.hpp>

#include "apps/stereocell/cli_common.h"
#include "apps/stereocell/stereo_input.h"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

namespace stereocell::cli {
namespace {

struct CloudArgs {
  std::string left, right;
  std::string rig;
  bool rectified = false;  // the pair is already rectified
  std::string disparity;   // a saved map instead of matching
  MatcherFlags matcher;
  bool keep_unmeasured = false;
  double max_depth_mm = 1e7;
  std::string out = "cloud.ply";
  bool ascii = false;
  std::string png;  // depth picture, default: out with .png
  CommonFlags common;
};

void RunCloud(const CloudArgs& args) {
  ApplyCommonFlags(args.common);
  const io::CloudFormat format = io::CloudFormatFor(args.out, args.ascii);
  if (!(args.max_depth_mm > 0)) {
    throw InvalidConfiguration("--max-depth-mm must be positive");
  }
  if (args.disparity.empty() && args.right.empty()) {
    throw InvalidConfiguration(
        "give the right image, or a disparity map with --disparity");
  }
  const stereo::MatcherSpec spec = ResolveMatcherSpec(args.matcher);
  std::unique_ptr<stereo::Matcher> matcher;
  if (args.disparity.empty()) matcher = stereo::MakeMatcher(spec);

  const std::string png =
      args.png.empty() ? WithExtension(args.out, ".png") : args.png;
  std::vector<std::string> inputs = {args.left, args.rig};
  if (!args.right.empty()) inputs.push_back(args.right);
  if (!args.disparity.empty()) inputs.push_back(args.disparity);
  if (!args.matcher.config.empty()) inputs.push_back(args.matcher.config);
  io::OutputSet outputs(inputs);
  outputs.Add(args.out);
  outputs.Add(png);
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);

  StereoRig rig = io::ReadAnyRig(args.rig);
  if (!rig.has_rectification) rig = rectify::WithRectification({}, rig);
  const StereoPair pair =
      ReadStereoPair(args.left,
                     args.disparity.empty() ? args.right : "",
                     args.rig,
                     args.rectified);
  cv::Mat disparity, confidence;
  if (!args.disparity.empty()) {
    disparity = io::ReadPfm(args.disparity);
    if (disparity.size() != pair.left.size()) {
      throw InvalidInput(
          "'" + args.disparity + "' is " + std::to_string(disparity.cols) +
          "x" + std::to_string(disparity.rows) + " but the (rectified) '" +
          args.left + "' is " + std::to_string(pair.left.cols) + "x" +
          std::to_string(pair.left.rows));
    }
  } else {
    Progress progress("matching (" + spec.name + ")", 1, args.common.quiet);
    disparity = matcher->Compute(
        pair.left, pair.right, args.keep_unmeasured ? nullptr : &confidence);
    progress.Done();
  }
  const cloud::OrganizedCloud organized =
      cloud::Reproject(disparity,
                       rig.rectification.disparity_to_depth,
                       pair.left,
                       args.max_depth_mm);
  const cv::Mat keep = confidence.empty() ? cv::Mat() : confidence > 0;
  const PointSet points = cloud::Flatten(organized, keep);
  if (points.size() == 0) {
    throw InvalidInput("no point: '" + args.left +
                       "' gave no valid disparity inside the depth limit "
                       "(is the disparity range right for this rig?)");
  }
  std::size_t written = 0;
  outputs.Write(args.out, [&](const std::string& temp) {
    written = io::WritePointSet(temp, points, format);
  });
  // A picture of the depth of the points written (turbo, near = red).
  std::vector<float> depths;
  depths.reserve(points.size());
  for (const auto& p : points.points) depths.push_back(p.z);
  std::nth_element(
      depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  const float median = depths[depths.size() / 2];
  const auto [near_it, far_it] =
      std::minmax_element(depths.begin(), depths.end());
  const float z_near = *near_it, z_far = *far_it;
  cv::Mat inverse(organized.points.size(), CV_32F, cv::Scalar(NAN));
  for (int y = 0; y < inverse.rows; ++y) {
    for (int x = 0; x < inverse.cols; ++x) {
      const float z = organized.points.at<cv::Vec3f>(y, x)[2];
      if (std::isfinite(z) && (keep.empty() || keep.at<uchar>(y, x))) {
        inverse.at<float>(y, x) = 1000.0f / z;  // like disparity: near high
      }
    }
  }
  const cv::Mat picture =
      stereo::ColourizeDisparity(inverse, 1000.0 / std::max(z_near, 1e-3f));
  outputs.Write(png, [&](const std::string& t) { io::WriteImage(t, picture); });
  char line[256];
  std::snprintf(line,
                sizeof(line),
                "%zu points in the left rectified frame (mm): depth %.0f to "
                "%.0f mm, median %.0f mm%s",
                written,
                z_near,
                z_far,
                median,
                confidence.empty() ? "" : " (measured pixels only)");
  if (!args.common.json_path.empty()) {
    nlohmann::json json = {
        {"cloud", args.out},
        {"picture", png},
        {"points", written},
        {"frame", points.frame},
        {"units", "mm"},
        {"depth_mm", {{"min", z_near}, {"median", median}, {"max", z_far}}},
        {"measured_only", !confidence.empty()},
        {"disparity",
         args.disparity.empty() ? nlohmann::json(nullptr)
                                : nlohmann::json(args.disparity)}};
    if (args.disparity.empty()) {
      json["matcher"] = stereo::MatcherSpecToJson(spec);
    }
    WriteJson(&outputs, args.common.json_path, json);
  }
  CommitAndReport(&outputs);
  Say(args.common, line);
}

}  // namespace

void SetupCloud(CLI::App* app) {
  auto args = std::make_shared<CloudArgs>();
  CLI::App* cmd = app->add_subcommand(
      "cloud",
      "Metric coloured point cloud of a pair (or of a saved disparity) in "
      "the left rectified frame, mm -> cloud.ply / .xyz / .pcd");
  cmd->add_option("left", args->left, "Left image")->required();
  cmd->add_option(
      "right", args->right, "Right image (not needed with --disparity)");
  cmd->add_option("--rig",
                  args->rig,
                  "Rig: rig.yaml from 'stereocell calibrate' or a Middlebury "
                  "calib.txt")
      ->required();
  AddRectifiedFlag(cmd, &args->rectified);
  cmd->add_option("--disparity",
                  args->disparity,
                  "Use this disparity map (PFM, left rectified frame, from "
                  "'stereocell disparity') instead of matching");
  AddMatcherFlags(cmd, &args->matcher);
  cmd->add_flag("--keep-unmeasured",
                args->keep_unmeasured,
                "Also write points the matcher filled in rather than "
                "measured");
  cmd->add_option(
         "--max-depth-mm", args->max_depth_mm, "Drop points farther than this")
      ->capture_default_str();
  cmd->add_option("-o,--out",
                  args->out,
                  "Cloud file: .ply (binary), .xyz (MeshLab text) or .pcd")
      ->capture_default_str();
  cmd->add_flag("--ascii", args->ascii, "ASCII PLY or PCD");
  cmd->add_option(
      "--png", args->png, "Depth picture (default: --out with .png)");
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunCloud(*args); });
}

}  // namespace stereocell::cli

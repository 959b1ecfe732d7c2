#include "apps/stereocell/cmd_rectify.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/rig_file.h"
#include "stereocell/rectify/epipolar_check.h"
#include "stereocell/rectify/preview.h"
#include "stereocell/rectify/rectification.h"

#include <cstdio>
#include <memory>

namespace stereocell::cli {

void SetupRectify(CLI::App* app) {
  auto args = std::make_shared<RectifyArgs>();
  CLI::App* cmd = app->add_subcommand(
      "rectify",
      "Undistort and rectify a stereo pair -> left_rect.png, right_rect.png, "
      "preview.png");
  cmd->add_option("left", args->left, "Left image")->required();
  cmd->add_option("right", args->right, "Right image")->required();
  cmd->add_option("--rig", args->rig, "Rig file from 'stereocell calibrate'")
      ->required();
  cmd->add_option("-o,--out", args->out_dir, "Output folder")
      ->capture_default_str();
  cmd->add_option("--board",
                  args->board,
                  "If the pair shows a chessboard (inner corners COLSxROWS), "
                  "measure rectification on its corners instead of on "
                  "features");
  cmd->add_option("--alpha",
                  args->alpha,
                  "Scaling when the rig has no rectification yet (0 valid "
                  "pixels only, 1 all pixels)")
      ->capture_default_str();
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunRectify(*args); });
}

void RunRectify(const RectifyArgs& args) {
  ApplyCommonFlags(args.common);
  rectify::RectifyOptions rectify_options;
  rectify_options.alpha = args.alpha;
  CheckOptionsOrThrow(rectify_options);
  if (args.out_dir.empty()) throw InvalidInput("the output folder is empty");
  io::OutputSet outputs({args.left, args.right, args.rig});
  const std::string left_out = args.out_dir + "/left_rect.png";
  const std::string right_out = args.out_dir + "/right_rect.png";
  const std::string preview_out = args.out_dir + "/preview.png";
  for (const auto* path : {&left_out, &right_out, &preview_out}) {
    outputs.Add(*path);
  }
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);

  StereoRig rig = io::ReadAnyRig(args.rig);
  if (!rig.has_rectification) {
    rig = rectify::WithRectification(rectify_options, rig);
  }
  std::optional<calib::BoardSpec> board;
  if (!args.board.empty()) board = calib::ParseBoardSize(args.board, 1.0);
  const cv::Mat left = io::ReadImage(args.left, io::ImageMode::kUnchanged);
  const cv::Mat right = io::ReadImage(args.right, io::ImageMode::kUnchanged);
  if (left.type() != right.type()) {
    throw InvalidInput("'" + args.left + "' and '" + args.right +
                       "' have different pixel formats (channels or depth)");
  }
  rectify::CheckPairSize(rig.image_size, left, right, args.left, args.right);
  const rectify::RectifyMaps maps = rectify::BuildRectifyMaps(rig);
  const rectify::RectifiedPair rect =
      rectify::RectifyPair(maps, left, right, args.left, args.right);
  cv::Mat left8 = rect.left, right8 = rect.right;
  if (left8.depth() != CV_8U) {
    rect.left.convertTo(left8, CV_8U, 1.0 / 256);
    rect.right.convertTo(right8, CV_8U, 1.0 / 256);
  }
  const rectify::VerticalDisparity vd =
      rectify::MeasureVerticalDisparity(left8, right8, board);
  const cv::Mat preview =
      rectify::SideBySidePreview(left8, right8, rig.rectification);
  auto image = [&](const std::string& path, const cv::Mat& m) {
    outputs.Write(path,
                  [&](const std::string& temp) { io::WriteImage(temp, m); });
  };
  image(left_out, rect.left);
  image(right_out, rect.right);
  image(preview_out, preview);

  char line[256];
  if (vd.method == "none") {
    std::snprintf(
        line, sizeof(line), "vertical disparity: no matched points to measure");
  } else {
    std::snprintf(line,
                  sizeof(line),
                  "vertical disparity (%s, %d points, %d dropped as wrong "
                  "matches): mean %.3f px, median %.3f px, max %.3f px",
                  vd.method.c_str(),
                  vd.matches,
                  vd.rejected,
                  vd.mean_abs_px,
                  vd.median_abs_px,
                  vd.max_abs_px);
  }
  if (!args.common.json_path.empty()) {
    const Rectification& r = rig.rectification;
    nlohmann::json json = {{"left_rect", left_out},
                           {"right_rect", right_out},
                           {"preview", preview_out},
                           {"image_size", {left.cols, left.rows}},
                           {"f_px", r.f_px()},
                           {"baseline_mm", r.baseline_mm()},
                           {"valid_roi_left",
                            {r.valid_roi_left.x,
                             r.valid_roi_left.y,
                             r.valid_roi_left.width,
                             r.valid_roi_left.height}},
                           {"vertical_disparity",
                            {{"method", vd.method},
                             {"matches", vd.matches},
                             {"rejected", vd.rejected},
                             {"mean_abs_px", vd.mean_abs_px},
                             {"median_abs_px", vd.median_abs_px},
                             {"max_abs_px", vd.max_abs_px}}}};
    WriteJson(&outputs, args.common.json_path, json);
  }
  CommitAndReport(&outputs);
  Say(args.common, line);
  if (vd.method != "none" && vd.median_abs_px > 1.0) {
    Say(args.common,
        "warning: rows do not line up (median vertical disparity above 1 "
        "px): is this pair from the calibrated rig, in the same order?");
  }
}

}  // namespace stereocell::cli

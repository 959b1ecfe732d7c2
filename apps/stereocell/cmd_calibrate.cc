#include "apps/stereocell/cmd_calibrate.h"

#include "stereocell/calib/calib_report.h"
#include "stereocell/calib/image_pairs.h"
#include "stereocell/calib/stereo_calibration.h"
#include "stereocell/core/error.h"
#include "stereocell/core/options.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/rig_yaml.h"
#include "stereocell/io/ros_camera_info.h"
#include "stereocell/rectify/rectification.h"

#include <memory>

namespace stereocell::cli {

void SetupCalibrate(CLI::App* app) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = app->add_subcommand(
      "calibrate",
      "Stereo calibration from board pairs (chessboard, ChArUco, circle "
      "grids) -> rig.yaml (with rectification)");
  cmd->add_option("--left",
                  args->left_glob,
                  "Left images, a quoted glob such as 'data/left*.png'")
      ->required();
  cmd->add_option("--right",
                  args->right_glob,
                  "Right images, paired with the left ones in sorted order")
      ->required();
  cmd->add_option("--board",
                  args->board,
                  "Board size in INNER corners, COLSxROWS (where four "
                  "squares meet: a board of 10x7 squares is 9x6); ChArUco: "
                  "its squares; circle grids: circles per row and column")
      ->required();
  AddBoardTypeFlags(cmd, &args->board_type);
  cmd->add_option("--square-mm",
                  args->square_mm,
                  "Side of one square in millimetres (1 gives results in "
                  "squares)")
      ->required()
      ->check(CLI::PositiveNumber);
  cmd->add_option("-o,--out", args->out, "Rig file to write")
      ->capture_default_str();
  cmd->add_option("--ros",
                  args->ros_dir,
                  "Also write ROS camera_info files left.yaml and right.yaml "
                  "into this folder");
  cmd->add_option("--detector",
                  args->detector,
                  "Chessboard detector: auto (both, keep the measured "
                  "better), classic or sb")
      ->check(CLI::IsMember({"auto", "classic", "sb"}))
      ->capture_default_str();
  cmd->add_flag("--swap",
                args->swap,
                "Exchange left and right (for a rig whose 'left' camera is "
                "physically on the right)");
  cmd->add_option("--max-rms-px",
                  args->max_rms_px,
                  "Refuse to write a rig whose stereo RMS exceeds this")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--alpha",
                  args->alpha,
                  "Rectification scaling: 0 only valid pixels, 1 all pixels, "
                  "-1 OpenCV's choice")
      ->capture_default_str();
  cmd->add_flag("--no-uncertainty",
                args->no_uncertainty,
                "Skip the leave-one-out uncertainty of baseline and focal "
                "length");
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunCalibrate(*args); });
}

void RunCalibrate(const CalibrateArgs& args) {
  ApplyCommonFlags(args.common);
  calib::CalibOptions options;
  options.board = BoardFromFlags(args.board_type, args.board, args.square_mm);
  options.detector =
      args.detector == "classic" ? calib::DetectorChoice::kClassic
      : args.detector == "sb"    ? calib::DetectorChoice::kSectorBased
                                 : calib::DetectorChoice::kAuto;
  options.max_rms_px = args.max_rms_px;
  options.estimate_uncertainty = !args.no_uncertainty;
  options.quiet = args.common.quiet;
  rectify::RectifyOptions rectify_options;
  rectify_options.alpha = args.alpha;
  CheckOptionsOrThrow(rectify_options);

  const std::string& left = args.swap ? args.right_glob : args.left_glob;
  const std::string& right = args.swap ? args.left_glob : args.right_glob;
  // Every output is checked before the long work, and written only if all
  // of it succeeds.
  std::vector<std::string> inputs = io::ExpandGlob(left);
  for (const auto& path : io::ExpandGlob(right)) inputs.push_back(path);
  io::OutputSet outputs(inputs);
  outputs.Add(args.out);
  const std::string ros_left = args.ros_dir + "/left.yaml";
  const std::string ros_right = args.ros_dir + "/right.yaml";
  if (!args.ros_dir.empty()) {
    outputs.Add(ros_left);
    outputs.Add(ros_right);
  }
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);

  const auto pairs = calib::LoadImagePairs(left, right, options.quiet);
  calib::CalibSummary summary;
  StereoRig rig = calib::CalibrateStereo(options, pairs, &summary);
  Say(args.common, calib::CalibSummaryText(summary));
  if (!summary.usable) {
    throw InvalidInput("'" + left + "' / '" + right + "': " + summary.message +
                       "; no rig written");
  }
  rig = rectify::WithRectification(rectify_options, rig);
  outputs.Write(args.out,
                [&](const std::string& temp) { io::WriteRigYaml(temp, rig); });
  if (!args.ros_dir.empty()) {
    outputs.Write(ros_left, [&](const std::string& temp) {
      io::WriteFileAtomically(temp,
                              io::RosCameraInfoYaml(rig, io::RigSide::kLeft));
    });
    outputs.Write(ros_right, [&](const std::string& temp) {
      io::WriteFileAtomically(temp,
                              io::RosCameraInfoYaml(rig, io::RigSide::kRight));
    });
  }
  if (!args.common.json_path.empty()) {
    nlohmann::json json = calib::CalibSummaryToJson(summary, rig);
    json["rig_file"] = args.out;
    WriteJson(&outputs, args.common.json_path, json);
  }
  CommitAndReport(&outputs);
}

}  // namespace stereocell::cli

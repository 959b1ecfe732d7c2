#include "apps/stereocell/cmd_table.h"

#include "stereocell/calib/board.h"
#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/rig_file.h"
#include "stereocell/objects/table_plane.h"
#include "stereocell/rectify/rectification.h"

#include <opencv2/imgproc.hpp>

#include "apps/stereocell/cli_common.h"
#include "apps/stereocell/stereo_input.h"
#include <cstdio>
#include <memory>

namespace stereocell::cli {
namespace {

struct TableArgs {
  std::string left, right, rig;
  bool rectified = false;
  std::string board = "9x6";
  double square_mm = 25;
  BoardTypeFlags board_type;
  std::string out = "table.yaml";
  CommonFlags common;
};

// The left image with the table frame's axes drawn at the board's first
// corner: x red, y green, 5 squares long.
cv::Mat DrawFrame(const cv::Mat& image,
                  const objects::RegisteredTable& t,
                  const StereoRig& rig) {
  cv::Mat out;
  if (image.channels() == 1) {
    cv::cvtColor(image, out, cv::COLOR_GRAY2BGR);
  } else {
    out = image.clone();
  }
  const cv::Matx33d r = t.table.frame->first;
  const cv::Vec3d tr = t.table.frame->second;
  // camera = R^T (table - t)
  auto project = [&](const cv::Vec3d& table_point) {
    const cv::Vec3d c = r.t() * (table_point - tr);
    const cv::Matx34d& p = rig.rectification.projection_left;
    const cv::Vec3d h = p * cv::Vec4d(c[0], c[1], c[2], 1);
    return cv::Point2d(h[0] / h[2], h[1] / h[2]);
  };
  const double len = 5 * t.square_mm_given;
  const cv::Point2d o = project({0, 0, 0});
  const int thick = std::max(2, out.cols / 400);
  cv::arrowedLine(out, o, project({len, 0, 0}), cv::Scalar(0, 0, 255), thick);
  cv::arrowedLine(out, o, project({0, len, 0}), cv::Scalar(0, 200, 0), thick);
  cv::arrowedLine(out, o, project({0, 0, len}), cv::Scalar(255, 0, 0), thick);
  return out;
}

void RunTable(const TableArgs& args) {
  ApplyCommonFlags(args.common);
  const calib::BoardSpec board =
      BoardFromFlags(args.board_type, args.board, args.square_mm);
  if (!(args.square_mm > 0)) {
    throw InvalidConfiguration("--square-mm must be > 0");
  }
  io::OutputSet outputs({args.left, args.right, args.rig});
  const std::string picture = WithExtension(args.out, ".png");
  outputs.Add(args.out);
  outputs.Add(picture);
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);
  StereoRig rig = io::ReadAnyRig(args.rig);
  if (!rig.has_rectification) rig = rectify::WithRectification({}, rig);
  const StereoPair pair =
      ReadStereoPair(args.left, args.right, args.rig, args.rectified);
  const objects::RegisteredTable t =
      objects::RegisterTable(pair.left, pair.right, rig, board, args.left);
  outputs.Write(args.out,
                [&](const std::string& f) { objects::WriteTableFile(f, t); });
  outputs.Write(picture, [&](const std::string& f) {
    io::WriteImage(f, DrawFrame(pair.left, t, rig));
  });
  nlohmann::json j = objects::TablePlaneJson(t.table);
  j["corners"] = t.corners;
  j["plane_rms_mm"] = t.plane_rms_mm;
  j["square_mm_given"] = t.square_mm_given;
  j["square_mm_measured"] = t.square_mm_measured;
  const auto& rot = t.table.frame->first;
  const auto& tr = t.table.frame->second;
  j["table_from_camera"] = {{"rotation",
                             {{rot(0, 0), rot(0, 1), rot(0, 2)},
                              {rot(1, 0), rot(1, 1), rot(1, 2)},
                              {rot(2, 0), rot(2, 1), rot(2, 2)}}},
                            {"translation_mm", {tr[0], tr[1], tr[2]}}};
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs, args.common.json_path, j);
  }
  CommitAndReport(&outputs);
  char line[320];
  std::snprintf(line,
                sizeof line,
                "table %.1f mm from the cameras at the image centre, tilted "
                "%.1f deg; %d corners %.2f mm rms off the plane; the square "
                "measures %.2f mm (given %.2f)",
                t.table.distance_mm,
                t.table.tilt_deg,
                t.corners,
                t.plane_rms_mm,
                t.square_mm_measured,
                t.square_mm_given);
  Say(args.common, line);
}

}  // namespace

void SetupTable(CLI::App* app) {
  auto args = std::make_shared<TableArgs>();
  CLI::App* cmd = app->add_subcommand(
      "table",
      "Register the work table once per cell from a pair with the board lying "
      "flat on it -> table.yaml (plane and a frame at the board) for --table");
  AddPairArgs(cmd, &args->left, &args->right, &args->rig);
  AddRectifiedFlag(cmd, &args->rectified);
  cmd->add_option("--board",
                  args->board,
                  "Inner corners, COLSxROWS (ChArUco: squares; circle grids: "
                  "circles), lying flat and wholly in both views")
      ->capture_default_str();
  AddBoardTypeFlags(cmd, &args->board_type);
  cmd->add_option("--square-mm", args->square_mm, "Side of one square, mm")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("-o,--out",
                  args->out,
                  "table.yaml; a picture of the frame "
                  "goes beside it as .png")
      ->capture_default_str();
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunTable(*args); });
}

}  // namespace stereocell::cli

#include "apps/stereocell/cmd_capture.h"

#include "stereocell/calib/pair_capture.h"
#include "stereocell/core/error.h"
#include "stereocell/core/progress.h"
#include "stereocell/io/image_io.h"

#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

#include "apps/stereocell/cli_common.h"
#include <cstdio>
#include <memory>

namespace stereocell::cli {
namespace {

struct CaptureArgs {
  calib::PairSourceSpec source;
  std::string chessboard;  // e.g. 9x6; empty: keep every pair
  double square_mm = 25;   // ChArUco: its ratio to marker_mm matters
  BoardTypeFlags board_type;
  calib::CaptureOptions options;
  std::string out = "shots";
  bool preview = false;
  CommonFlags common;
};

void RunCapture(CaptureArgs args) {
  ApplyCommonFlags(args.common);
  std::string error;
  if (!args.source.Check(&error)) throw InvalidConfiguration(error);
  if (args.chessboard.empty() && args.board_type.type != "chessboard") {
    throw InvalidConfiguration("--board-type " + args.board_type.type +
                               " needs --board (its size)");
  }
  if (!args.chessboard.empty()) {
    args.options.board =
        BoardFromFlags(args.board_type, args.chessboard, args.square_mm);
  }
  if (!args.options.Check(&error)) throw InvalidConfiguration(error);
  std::vector<std::string> inputs;
  for (const auto& f : {args.source.left_video,
                        args.source.right_video,
                        args.source.side_by_side_video}) {
    if (!f.empty()) inputs.push_back(f);
  }
  io::OutputSet outputs(inputs);
  // The names are known only as pairs come; each is registered then.
  calib::PairSource source(args.source);
  Progress progress("capturing pairs",
                    static_cast<std::size_t>(args.options.pairs),
                    args.common.quiet);
  int index = 0;
  const calib::CaptureSummary s = calib::CapturePairs(
      &source, args.options, [&](const calib::CapturedPair& p) {
        ++index;
        char name[64];
        for (const char* side : {"left", "right"}) {
          std::snprintf(name, sizeof name, "/%s%02d.png", side, index);
          const std::string path = args.out + name;
          outputs.Add(path);
          const cv::Mat& image = side[0] == 'l' ? p.left : p.right;
          outputs.Write(
              path, [&](const std::string& t) { io::WriteImage(t, image); });
        }
        progress.Step();
        if (args.options.board && !args.common.quiet) {
          char line[200];
          std::snprintf(line,
                        sizeof line,
                        "\npair %d (frame %d): coverage x %.2f y %.2f size "
                        "%.2f skew %.2f, image cells %.0f %%\n",
                        index,
                        p.frame,
                        p.coverage.x,
                        p.coverage.y,
                        p.coverage.size,
                        p.coverage.skew,
                        100 * p.coverage.cells);
          std::fputs(line, stderr);
        }
        if (args.preview) {
          cv::Mat both;
          cv::hconcat(p.left, p.right, both);
          cv::imshow("stereocell capture", both);
          cv::waitKey(1);
        }
      });
  progress.Done();
  if (s.kept == 0) {
    std::string from;
    for (const auto& f : inputs)
      from += (from.empty() ? "'" : " and '") + f + "'";
    if (from.empty()) from = "the cameras";
    throw InvalidInput(
        from + ": no pair kept from " + std::to_string(s.frames) + " frames" +
        (args.options.board ? " (the whole " + args.chessboard +
                                  " board never showed in both images)"
                            : ""));
  }
  if (!args.common.json_path.empty()) {
    outputs.Add(args.common.json_path);
    WriteJson(&outputs,
              args.common.json_path,
              {{"frames", s.frames},
               {"looked_at", s.looked_at},
               {"kept", s.kept},
               {"rejected", s.rejected}});
  }
  CommitAndReport(&outputs);
  char line[200];
  std::snprintf(line,
                sizeof line,
                "kept %d pairs of %d frames looked at (%d without the whole "
                "board in both)",
                s.kept,
                s.looked_at,
                s.rejected);
  Say(args.common, line);
}

}  // namespace

void SetupCapture(CLI::App* app) {
  auto args = std::make_shared<CaptureArgs>();
  CLI::App* cmd = app->add_subcommand(
      "capture",
      "Stereo pairs for calibration from two cameras, a side-by-side device "
      "or two videos -> leftNN.png, rightNN.png");
  AddPairSourceFlags(cmd, &args->source);
  cmd->add_option("--board",
                  args->chessboard,
                  "Keep only pairs where both images show this whole board "
                  "(inner corners, e.g. 9x6; a ChArUco board, by its squares, "
                  "when at least 8 of its corners show in both)");
  cmd->add_option("--square-mm",
                  args->square_mm,
                  "The board's square side (ChArUco: with --marker-mm)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  AddBoardTypeFlags(cmd, &args->board_type);
  cmd->add_option("--pairs", args->options.pairs, "Stop after this many pairs")
      ->capture_default_str();
  cmd->add_option("--every", args->options.every, "Look at every Nth frame")
      ->capture_default_str();
  cmd->add_option("--max-frames",
                  args->options.max_frames,
                  "Stop after this many frames")
      ->capture_default_str();
  cmd->add_flag("--preview", args->preview, "Show each kept pair in a window");
  cmd->add_option("-o,--out", args->out, "Output folder")
      ->capture_default_str();
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunCapture(*args); });
}

}  // namespace stereocell::cli

#include "apps/stereocell/cmd_synth.h"

#include "stereocell/calib/board.h"
#include "stereocell/core/error.h"
#include "stereocell/core/progress.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/pfm.h"
#include "stereocell/io/rig_yaml.h"
#include "stereocell/rectify/rectification.h"
#include "stereocell/synth/render.h"
#include "stereocell/synth/stage.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "apps/stereocell/cli_common.h"
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <memory>
#include <random>

namespace stereocell::cli {
namespace {

struct SynthArgs {
  std::string out_dir = "synth";
  unsigned seed = 1;
  int objects = 5;
  std::string texture = "high";
  bool walls = false;
  double stage_distance_mm = 650;
  double baseline_mm = 0;
  int width = 1280, height = 960;
  int samples = 2;
  int views = 12;
  std::string board = "9x6";
  double square_mm = 25;
  double tilt_deg = 0;
  int white_objects = 0;
  std::string board_on_table;
  int unsynchronised = 0;
  double board_motion_mm = 2;
  BoardTypeFlags board_type;
  bool partly_out_of_view = false;
  int frames = 8;
  double fps = 10;
  bool images = false;
  CommonFlags common;
};

synth::SynthRig MakeRig(const SynthArgs& args) {
  synth::SynthRigOptions options;
  options.image_size = {args.width, args.height};
  options.focal_px = 1050.0 * args.width / 1280.0;
  options.baseline_mm = args.baseline_mm;
  options.stage_distance_mm = args.stage_distance_mm;
  options.tilt_deg = args.tilt_deg;
  return synth::RandomRig(options, args.seed);
}

void AddRigOptions(CLI::App* cmd, SynthArgs* args) {
  cmd->add_option("-o,--out", args->out_dir, "Output folder")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "Random seed (same seed, same scene)")
      ->capture_default_str();
  cmd->add_option("--stage-distance-mm",
                  args->stage_distance_mm,
                  "Height of the left camera above the table")
      ->capture_default_str();
  cmd->add_option("--baseline-mm",
                  args->baseline_mm,
                  "Baseline; 0 picks one in [40, 120] from the seed")
      ->capture_default_str();
  cmd->add_option("--width", args->width, "Image width")
      ->capture_default_str()
      ->check(CLI::Range(64, 8192));
  cmd->add_option("--height", args->height, "Image height")
      ->capture_default_str()
      ->check(CLI::Range(48, 8192));
  AddCommonFlags(cmd, &args->common);
}

synth::StageOptions StageOptionsOf(const SynthArgs& args) {
  synth::StageOptions stage_options;
  stage_options.objects = args.objects;
  stage_options.texture = args.texture == "low"     ? synth::TextureKind::kLow
                          : args.texture == "plain" ? synth::TextureKind::kPlain
                                                    : synth::TextureKind::kHigh;
  stage_options.walls = args.walls;
  stage_options.white_objects = args.white_objects;
  if (!args.board_on_table.empty()) {
    const auto board =
        BoardFromFlags(args.board_type, args.board_on_table, args.square_mm);
    stage_options.board_cols = board.cols;
    stage_options.board_rows = board.rows;
    stage_options.board_square_mm = board.square_mm;
    if (board.type != calib::BoardType::kChessboard) {
      stage_options.board_spec = board;
    }
  }
  return stage_options;
}

void RunStage(const SynthArgs& args) {
  ApplyCommonFlags(args.common);
  const synth::StageOptions stage_options = StageOptionsOf(args);
  const synth::SynthRig rig = MakeRig(args);
  const synth::Scene scene = synth::RandomStage(stage_options, rig, args.seed);
  synth::RenderOptions render;
  render.samples_per_axis = args.samples;
  Progress progress("rendering stage", 2, args.common.quiet);
  const synth::StereoViews views =
      synth::RenderStereo(scene, rig, render, args.seed);
  const auto& left = views.left;
  const auto& right = views.right;
  progress.Step();
  const StereoRig rectified = rectify::WithRectification({}, rig.rig);
  const auto truth = synth::RenderRectifiedTruth(scene, rectified, rig);
  progress.Step();
  progress.Done();
  const std::string& dir = args.out_dir;
  io::OutputSet outputs({});
  const std::vector<std::string> names = {"left.png",
                                          "right.png",
                                          "rig.yaml",
                                          "depth.pfm",
                                          "disparity.pfm",
                                          "visibility.png",
                                          "truth.json"};
  for (const auto& name : names) outputs.Add(dir + "/" + name);
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);
  auto image = [&](const std::string& name, const cv::Mat& m) {
    outputs.Write(dir + "/" + name,
                  [&](const std::string& temp) { io::WriteImage(temp, m); });
  };
  auto pfm = [&](const std::string& name, const cv::Mat& m) {
    outputs.Write(dir + "/" + name,
                  [&](const std::string& temp) { io::WritePfm(temp, m); });
  };
  image("left.png", left.image);
  image("right.png", right.image);
  outputs.Write(dir + "/rig.yaml", [&](const std::string& temp) {
    io::WriteRigYaml(temp, rectified);
  });
  pfm("depth.pfm", left.depth);
  pfm("disparity.pfm", truth.disparity);
  image("visibility.png", truth.visibility);
  nlohmann::json json = synth::StageTruthJson(scene, rig);
  json["seed"] = args.seed;
  json["rig_file"] = "rig.yaml";
  json["disparity_frame"] =
      "left rectified image of rig.yaml's rectification, px";
  WriteJson(&outputs, dir + "/truth.json", json);
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs, args.common.json_path, json);
  }
  CommitAndReport(&outputs);
}

void RunBoards(const SynthArgs& args) {
  ApplyCommonFlags(args.common);
  synth::BoardViewOptions options;
  options.views = args.views;
  const auto board =
      BoardFromFlags(args.board_type, args.board, args.square_mm);
  options.cols = board.cols;
  options.rows = board.rows;
  options.square_mm = board.square_mm;
  if (board.type != calib::BoardType::kChessboard) options.board = board;
  options.partly_out_of_view = args.partly_out_of_view;
  const synth::SynthRig rig = MakeRig(args);
  const auto scenes = synth::RandomBoardScenes(options, rig, args.seed);
  synth::RenderOptions render;
  render.samples_per_axis = args.samples;
  const std::string& dir = args.out_dir;
  io::OutputSet outputs({});
  auto name = [&](const char* side, std::size_t i) {
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "/%s_%02zu.png", side, i + 1);
    return dir + buffer;
  };
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    outputs.Add(name("left", i));
    outputs.Add(name("right", i));
  }
  outputs.Add(dir + "/rig.yaml");
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);
  Progress progress(
      "rendering chessboard views", scenes.size(), args.common.quiet);
  if (args.unsynchronised > static_cast<int>(scenes.size())) {
    throw InvalidConfiguration(
        "--unsynchronised " + std::to_string(args.unsynchronised) +
        " exceeds --views " + std::to_string(scenes.size()));
  }
  // The unsynchronised pairs, spread over the set: their right image shows
  // the board after it moved (board_motion_mm in a random direction, turned
  // by board_motion_mm * 0.2 degrees about its centre).
  std::vector<std::size_t> moved;
  for (int k = 0; k < args.unsynchronised; ++k) {
    moved.push_back(static_cast<std::size_t>((2 * k + 1) * scenes.size() /
                                             (2 * args.unsynchronised)));
  }
  std::mt19937 rng(args.seed * 7919u + 17u);
  std::uniform_real_distribution<double> uni(-1, 1);
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    const uint32_t noise_seed =
        args.seed * 100u + 2u * static_cast<unsigned>(i);
    synth::StereoViews views =
        synth::RenderStereo(scenes[i], rig, render, noise_seed);
    if (std::find(moved.begin(), moved.end(), i) != moved.end()) {
      synth::Scene later = scenes[i];
      synth::BoardTarget& board = *later.board;
      const cv::Vec3d axis =
          cv::normalize(cv::Vec3d(uni(rng), uni(rng), uni(rng)));
      const cv::Vec3d direction =
          cv::normalize(cv::Vec3d(uni(rng), uni(rng), uni(rng)));
      cv::Matx33d turn;
      cv::Rodrigues(axis * (args.board_motion_mm * 0.2 * CV_PI / 180), turn);
      const cv::Vec3d centre =
          board.table_from_board_translation_mm +
          board.table_from_board_rotation *
              cv::Vec3d((board.cols - 1) * board.square_mm / 2,
                        (board.rows - 1) * board.square_mm / 2,
                        0);
      board.table_from_board_rotation = turn * board.table_from_board_rotation;
      board.table_from_board_translation_mm =
          centre + args.board_motion_mm * direction -
          turn * (centre - board.table_from_board_translation_mm);
      views.right = synth::RenderStereo(later, rig, render, noise_seed).right;
    }
    outputs.Write(name("left", i), [&](const std::string& temp) {
      io::WriteImage(temp, views.left.image);
    });
    outputs.Write(name("right", i), [&](const std::string& temp) {
      io::WriteImage(temp, views.right.image);
    });
    progress.Step();
  }
  progress.Done();
  outputs.Write(dir + "/rig.yaml", [&](const std::string& temp) {
    io::WriteRigYaml(temp, rectify::WithRectification({}, rig.rig));
  });
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs,
              args.common.json_path,
              {{"views", scenes.size()},
               {"board", args.board},
               {"square_mm", args.square_mm},
               {"baseline_mm", rig.rig.baseline_mm()},
               {"focal_px", rig.rig.left.fx()}});
  }
  CommitAndReport(&outputs);
}

// A sequence of stages (synth::StageSequence) as two videos and, with
// --images, as numbered pairs, with each frame's truth.
void RunSequence(const SynthArgs& args) {
  ApplyCommonFlags(args.common);
  if (args.frames < 1) throw InvalidConfiguration("--frames must be >= 1");
  const synth::StageOptions stage_options = StageOptionsOf(args);
  const synth::SynthRig rig = MakeRig(args);
  const std::vector<synth::SequenceFrame> sequence =
      synth::StageSequence(stage_options, rig, args.seed, args.frames);
  const StereoRig rectified = rectify::WithRectification({}, rig.rig);
  const std::string& dir = args.out_dir;
  io::OutputSet outputs({});
  outputs.Add(dir + "/left.avi");
  outputs.Add(dir + "/right.avi");
  outputs.Add(dir + "/rig.yaml");
  outputs.Add(dir + "/sequence.json");
  char name[64];
  for (std::size_t f = 0; f < sequence.size(); ++f) {
    std::snprintf(name, sizeof name, "/truth/%03zu.json", f);
    outputs.Add(dir + name);
    if (args.images) {
      for (const char* side : {"left", "right"}) {
        std::snprintf(name, sizeof name, "/images/%s_%03zu.png", side, f);
        outputs.Add(dir + name);
      }
    }
  }
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);
  synth::RenderOptions render;
  render.samples_per_axis = args.samples;
  // Lossless (FFV1): the frames as rendered, so that a test of the live
  // cell measures the cell and not the codec.
  const int fourcc = cv::VideoWriter::fourcc('F', 'F', 'V', '1');
  cv::VideoWriter writers[2];
  std::string temps[2];
  const char* sides[2] = {"left", "right"};
  for (int side = 0; side < 2; ++side) {
    outputs.Write(dir + "/" + sides[side] + ".avi",
                  [&](const std::string& temp) {
                    temps[side] = temp;
                    std::ofstream(temp).close();  // claimed; opened below
                  });
    if (!writers[side].open(
            temps[side], fourcc, args.fps, rig.rig.image_size, true)) {
      throw IoError("'" + dir + "/" + sides[side] +
                    ".avi': cannot be written (no FFV1 video encoder in "
                    "this OpenCV)");
    }
  }
  Progress progress("rendering frames", sequence.size(), args.common.quiet);
  nlohmann::json frames = nlohmann::json::array();
  for (std::size_t f = 0; f < sequence.size(); ++f) {
    const synth::SequenceFrame& frame = sequence[f];
    // Each frame its own sensor noise, as a camera's.
    const synth::StereoViews views = synth::RenderStereo(
        frame.scene, rig, render, args.seed * 1000u + static_cast<unsigned>(f));
    const cv::Mat* images[2] = {&views.left.image, &views.right.image};
    for (int side = 0; side < 2; ++side) {
      cv::Mat bgr;
      if (images[side]->channels() == 1) {
        cv::cvtColor(*images[side], bgr, cv::COLOR_GRAY2BGR);
      } else {
        bgr = *images[side];
      }
      writers[side].write(bgr);
      if (args.images) {
        std::snprintf(
            name, sizeof name, "/images/%s_%03zu.png", sides[side], f);
        outputs.Write(dir + name, [&](const std::string& temp) {
          io::WriteImage(temp, *images[side]);
        });
      }
    }
    nlohmann::json truth = synth::StageTruthJson(frame.scene, rig);
    for (std::size_t k = 0; k < frame.ids.size(); ++k) {
      truth["objects"][k]["id"] = frame.ids[k];
    }
    nlohmann::json changes = nlohmann::json::array();
    for (const auto& c : frame.changes) {
      changes.push_back({{"kind", c.kind}, {"id", c.id}});
    }
    truth["frame"] = f;
    truth["changes"] = changes;
    truth["seed"] = args.seed;
    truth["rig_file"] = "../rig.yaml";
    std::snprintf(name, sizeof name, "/truth/%03zu.json", f);
    WriteJson(&outputs, dir + name, truth);
    frames.push_back(
        {{"frame", f}, {"objects", frame.ids.size()}, {"changes", changes}});
    progress.Step();
  }
  progress.Done();
  for (auto& w : writers) w.release();
  outputs.Write(dir + "/rig.yaml", [&](const std::string& temp) {
    io::WriteRigYaml(temp, rectified);
  });
  const nlohmann::json summary = {{"frames", frames},
                                  {"fps", args.fps},
                                  {"seed", args.seed},
                                  {"videos", {"left.avi", "right.avi"}},
                                  {"rig_file", "rig.yaml"}};
  WriteJson(&outputs, dir + "/sequence.json", summary);
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs, args.common.json_path, summary);
  }
  CommitAndReport(&outputs);
}

// --texture and --samples of the stage renderings.
void AddTextureOption(CLI::App* cmd, SynthArgs* args) {
  cmd->add_option("--texture",
                  args->texture,
                  "high: textured table and objects; low: flat colours; "
                  "plain: a white table without texture under a lamp, "
                  "with shadows")
      ->check(CLI::IsMember({"high", "low", "plain"}))
      ->capture_default_str();
}
void AddSamplesOption(CLI::App* cmd, SynthArgs* args) {
  cmd->add_option("--samples", args->samples, "Supersampling: SxS rays a pixel")
      ->capture_default_str()
      ->check(CLI::Range(1, 8));
}

}  // namespace

void SetupSynth(CLI::App* app) {
  CLI::App* synth = app->add_subcommand(
      "synth", "Render ground-truth stereo scenes through a known rig");
  synth->require_subcommand(1);
  {
    auto args = std::make_shared<SynthArgs>();
    CLI::App* cmd = synth->add_subcommand(
        "stage",
        "A work stage with boxes, cylinders and prisms -> left.png, "
        "right.png, rig.yaml, truth.json, depth.pfm, disparity.pfm, "
        "visibility.png");
    AddRigOptions(cmd, args.get());
    cmd->add_option("--objects", args->objects, "Number of objects")
        ->capture_default_str()
        ->check(CLI::Range(0, 20));
    AddTextureOption(cmd, args.get());
    cmd->add_option("--tilt-deg",
                    args->tilt_deg,
                    "The rig tilted this much from looking straight down "
                    "(0: up to 1 degree)")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 30.0));
    cmd->add_option("--white-objects",
                    args->white_objects,
                    "How many objects take the table's colour")
        ->capture_default_str()
        ->check(CLI::Range(0, 20));
    cmd->add_option("--board-on-table",
                    args->board_on_table,
                    "A chessboard (inner corners COLSxROWS, --square-mm) "
                    "lying flat on the table, for 'stereocell table' (or "
                    "another --board-type)");
    cmd->add_option("--square-mm", args->square_mm, "Its square's side")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    AddBoardTypeFlags(cmd, &args->board_type);
    cmd->add_flag("--walls", args->walls, "Walls at the table's edges");
    AddSamplesOption(cmd, args.get());
    cmd->callback([args] { RunStage(*args); });
  }
  {
    auto args = std::make_shared<SynthArgs>();
    CLI::App* cmd = synth->add_subcommand(
        "sequence",
        "Stages on one table changing frame by frame (an object put down, "
        "one moved, one taken away), for 'stereocell live' -> left.avi, "
        "right.avi (lossless), rig.yaml, truth/NNN.json, sequence.json");
    AddRigOptions(cmd, args.get());
    cmd->add_option("--objects", args->objects, "Objects at the start")
        ->capture_default_str()
        ->check(CLI::Range(1, 19));
    AddTextureOption(cmd, args.get());
    cmd->add_option("--frames", args->frames, "Number of frames")
        ->capture_default_str()
        ->check(CLI::Range(1, 1000));
    cmd->add_option("--fps", args->fps, "The videos' frame rate")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    cmd->add_flag("--images",
                  args->images,
                  "Also the pairs as images/left_NNN.png, right_NNN.png");
    AddSamplesOption(cmd, args.get());
    cmd->callback([args] { RunSequence(*args); });
  }
  {
    auto args = std::make_shared<SynthArgs>();
    args->samples = 3;
    args->out_dir = "boards";
    CLI::App* cmd = synth->add_subcommand(
        "boards",
        "Board pairs (chessboard, ChArUco, circle grids) at random poses -> "
        "left_NN.png, right_NN.png and "
        "the true rig.yaml");
    AddRigOptions(cmd, args.get());
    cmd->add_option("--views", args->views, "Number of pairs")
        ->capture_default_str()
        ->check(CLI::Range(3, 60));
    cmd->add_option("--board",
                    args->board,
                    "Inner corners COLSxROWS (ChArUco: squares; circle "
                    "grids: circles)")
        ->capture_default_str();
    AddBoardTypeFlags(cmd, &args->board_type);
    cmd->add_flag("--partly-out-of-view",
                  args->partly_out_of_view,
                  "Every other pair shows the board cut off by the image "
                  "border (at least half of its points in both images)");
    cmd->add_option("--square-mm", args->square_mm, "Square side")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    cmd->add_option("--unsynchronised",
                    args->unsynchronised,
                    "This many pairs, spread over the set, show the board "
                    "in the right image after it moved")
        ->capture_default_str()
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--board-motion-mm",
                    args->board_motion_mm,
                    "How far the board moved in those pairs (and turned by "
                    "0.2 degrees a mm)")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    AddSamplesOption(cmd, args.get());
    cmd->callback([args] { RunBoards(*args); });
  }
}

}  // namespace stereocell::cli

// The calibrate and rectify commands as a user runs them: figures on real
// data, and one clear error line with exit code 3 and no rig file on bad
// input.
#include "stereocell/io/rig_yaml.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tests/testing/cli_runner.h"
#include "tests/testing/testing.h"
#include <filesystem>
#include <fstream>
#include <iterator>

namespace stereocell {
namespace {
namespace fs = std::filesystem;
using testing::RunCli;
using testing::TempDir;

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// Exit 3, exactly one stderr line "stereocell <cmd>: error: ..." that
// contains `needle`, and no file at `must_not_exist`.
void ExpectBadInput(const testing::CliResult& r,
                    const std::string& command,
                    const std::string& needle,
                    const std::string& must_not_exist) {
  EXPECT_EQ(r.exit_code, 3) << r.err;
  const auto lines = r.err_lines();
  ASSERT_EQ(lines.size(), 1u) << r.err;
  EXPECT_EQ(lines[0].rfind("stereocell " + command + ": error: ", 0), 0u)
      << lines[0];
  EXPECT_NE(lines[0].find(needle), std::string::npos) << lines[0];
  EXPECT_FALSE(fs::exists(must_not_exist)) << must_not_exist;
}

std::vector<std::string> Calibrate(const std::string& left,
                                   const std::string& right,
                                   const std::string& board,
                                   const std::string& out) {
  return {"calibrate",
          "--left",
          left,
          "--right",
          right,
          "--board",
          board,
          "--square-mm",
          "1",
          "-o",
          out,
          "-q"};
}

// Rendered boards, 5 of 20 pairs with the board moved by 2 mm before the
// right exposure: calibrate drops exactly those 5, names each with its
// reason, and writes the rig of the 15 others, within the demo's
// tolerances of the true rig (0.3 % in baseline and focal length).
TEST(CliCalibrate, DropsTheUnsynchronisedPairsOfARenderedSet) {
  TempDir dir;
  ASSERT_EQ(RunCli({"synth",
                    "boards",
                    "-o",
                    dir / "boards",
                    "--views",
                    "20",
                    "--unsynchronised",
                    "5",
                    "--board-motion-mm",
                    "2",
                    "--width",
                    "640",
                    "--height",
                    "480",
                    "--quiet"})
                .exit_code,
            0);
  const auto r = RunCli({"calibrate",
                         "--left",
                         dir / "boards/left_*.png",
                         "--right",
                         dir / "boards/right_*.png",
                         "--board",
                         "9x6",
                         "--square-mm",
                         "25",
                         "-o",
                         dir / "rig.yaml",
                         "--json",
                         dir / "calib.json",
                         "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = ReadJson(dir / "calib.json");
  EXPECT_EQ(j["pairs_used"].get<int>(), 15);
  std::vector<std::string> rejected;
  for (const auto& p : j["pairs_rejected"]) {
    rejected.push_back(fs::path(p["left"].get<std::string>()).filename());
    EXPECT_NE(p["reason"].get<std::string>().find("unsynchronised"),
              std::string::npos)
        << p;
  }
  // synth boards moves pairs (2k + 1) * 20 / 10, k < 5, counted from 0.
  EXPECT_EQ(rejected,
            (std::vector<std::string>{"left_03.png",
                                      "left_07.png",
                                      "left_11.png",
                                      "left_15.png",
                                      "left_19.png"}));
  const StereoRig truth = io::ReadRigYaml(dir / "boards/rig.yaml");
  const StereoRig rig = io::ReadRigYaml(dir / "rig.yaml");
  EXPECT_NEAR(
      rig.baseline_mm(), truth.baseline_mm(), 0.003 * truth.baseline_mm());
  EXPECT_NEAR(rig.left.fx(), truth.left.fx(), 0.003 * truth.left.fx());
  EXPECT_LT(j["rms_px"].get<double>(), 0.3);
}

// ChArUco (every other view cut off by the image border), symmetric and
// asymmetric circle grids, rendered: every pair used and the true rig
// within the demo's chessboard tolerances (0.3 % in baseline and focal
// length, stereo RMS under 0.3 px).
TEST(CliCalibrate, EveryBoardTypeRecoversTheRenderedRig) {
  struct Case {
    std::vector<std::string> board;
    std::string size;
  };
  const std::vector<Case> cases = {
      {{"--board-type",
        "charuco",
        "--board",
        "10x7",
        "--square-mm",
        "25",
        "--marker-mm",
        "18"},
       "960x720"},
      {{"--board-type", "circles", "--board", "7x5", "--square-mm", "30"},
       "640x480"},
      {{"--board-type", "acircles", "--board", "4x11", "--square-mm", "20"},
       "640x480"}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.board[1]);
    TempDir dir;
    const std::string w = c.size.substr(0, c.size.find('x'));
    const std::string h = c.size.substr(c.size.find('x') + 1);
    std::vector<std::string> synth = {"synth",
                                      "boards",
                                      "-o",
                                      dir / "b",
                                      "--views",
                                      "12",
                                      "--width",
                                      w,
                                      "--height",
                                      h,
                                      "--quiet"};
    synth.insert(synth.end(), c.board.begin(), c.board.end());
    if (c.board[1] == "charuco") synth.push_back("--partly-out-of-view");
    const auto s = RunCli(synth);
    ASSERT_EQ(s.exit_code, 0) << s.err;
    std::vector<std::string> calibrate = {"calibrate",
                                          "--left",
                                          dir / "b/left_*.png",
                                          "--right",
                                          dir / "b/right_*.png",
                                          "-o",
                                          dir / "rig.yaml",
                                          "--json",
                                          dir / "calib.json",
                                          "-q"};
    calibrate.insert(calibrate.end(), c.board.begin(), c.board.end());
    const auto r = RunCli(calibrate);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const nlohmann::json j = ReadJson(dir / "calib.json");
    EXPECT_EQ(j["pairs_used"].get<int>(), 12) << j["pairs_rejected"];
    // The cut-off ChArUco views calibrate with the corners they show.
    int partial = 0;
    for (const auto& v : j["per_view"]) partial += v["points"].get<int>() < 54;
    if (c.board[1] == "charuco") EXPECT_GE(partial, 4);
    EXPECT_LT(j["rms_px"].get<double>(), 0.3);
    const StereoRig truth = io::ReadRigYaml(dir / "b/rig.yaml");
    const StereoRig rig = io::ReadRigYaml(dir / "rig.yaml");
    EXPECT_NEAR(
        rig.baseline_mm(), truth.baseline_mm(), 0.003 * truth.baseline_mm());
    EXPECT_NEAR(rig.left.fx(), truth.left.fx(), 0.003 * truth.left.fx());
    EXPECT_NEAR(rig.right.fx(), truth.right.fx(), 0.003 * truth.right.fx());
  }
}

// A ChArUco board needs its marker size, and its dictionary must hold
// enough markers: a usage error (exit 2) with one line each, no rig.
TEST(CliCalibrate, ABoardTypesFlagsAreChecked) {
  TempDir dir;
  for (const auto& [args, needle] :
       {std::pair<std::vector<std::string>, std::string>{
            {"--board-type", "charuco", "--board", "10x7"}, "--marker-mm"},
        {{"--board-type",
          "charuco",
          "--board",
          "10x7",
          "--marker-mm",
          "18",
          "--dictionary",
          "DICT_9X9"},
         "not an ArUco dictionary"},
        {{"--board-type",
          "charuco",
          "--board",
          "30x20",
          "--marker-mm",
          "18",
          "--dictionary",
          "DICT_4X4_50"},
         "needs 300 markers"},
        {{"--board-type", "charuco", "--board", "10x7", "--marker-mm", "30"},
         "marker_mm < square_mm"}}) {
    std::vector<std::string> cmd = {"calibrate",
                                    "--left",
                                    dir / "l*.png",
                                    "--right",
                                    dir / "r*.png",
                                    "--square-mm",
                                    "25",
                                    "-o",
                                    dir / "rig.yaml"};
    cmd.insert(cmd.end(), args.begin(), args.end());
    const auto r = RunCli(cmd);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    ASSERT_EQ(r.err_lines().size(), 1u) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "rig.yaml"));
  }
}

TEST(CliCalibrate, OpenCvSampleSetAcceptance) {
  STEREOCELL_REQUIRE_DATA(dir, "opencv-stereo-calib");
  TempDir out;
  auto args = Calibrate(
      dir + "/left*.jpg", dir + "/right*.jpg", "9x6", out / "rig.yaml");
  args.insert(args.end(), {"--json", out / "calib.json", "--ros", out / "ros"});
  const auto r = RunCli(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote '" + (out / "rig.yaml") + "'"),
            std::string::npos);
  const auto json = ReadJson(out / "calib.json");
  EXPECT_LE(json["rms_px"].get<double>(), 0.30);
  EXPECT_LE(json["epipolar_px"].get<double>(), 0.15);
  EXPECT_GE(json["pairs_used"].get<int>(), 10);
  EXPECT_EQ(json["per_view"].size(), 13u);
  EXPECT_TRUE(fs::exists(out / "ros/left.yaml"));
  EXPECT_TRUE(fs::exists(out / "ros/right.yaml"));
  EXPECT_TRUE(r.err.empty()) << "--quiet printed: " << r.err;
}

TEST(CliCalibrate, TopDownRigAcceptanceAndRectifiedRows) {
  STEREOCELL_REQUIRE_DATA(dir, "topdown-box-rig");
  TempDir out;
  std::vector<std::string> args = {"calibrate",
                                   "--left",
                                   dir + "/left*.png",
                                   "--right",
                                   dir + "/right*.png",
                                   "--board",
                                   "8x5",
                                   "--square-mm",
                                   "15",
                                   "-o",
                                   out / "rig.yaml",
                                   "--json",
                                   out / "calib.json",
                                   "-q"};
  const auto r = RunCli(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto json = ReadJson(out / "calib.json");
  EXPECT_LE(json["rms_px"].get<double>(), 0.14);
  EXPECT_LE(json["epipolar_px"].get<double>(), 0.07);
  EXPECT_NEAR(json["baseline_mm"].get<double>(), 60.0, 0.6);
  EXPECT_EQ(json["detector"], "classic");

  const auto rect = RunCli({"rectify",
                            dir + "/left05.png",
                            dir + "/right05.png",
                            "--rig",
                            out / "rig.yaml",
                            "--board",
                            "8x5",
                            "-o",
                            out / "rect",
                            "--json",
                            out / "rect.json",
                            "-q"});
  ASSERT_EQ(rect.exit_code, 0) << rect.err;
  const auto rj = ReadJson(out / "rect.json");
  EXPECT_EQ(rj["vertical_disparity"]["method"], "chessboard");
  EXPECT_LE(rj["vertical_disparity"]["mean_abs_px"].get<double>(), 0.2);
  for (const char* name : {"left_rect.png", "right_rect.png", "preview.png"}) {
    const cv::Mat image = cv::imread(out / "rect" + "/" + name);
    EXPECT_FALSE(image.empty()) << name;
  }
}

TEST(CliCalibrate, WrongBoardSizeWritesNoRig) {
  STEREOCELL_REQUIRE_DATA(dir, "opencv-stereo-calib");
  TempDir out;
  ExpectBadInput(
      RunCli(Calibrate(
          dir + "/left*.jpg", dir + "/right*.jpg", "7x4", out / "rig.yaml")),
      "calibrate",
      "inner corners",
      out / "rig.yaml");
  EXPECT_TRUE(fs::is_empty(out.path()));
}

// Small synthetic image sets for the bad-input cases.
void WriteGray(const std::string& path, int w, int h, int value) {
  cv::Mat image(h, w, CV_8U, cv::Scalar(value));
  cv::circle(image, {w / 2, h / 2}, h / 4, cv::Scalar(255 - value), -1);
  ASSERT_TRUE(cv::imwrite(path, image));
}

TEST(CliCalibrate, BadInputGivesOneErrorLineAndNoRig) {
  TempDir dir;
  const std::string rig = dir / "rig.yaml";
  // A glob matching nothing.
  ExpectBadInput(
      RunCli(Calibrate(dir / "left*.png", dir / "right*.png", "9x6", rig)),
      "calibrate",
      "matches no file",
      rig);
  // Different counts.
  for (int i = 0; i < 3; ++i) {
    WriteGray(dir / ("left" + std::to_string(i) + ".png"), 64, 48, 40);
  }
  for (int i = 0; i < 2; ++i) {
    WriteGray(dir / ("right" + std::to_string(i) + ".png"), 64, 48, 40);
  }
  ExpectBadInput(
      RunCli(Calibrate(dir / "left*.png", dir / "right*.png", "9x6", rig)),
      "calibrate",
      "matches 3 files",
      rig);
  // Different sizes.
  WriteGray(dir / "right2.png", 64, 50, 40);
  ExpectBadInput(
      RunCli(Calibrate(dir / "left*.png", dir / "right*.png", "9x6", rig)),
      "calibrate",
      "is 64x50",
      rig);
  // No board anywhere.
  WriteGray(dir / "right2.png", 64, 48, 40);
  ExpectBadInput(
      RunCli(Calibrate(dir / "left*.png", dir / "right*.png", "9x6", rig)),
      "calibrate",
      "no 9x6 chessboard found",
      rig);
  // A corrupt image under the right extension.
  { std::ofstream(dir / "right1.png") << "not a png"; }
  ExpectBadInput(
      RunCli(Calibrate(dir / "left*.png", dir / "right*.png", "9x6", rig)),
      "calibrate",
      "right1.png",
      rig);
  // A missing file given without wildcards.
  ExpectBadInput(
      RunCli(Calibrate(dir / "nope.png", dir / "right0.png", "9x6", rig)),
      "calibrate",
      "nope.png",
      rig);
}

TEST(CliCalibrate, OutputsAreCheckedBeforeWorkAndInputsAreKept) {
  TempDir dir;
  for (int i = 0; i < 3; ++i) {
    WriteGray(dir / ("left" + std::to_string(i) + ".png"), 64, 48, 40);
    WriteGray(dir / ("right" + std::to_string(i) + ".png"), 64, 48, 40);
  }
  const std::string before = std::to_string(fs::file_size(dir / "left0.png"));
  // The output is one of the inputs.
  ExpectBadInput(
      RunCli(Calibrate(
          dir / "left*.png", dir / "right*.png", "9x6", dir / "left0.png")),
      "calibrate",
      "is also an input",
      dir / "nothing");
  EXPECT_EQ(std::to_string(fs::file_size(dir / "left0.png")), before);
  // The output is a folder.
  fs::create_directory(dir / "folder");
  ExpectBadInput(
      RunCli(Calibrate(
          dir / "left*.png", dir / "right*.png", "9x6", dir / "folder")),
      "calibrate",
      "is a folder",
      dir / "nothing");
  // A truncated PNG: our own error line, not the decoder's.
  const std::string bytes = [&] {
    std::ifstream in(dir / "right1.png", std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  {
    std::ofstream(dir / "right1.png", std::ios::binary) << bytes.substr(0, 60);
  }
  ExpectBadInput(
      RunCli(Calibrate(
          dir / "left*.png", dir / "right*.png", "9x6", dir / "rig.yaml")),
      "calibrate",
      "truncated PNG",
      dir / "rig.yaml");
}

TEST(CliCalibrate, UsageErrorsExitWithTwo) {
  TempDir dir;
  const auto r = RunCli(
      Calibrate(dir / "l*.png", dir / "r*.png", "9by6", dir / "rig.yaml"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("inner corners"), std::string::npos) << r.err;
  EXPECT_EQ(r.err_lines().size(), 1u) << r.err;
  const auto missing = RunCli({"calibrate", "--left", "x"});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_EQ(missing.err_lines().size(), 1u) << missing.err;
  EXPECT_NE(missing.err.find("stereocell calibrate: error:"), std::string::npos)
      << missing.err;
  EXPECT_EQ(RunCli({"calibrate", "--help"}).exit_code, 0);
  EXPECT_EQ(RunCli({}).exit_code, 2);
}

TEST(CliRectify, BadInputGivesOneErrorLineAndNoOutput) {
  TempDir dir;
  WriteGray(dir / "l.png", 64, 48, 40);
  WriteGray(dir / "r.png", 64, 48, 40);
  { std::ofstream(dir / "rig.yaml") << "%YAML:1.0\nM1: [1, 2\n"; }
  const std::string out = dir / "out";
  ExpectBadInput(RunCli({"rectify",
                         dir / "l.png",
                         dir / "r.png",
                         "--rig",
                         dir / "rig.yaml",
                         "-o",
                         out,
                         "-q"}),
                 "rectify",
                 "rig.yaml",
                 out);
  ExpectBadInput(RunCli({"rectify",
                         dir / "l.png",
                         dir / "r.png",
                         "--rig",
                         dir / "missing.yaml",
                         "-o",
                         out,
                         "-q"}),
                 "rectify",
                 "missing.yaml': no such file",
                 out);
}

TEST(CliRectify, ImageOfTheWrongSizeIsRejected) {
  STEREOCELL_REQUIRE_DATA(dir, "middlebury/eval3-trainingQ/Teddy");
  TempDir out;
  // Build a rig at 640x480 from the Middlebury calib (450x375) by hand is
  // not possible through the CLI yet, so use a calibrated real rig.
  STEREOCELL_REQUIRE_DATA(calib_dir, "opencv-stereo-calib");
  ASSERT_EQ(RunCli(Calibrate(calib_dir + "/left*.jpg",
                             calib_dir + "/right*.jpg",
                             "9x6",
                             out / "rig.yaml"))
                .exit_code,
            0);
  ExpectBadInput(RunCli({"rectify",
                         dir + "/im0.png",
                         dir + "/im1.png",
                         "--rig",
                         out / "rig.yaml",
                         "-o",
                         out / "rect",
                         "-q"}),
                 "rectify",
                 "calibrated at 640x480",
                 out / "rect");
}

}  // namespace
}  // namespace stereocell

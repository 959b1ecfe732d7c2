// `stereocell capture` and `stereocell tune` end to end. Capture reads
// videos the test writes (OpenCV VideoWriter) from rendered chessboard
// pairs with empty frames between them; the tuner runs under Xvfb with a
// scripted key press.
#include "stereocell/io/file_util.h"
#include "stereocell/stereo/matcher.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "tests/testing/cli_runner.h"
#include "tests/testing/testing.h"
#include <filesystem>

namespace stereocell {
namespace {

// Left and right videos: for each rendered board pair, two grey frames,
// then the pair; and the same as one side-by-side video.
void WriteVideos(const std::string& boards, const std::string& dir, int views) {
  const cv::Mat first = cv::imread(boards + "/left_01.png");
  ASSERT_FALSE(first.empty());
  const cv::Size size = first.size();
  const int fourcc = cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
  cv::VideoWriter l(dir + "/left.avi", fourcc, 5, size);
  cv::VideoWriter r(dir + "/right.avi", fourcc, 5, size);
  cv::VideoWriter s(
      dir + "/sbs.avi", fourcc, 5, cv::Size(2 * size.width, size.height));
  ASSERT_TRUE(l.isOpened() && r.isOpened() && s.isOpened());
  const cv::Mat grey(size, CV_8UC3, cv::Scalar(128, 128, 128));
  for (int v = 1; v <= views; ++v) {
    char name[32];
    std::snprintf(name, sizeof name, "_%02d.png", v);
    const cv::Mat a = cv::imread(boards + "/left" + name);
    const cv::Mat b = cv::imread(boards + "/right" + name);
    for (const auto& [x, y] :
         {std::pair{grey, grey}, std::pair{grey, grey}, std::pair{a, b}}) {
      l.write(x);
      r.write(y);
      cv::Mat both;
      cv::hconcat(x, y, both);
      s.write(both);
    }
  }
}

bool ShowsBoard(const std::string& path) {
  const cv::Mat g = cv::imread(path, cv::IMREAD_GRAYSCALE);
  std::vector<cv::Point2f> corners;
  return !g.empty() && cv::findChessboardCorners(g, {9, 6}, corners);
}

// A ChArUco board, every other view cut off by the image border: capture
// keeps every pair whose views share enough identified corners (all six
// rendered pairs, the cut-off ones too), and none of the grey frames.
TEST(CliCapture, KeepsChArUcoPairsPartlyOutOfView) {
  testing::TempDir dir;
  const std::vector<std::string> board = {"--board-type",
                                          "charuco",
                                          "--board",
                                          "10x7",
                                          "--square-mm",
                                          "25",
                                          "--marker-mm",
                                          "18"};
  std::vector<std::string> synth = {"synth",
                                    "boards",
                                    "-o",
                                    dir / "boards",
                                    "--views",
                                    "6",
                                    "--width",
                                    "640",
                                    "--height",
                                    "480",
                                    "--partly-out-of-view",
                                    "--quiet"};
  synth.insert(synth.end(), board.begin(), board.end());
  ASSERT_EQ(testing::RunCli(synth).exit_code, 0);
  WriteVideos(dir / "boards", dir.path(), 6);
  std::vector<std::string> capture = {"capture",
                                      "--left-video",
                                      dir / "left.avi",
                                      "--right-video",
                                      dir / "right.avi",
                                      "-o",
                                      dir / "shots",
                                      "--json",
                                      dir / "s.json",
                                      "--quiet"};
  capture.insert(capture.end(), board.begin(), board.end());
  const auto run = testing::RunCli(capture);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json s = nlohmann::json::parse(io::ReadFile(dir / "s.json"));
  EXPECT_EQ(s.at("kept"), 6);
  EXPECT_EQ(s.at("rejected"), 12);
}

TEST(CliCapture, KeepsOnlyPairsShowingTheWholeBoard) {
  testing::TempDir dir;
  ASSERT_EQ(testing::RunCli({"synth",
                             "boards",
                             "-o",
                             dir / "boards",
                             "--views",
                             "6",
                             "--width",
                             "640",
                             "--height",
                             "480",
                             "--quiet"})
                .exit_code,
            0);
  WriteVideos(dir / "boards", dir.path(), 6);
  const auto run = testing::RunCli({"capture",
                                    "--left-video",
                                    dir / "left.avi",
                                    "--right-video",
                                    dir / "right.avi",
                                    "--board",
                                    "9x6",
                                    "--pairs",
                                    "4",
                                    "-o",
                                    dir / "shots",
                                    "--json",
                                    dir / "s.json"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  // The live coverage feedback, one line a kept pair.
  EXPECT_NE(run.err.find("pair 4 (frame 11): coverage"), std::string::npos)
      << run.err;
  const nlohmann::json s = nlohmann::json::parse(io::ReadFile(dir / "s.json"));
  EXPECT_EQ(s.at("kept"), 4);
  EXPECT_EQ(s.at("rejected"), 8);  // the grey frames before the 4th pair
  for (int i = 1; i <= 4; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%02d.png", i);
    EXPECT_TRUE(ShowsBoard(dir / ("shots/left" + std::string(name)))) << i;
    EXPECT_TRUE(ShowsBoard(dir / ("shots/right" + std::string(name)))) << i;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "shots/left05.png"));

  // One side-by-side video: each half is one camera.
  const auto sbs = testing::RunCli({"capture",
                                    "--side-by-side-video",
                                    dir / "sbs.avi",
                                    "--board",
                                    "9x6",
                                    "--pairs",
                                    "2",
                                    "-o",
                                    dir / "sbs",
                                    "--quiet"});
  ASSERT_EQ(sbs.exit_code, 0) << sbs.err;
  const cv::Mat half = cv::imread(dir / "sbs/left01.png");
  EXPECT_EQ(half.cols, 640);
  EXPECT_TRUE(ShowsBoard(dir / "sbs/right02.png"));
}

TEST(CliCapture, BadInputGivesOneLineAndNoOutput) {
  testing::TempDir dir;
  const int fourcc = cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
  {
    cv::VideoWriter g(dir / "grey.avi", fourcc, 5, cv::Size(320, 240));
    for (int i = 0; i < 5; ++i) {
      g.write(cv::Mat(240, 320, CV_8UC3, cv::Scalar(128, 128, 128)));
    }
  }
  testing::ExpectRejected(
      "capture",
      {{{"--left-video",
         dir / "missing.avi",
         "--right-video",
         dir / "grey.avi"},
        3,
        "missing.avi"},
       {{"--left-video",
         dir / "grey.avi",
         "--right-video",
         dir / "grey.avi",
         "--board",
         "9x6"},
        3,
        "no pair kept"},
       {{"--left-video", dir / "grey.avi"}, 2, "right_video"},
       {{"--left-video",
         dir / "grey.avi",
         "--right-video",
         dir / "grey.avi",
         "--side-by-side",
         "0"},
        2,
        "exactly one"},
       {{"--left-video",
         dir / "grey.avi",
         "--right-video",
         dir / "grey.avi",
         "--board",
         "9"},
        2,
        "9"}},
      {"-o", dir / "shots", "--quiet"},
      {dir / "shots"});
}

TEST(CliTune, SavesTheSettingsOnAKeyPressUnderXvfb) {
  if (testing::RunProgram("sh",
                          {"-c", "command -v xvfb-run && command -v xdotool"})
          .exit_code != 0) {
    GTEST_SKIP() << "needs xvfb-run and xdotool (make deps)";
  }
  testing::TempDir dir;
  ASSERT_TRUE(testing::SynthStage(dir / "stage", 480, 360));
  const std::string tune =
      testing::CliPath() + " tune '" + (dir / "stage/left.png") + "' '" +
      (dir / "stage/right.png") + "' --rig '" + (dir / "stage/rig.yaml") +
      "' -o '" + (dir / "cfg.json") + "'";
  // The window appears, gets the focus and an 's', then a 'q'.
  const std::string script =
      tune +
      " & pid=$!; w=$(xdotool search --sync --name 'stereocell tune' "
      "| head -1); sleep 2; xdotool windowfocus --sync $w; xdotool key "
      "s; for i in $(seq 50); do [ -f '" +
      (dir / "cfg.json") +
      "' ] && break; sleep 0.2; done; xdotool key q; wait $pid";
  const auto run = testing::RunProgram(
      "xvfb-run", {"-a", "-s", "-screen 0 1280x1024x24", "sh", "-c", script});
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  // The saved settings: the trackbars' starting positions, a valid
  // --matcher-config for every command.
  const stereo::MatcherSpec spec = stereo::ReadMatcherConfig(dir / "cfg.json");
  EXPECT_EQ(spec.name, "sgm");
  EXPECT_EQ(spec.range.num_disparities, 128);
  EXPECT_EQ(spec.settings.at("p2").get<int>(), 60);
  EXPECT_NO_THROW(stereo::MakeMatcher(spec));
  // Its picture: the disparity with the depth range the range covers.
  const cv::Mat shot = cv::imread(dir / "cfg.png");
  ASSERT_FALSE(shot.empty());
  EXPECT_EQ(shot.cols, 480);
  cv::Mat grey;
  cv::cvtColor(shot, grey, cv::COLOR_BGR2GRAY);
  cv::Scalar mean, dev;
  cv::meanStdDev(grey, mean, dev);
  EXPECT_GT(dev[0], 10);  // a picture, not a blank
  const auto disparity = testing::RunCli({"disparity",
                                          dir / "stage/left.png",
                                          dir / "stage/right.png",
                                          "--rig",
                                          dir / "stage/rig.yaml",
                                          "--matcher-config",
                                          dir / "cfg.json",
                                          "-o",
                                          dir / "d.pfm",
                                          "--quiet"});
  EXPECT_EQ(disparity.exit_code, 0) << disparity.err;
}

}  // namespace
}  // namespace stereocell

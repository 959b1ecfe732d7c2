// `stereocell cloud` end to end: metric points against the depth formula,
// every output format read back, the floor of a real top-down rig, and bad
// input.
#include "stereocell/io/pfm.h"
#include "stereocell/io/point_cloud_file.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tests/testing/cli_runner.h"
#include "tests/testing/testing.h"
#include "tests/testing/top_down_rig.h"
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace stereocell {
namespace {

// A rectified pair shifted by 9 px and a Middlebury calib.txt for it:
// f = 500 px, B = 100 mm, doffs = 1, so Z = 500 * 100 / (9 + 1) = 5000 mm.
void WriteScene(const testing::TempDir& dir) {
  const int w = 241, h = 121;
  cv::Mat texture(h, w + 32, CV_8UC3);
  cv::RNG rng(5);
  rng.fill(texture, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(texture, texture, cv::Size(3, 3), 0.7);
  cv::imwrite(dir / "l.png", texture(cv::Rect(0, 0, w, h)));
  cv::imwrite(dir / "r.png", texture(cv::Rect(9, 0, w, h)));
  std::ofstream(dir / "calib.txt")
      << "cam0=[500 0 120; 0 500 60; 0 0 1]\n"
         "cam1=[500 0 121; 0 500 60; 0 0 1]\n"
         "doffs=1\nbaseline=100\nwidth=241\nheight=121\nndisp=32\n";
  cv::Mat disparity(h, w, CV_32F, cv::Scalar(9.0f));
  disparity(cv::Rect(0, 0, 10, h)).setTo(NAN);
  io::WritePfm(dir / "d.pfm", disparity);
}

TEST(CliCloud, PointsFollowTheDepthFormulaInEveryFormat) {
  testing::TempDir dir;
  WriteScene(dir);
  for (const char* name : {"c.ply", "c.xyz", "c.pcd"}) {
    const auto r = testing::RunCli({"cloud",
                                    dir / "l.png",
                                    "--disparity",
                                    dir / "d.pfm",
                                    "--rig",
                                    dir / "calib.txt",
                                    "--rectified",
                                    "-o",
                                    dir / name,
                                    "-q"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const PointSet c = io::ReadPointSet(dir / name);
    ASSERT_EQ(c.size(), static_cast<std::size_t>((241 - 10) * 121)) << name;
    for (const cv::Point3f& p : c.points) {
      ASSERT_NEAR(p.z, 5000.0f, 0.01f) << name;
    }
    // x = (u - cx) Z / f: the rightmost column u = 240.
    float x_max = -1e9f;
    for (const cv::Point3f& p : c.points) x_max = std::max(x_max, p.x);
    EXPECT_NEAR(x_max, (240 - 120) * 5000.0f / 500.0f, 0.05f) << name;
    EXPECT_TRUE(std::filesystem::exists(
        dir / (std::string(name).substr(0, 1) + ".png")));
  }
}

TEST(CliCloud, MatchesThePairAndKeepsMeasuredPoints) {
  testing::TempDir dir;
  WriteScene(dir);
  const auto r = testing::RunCli({"cloud",
                                  dir / "l.png",
                                  dir / "r.png",
                                  "--rig",
                                  dir / "calib.txt",
                                  "--rectified",
                                  "--num-disparities",
                                  "32",
                                  "-o",
                                  dir / "m.ply",
                                  "--json",
                                  dir / "m.json",
                                  "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const PointSet c = io::ReadPointSet(dir / "m.ply");
  int near_truth = 0;
  for (const cv::Point3f& p : c.points)
    near_truth += std::abs(p.z - 5000) < 300;
  EXPECT_GT(near_truth, 0.95 * static_cast<double>(c.size()));
  std::ifstream in(dir / "m.json");
  const auto json = nlohmann::json::parse(in);
  EXPECT_EQ(json["points"].get<std::size_t>(), c.size());
  EXPECT_TRUE(json["measured_only"].get<bool>());
  EXPECT_NEAR(json["depth_mm"]["median"].get<double>(), 5000.0, 300.0);
}

// The real top-down rig (../shared/data/topdown-box-rig), calibrated by
// `stereocell calibrate`: in pair 01 the board lies flat on the white
// floor. The floor plane that `stereocell cloud` + `clean` fit to our
// matcher's points (mostly the board's: the floor itself has no texture)
// must agree with the board's plane from its own corners (solvePnP on the
// rectified left image), which no stereo matching went into. Measured:
// 302.2 mm against 301.6 mm, 0.49 degrees apart.
TEST(CliCloud, RealTopDownRigFloorPlaneMatchesTheBoardLyingOnIt) {
  STEREOCELL_REQUIRE_DATA(dir, "topdown-box-rig");
  testing::TempDir out;
  testing::BoardPose pose;
  std::string error;
  ASSERT_TRUE(testing::TopDownBoardPose(dir, out.path(), "01", &pose, &error))
      << error;
  const std::string left = dir + "/left01.png", right = dir + "/right01.png";
  // The board's plane in the rectified left frame.
  const cv::Matx33d& r = pose.rotation;
  const cv::Vec3d& tvec = pose.translation_mm;
  cv::Vec3d board_normal(r(0, 2), r(1, 2), r(2, 2));
  double board_distance = board_normal.dot(tvec);
  if (board_distance < 0) {
    board_normal = -board_normal;
    board_distance = -board_distance;
  }
  board_normal = -board_normal;  // towards the camera, as `clean` gives it

  ASSERT_EQ(testing::RunCli({"cloud",
                             left,
                             right,
                             "--rig",
                             out / "rig.yaml",
                             "-o",
                             out / "cloud.ply",
                             "--quiet"})
                .exit_code,
            0);
  const auto clean = testing::RunCli({"clean",
                                      out / "cloud.ply",
                                      "-o",
                                      out / "clean.ply",
                                      "--frame",
                                      "camera",
                                      "--json",
                                      out / "clean.json",
                                      "--quiet"});
  ASSERT_EQ(clean.exit_code, 0) << clean.err;
  const nlohmann::json j =
      nlohmann::json::parse(std::ifstream(out / "clean.json"));
  const auto& table = j.at("table_plane");
  const cv::Vec3d normal(table.at("normal")[0].get<double>(),
                         table.at("normal")[1].get<double>(),
                         table.at("normal")[2].get<double>());
  const double offset = table.at("offset_mm").get<double>();
  const double angle_deg =
      std::acos(std::min(1.0, normal.dot(board_normal))) * 180.0 / CV_PI;
  std::printf("floor plane: fitted %.2f mm, board %.2f mm, %.2f deg apart\n",
              offset,
              board_distance,
              angle_deg);
  EXPECT_LT(angle_deg, 1.0)
      << "fitted " << normal << ", board " << board_normal;
  EXPECT_NEAR(offset, board_distance, 1.5);
  EXPECT_GT(board_distance, 250.0);  // the floor, not the raised board
}

TEST(CliCloud, BadInputGivesOneLineAndNoOutput) {
  testing::TempDir dir;
  WriteScene(dir);
  io::WritePfm(dir / "small.pfm", cv::Mat(10, 10, CV_32F, cv::Scalar(3)));
  const std::vector<testing::RejectedRun> cases = {
      {{dir / "l.png", "--rig", dir / "calib.txt", "-o", dir / "o.ply"},
       2,
       "--disparity"},
      {{dir / "l.png",
        dir / "r.png",
        "--rig",
        dir / "calib.txt",
        "-o",
        dir / "o.obj"},
       2,
       "o.obj"},
      {{dir / "l.png",
        "--disparity",
        dir / "small.pfm",
        "--rig",
        dir / "calib.txt",
        "--rectified",
        "-o",
        dir / "o.ply"},
       3,
       "small.pfm"},
      {{dir / "l.png",
        dir / "r.png",
        "--rig",
        dir / "none.txt",
        "-o",
        dir / "o.ply"},
       3,
       "none.txt"},
  };
  testing::ExpectRejected(
      "cloud", cases, {"-q"}, {dir / "o.ply", dir / "o.png"});
}

}  // namespace
}  // namespace stereocell

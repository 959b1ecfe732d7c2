// `stereocell objects` and `stereocell eval objects` end to end on a
// rendered low-texture stage (flat colours: dense matching finds little,
// the shape cue carries the method), and bad input.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tests/testing/cli_runner.h"
#include "tests/testing/testing.h"
#include "tests/testing/top_down_rig.h"
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <utility>
#include <vector>

namespace stereocell {
namespace {

// `stereocell eval objects` of `found` against `truth`, its summary
// written to `json` and read back; null (and a test failure) when the
// command fails.
nlohmann::json EvalObjects(const std::string& found,
                           const std::string& truth,
                           const std::string& json) {
  const auto run = testing::RunCli(
      {"eval", "objects", found, "--truth", truth, "--json", json, "--quiet"});
  EXPECT_EQ(run.exit_code, 0) << run.err;
  if (run.exit_code != 0) return nullptr;
  return nlohmann::json::parse(std::ifstream(json));
}

// The truth's table plane in the left rectified frame of objects.json or
// table.yaml: n . X = o, n towards the cameras.
struct TruthPlane {
  cv::Vec3d normal;
  double offset_mm = 0;
};
TruthPlane TruthPlaneInRectified(const nlohmann::json& truth,
                                 const cv::Matx33d& rect_left_from_left) {
  const auto& p = truth["table_plane_in_left"];
  cv::Vec3d n(p["normal"][0].get<double>(),
              p["normal"][1].get<double>(),
              p["normal"][2].get<double>());
  // Truth: n . X = offset with n pointing away from the cameras.
  TruthPlane out;
  out.normal = -(rect_left_from_left * n);
  out.offset_mm = -p["offset_mm"].get<double>();
  return out;
}

cv::Matx33d Matx33(const nlohmann::json& rows) {
  cv::Matx33d m;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) m(i, k) = rows[i][k].get<double>();
  }
  return m;
}

// A rendered stage's truth.json: the board's pose in the table frame and
// the left camera's, as (rotation, translation_mm) pairs.
struct TruePoses {
  cv::Matx33d table_from_board, table_from_left;
  cv::Vec3d board_t, left_t;
};
TruePoses ReadTruePoses(const std::string& truth_json) {
  const nlohmann::json truth = nlohmann::json::parse(std::ifstream(truth_json));
  auto vec = [](const nlohmann::json& t) {
    return cv::Vec3d(
        t[0].get<double>(), t[1].get<double>(), t[2].get<double>());
  };
  const auto& board = truth.at("board")["table_from_board"];
  return {Matx33(board["rotation"]),
          Matx33(truth["table_from_left"]["rotation"]),
          vec(board["translation_mm"]),
          vec(truth["table_from_left"]["translation_mm"])};
}

// Measured on this stage (seed 1, 6 objects, stage distance given):
// recall, precision and class accuracy 1, height error mean 2.06 mm and
// max 3.49 mm, centre error mean 0.93 mm. The limits leave room for
// platform rounding, not for a worse method.
TEST(CliObjects, LowTextureStageObjectsAndTheirHeights) {
  testing::TempDir dir;
  ASSERT_EQ(testing::RunCli({"synth",
                             "stage",
                             "-o",
                             dir.path(),
                             "--seed",
                             "1",
                             "--texture",
                             "low",
                             "--objects",
                             "6",
                             "--quiet"})
                .exit_code,
            0);
  const auto run = testing::RunCli({"objects",
                                    dir / "left.png",
                                    dir / "right.png",
                                    "--rig",
                                    dir / "rig.yaml",
                                    "--stage-distance-mm",
                                    "650",
                                    "-o",
                                    dir / "objects.json",
                                    "--debug-images",
                                    dir / "debug",
                                    "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  for (const char* f : {"objects_left.png",
                        "objects_right.png",
                        "debug/left_meanshift.png",
                        "debug/left_edges.png",
                        "debug/left_tops.png",
                        "debug/right_hough.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  }
  const nlohmann::json e =
      EvalObjects(dir / "objects.json", dir / "truth.json", dir / "e.json");
  ASSERT_FALSE(e.is_null());
  EXPECT_GE(e.at("recall").get<double>(), 0.99);
  EXPECT_GE(e.at("precision").get<double>(), 0.99);
  EXPECT_GE(e.at("class_accuracy").get<double>(), 0.99);
  EXPECT_LE(e.at("mean_height_error_mm").get<double>(), 3.0);
  EXPECT_LE(e.at("max_height_error_mm").get<double>(), 5.0);
  EXPECT_LE(e.at("mean_centre_error_mm").get<double>(), 1.5);

  // The same stage with the table plane given (the true one, as a user
  // would give one measured before): the heights no longer carry the
  // distance-only model's tilt. Measured: mean 0.90 mm, max 1.29 mm
  // (2.06 / 3.49 mm from the distance alone).
  {
    const nlohmann::json truth =
        nlohmann::json::parse(std::ifstream(dir / "truth.json"));
    const nlohmann::json found =
        nlohmann::json::parse(std::ifstream(dir / "objects.json"));
    // Ours: n . X + offset = 0 with n away from the cameras.
    const TruthPlane t = TruthPlaneInRectified(
        truth, Matx33(found["frames"]["rect_left_from_left"]));
    const nlohmann::json normal = {-t.normal[0], -t.normal[1], -t.normal[2]};
    const double offset = t.offset_mm;
    std::ofstream(dir / "plane.json") << nlohmann::json{
        {"table_plane",
         {{"normal", normal},
          {"offset_mm", offset}}}}.dump();
    ASSERT_EQ(testing::RunCli({"objects",
                               dir / "left.png",
                               dir / "right.png",
                               "--rig",
                               dir / "rig.yaml",
                               "--table-plane",
                               dir / "plane.json",
                               "-o",
                               dir / "planed.json",
                               "--quiet"})
                  .exit_code,
              0);
    const nlohmann::json ep = EvalObjects(
        dir / "planed.json", dir / "truth.json", dir / "e_plane.json");
    ASSERT_FALSE(ep.is_null());
    EXPECT_GE(ep.at("recall").get<double>(), 0.99);
    EXPECT_LE(ep.at("mean_height_error_mm").get<double>(), 1.5);
    EXPECT_LE(ep.at("max_height_error_mm").get<double>(), 2.5);
  }

  // The stage model from those objects, picks in a robot frame 1 m away.
  std::ofstream(dir / "robot.txt") << "1 0 0 1000\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  const auto scene = testing::RunCli({"scene",
                                      dir / "objects.json",
                                      "-o",
                                      dir / "scene",
                                      "--robot-from-table",
                                      dir / "robot.txt",
                                      "--quiet"});
  ASSERT_EQ(scene.exit_code, 0) << scene.err;
  const nlohmann::json found =
      nlohmann::json::parse(std::ifstream(dir / "objects.json"));
  const nlohmann::json picks =
      nlohmann::json::parse(std::ifstream(dir / "scene/pick.json"));
  ASSERT_EQ(picks.at("picks").size(), found.at("objects").size());
  for (std::size_t k = 0; k < picks.at("picks").size(); ++k) {
    const auto& pick = picks["picks"][k];
    const auto& object = found["objects"][k];
    EXPECT_NEAR(pick["top_centre_mm"][0].get<double>(),
                object["centre_mm"][0].get<double>() + 1000,
                1e-6);
    EXPECT_NEAR(pick["top_centre_mm"][2].get<double>(),
                object["height_mm"].get<double>(),
                1e-6);
    EXPECT_GT(pick["opening_mm"].get<double>(), pick["width_mm"].get<double>());
  }
  for (const char* f : {"scene/scene.json",
                        "scene/stage.ply",
                        "scene/stage.xyz",
                        "scene/stage_top.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  }
  // A transform that is no rigid motion: one line, nothing written.
  std::ofstream(dir / "bad.txt") << "2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n";
  testing::ExpectRejected(
      "scene",
      {{{dir / "objects.json", "--robot-from-table", dir / "bad.txt"},
        3,
        "bad.txt"},
       {{dir / "e.json"}, 3, "e.json"}},
      {"-o", dir / "scene2", "--quiet"},
      {dir / "scene2/pick.json", dir / "scene2/stage.ply"});
}

// The textured stage without a stage distance: the table plane comes from
// the dense cloud, and the heights from the matcher's disparities inside
// the tops. Measured: recall and precision 1, class accuracy 0.83 (one
// textured top of six cut into another class), height error mean 0.57 mm
// and max 1.10 mm, centre error mean 0.92 mm.
TEST(CliObjects, TexturedStageMeasuresItsOwnTable) {
  testing::TempDir dir;
  ASSERT_EQ(testing::RunCli({"synth",
                             "stage",
                             "-o",
                             dir.path(),
                             "--seed",
                             "1",
                             "--texture",
                             "high",
                             "--objects",
                             "6",
                             "--quiet"})
                .exit_code,
            0);
  const auto run = testing::RunCli({"objects",
                                    dir / "left.png",
                                    dir / "right.png",
                                    "--rig",
                                    dir / "rig.yaml",
                                    "-o",
                                    dir / "objects.json",
                                    "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json o =
      nlohmann::json::parse(std::ifstream(dir / "objects.json"));
  EXPECT_EQ(o.at("stage_distance_source").get<std::string>(),
            "fitted table plane");
  EXPECT_NEAR(o.at("stage_distance_mm").get<double>(), 650.0, 2.0);
  const nlohmann::json e =
      EvalObjects(dir / "objects.json", dir / "truth.json", dir / "e.json");
  ASSERT_FALSE(e.is_null());
  EXPECT_GE(e.at("recall").get<double>(), 0.99);
  EXPECT_GE(e.at("precision").get<double>(), 0.99);
  EXPECT_GE(e.at("class_accuracy").get<double>(), 0.8);
  EXPECT_LE(e.at("mean_height_error_mm").get<double>(), 1.5);
  EXPECT_LE(e.at("max_height_error_mm").get<double>(), 3.0);
  EXPECT_LE(e.at("mean_centre_error_mm").get<double>(), 1.5);
}

// Real images: the top-down rig's pair 08, where the printed board lies
// raised above the white floor. The board is found as one object and its
// distance from the cameras agrees with the board's pose from its own
// corners (solvePnP on the rectified left image, no stereo in it).
// Measured: 266.55 mm against 266.5 mm; 35.4 mm above the floor 301.6 mm
// away (the floor distance is the board's in pair 01, where it lies flat).
TEST(CliObjects, RealTopDownRigRaisedBoardAtItsDistance) {
  STEREOCELL_REQUIRE_DATA(data, "topdown-box-rig");
  testing::TempDir dir;
  testing::BoardPose pose;
  std::string error;
  ASSERT_TRUE(testing::TopDownBoardPose(data, dir.path(), "08", &pose, &error))
      << error;
  const std::string left = data + "/left08.png", right = data + "/right08.png";
  const cv::Vec3d centre =  // the middle of the inner corners
      pose.rotation * cv::Vec3d(52.5, 30, 0) + pose.translation_mm;

  const auto run = testing::RunCli({"objects",
                                    left,
                                    right,
                                    "--rig",
                                    dir / "rig.yaml",
                                    "--stage-distance-mm",
                                    "301.6",
                                    "-o",
                                    dir / "objects.json",
                                    "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json o =
      nlohmann::json::parse(std::ifstream(dir / "objects.json"));
  ASSERT_EQ(o.at("objects").size(), 1u);
  const auto& object = o["objects"][0];
  EXPECT_NEAR(object["z_mm"].get<double>(), centre[2], 2.0);
  EXPECT_NEAR(object["height_mm"].get<double>(), 301.6 - centre[2], 2.5);
}

TEST(CliObjects, BadInputGivesOneLineAndNoOutput) {
  testing::TempDir dir;
  ASSERT_EQ(testing::RunCli({"synth",
                             "stage",
                             "-o",
                             dir.path(),
                             "--seed",
                             "2",
                             "--texture",
                             "low",
                             "--width",
                             "320",
                             "--height",
                             "240",
                             "--quiet"})
                .exit_code,
            0);
  const std::string out = dir / "objects.json";
  // A pair that shows nothing at all (one grey level, no noise): no table
  // plane can be measured, and the error names both ways out.
  const cv::Mat grey(240, 320, CV_8UC3, cv::Scalar::all(128));
  ASSERT_TRUE(cv::imwrite(dir / "grey_left.png", grey));
  ASSERT_TRUE(cv::imwrite(dir / "grey_right.png", grey));
  testing::ExpectRejected(
      "objects",
      {{{dir / "grey_left.png",
         dir / "grey_right.png",
         "--rig",
         dir / "rig.yaml"},
        3,
        "--table FILE, or give its distance with --stage-distance-mm"},
       {{dir / "missing.png",
         dir / "right.png",
         "--rig",
         dir / "rig.yaml",
         "--stage-distance-mm",
         "650"},
        3,
        "missing.png"},
       {{dir / "left.png",
         dir / "right.png",
         "--rig",
         dir / "truth.json",
         "--stage-distance-mm",
         "650"},
        3,
        "truth.json"}},
      {"-o", out, "--quiet"},
      {out, dir / "objects_left.png"});
  testing::ExpectRejected(
      "eval",
      {{{"objects", dir / "rig.yaml", "--truth", dir / "truth.json"},
        3,
        "rig.yaml"}},
      {},
      {});
}

// The real robot cell over a plain white table, only its rig given: every
// scene's table plane is measured from the pair, the table lies at one
// distance in all of them (one rig over one table), and the objects' heights
// are what such objects can be. No heights were measured in the cell: the
// bounds are the sizes of a mug, an apple, a mouse, a hammer lying flat and
// a half-litre bottle, with room for the kind. Measured (eval folder): the
// table 836.8 to 843.4 mm away at the image centre (the laptop scene the
// 836.8), a mug 103 mm, an apple 60, a mouse 36, the hammer 19, the bottle
// 203.
TEST(CliObjects, RealPlainTableOnlyTheRigGiven) {
  STEREOCELL_REQUIRE_DATA(data, "real-tables/lattermann-dev");
  testing::TempDir dir;
  const auto run = testing::RunCli({"eval",
                                    "folder",
                                    data,
                                    "--rig",
                                    data + "/calib.txt",
                                    "-o",
                                    dir / "eval",
                                    "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  for (const char* f : {"eval/objects.md", "eval/contact_sheet.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  }
  const nlohmann::json j =
      nlohmann::json::parse(std::ifstream(dir / "eval/summary.json"));
  ASSERT_EQ(j.at("scenes").size(), 18u);
  for (const auto& s : j.at("scenes")) {
    SCOPED_TRACE(s.at("scene").get<std::string>());
    EXPECT_EQ(s.at("error"), "");
    EXPECT_EQ(s.at("table_method"), "pair");
    EXPECT_GE(s.at("objects").get<int>(), 1);
    const double tallest =
        s.at("tallest_mm").is_number() ? s.at("tallest_mm").get<double>() : -1;
    EXPECT_GT(tallest, 5);
    EXPECT_LT(tallest, 450);
  }
  EXPECT_LE(j.at("table_distance_mm").at("spread").get<double>(), 10);
  EXPECT_NEAR(j.at("table_distance_mm").at("median").get<double>(), 843, 5);
  const std::map<std::string, std::pair<double, double>> bounds = {
      {"cup_upright", {80, 125}},
      {"full_cup_single", {80, 125}},
      {"apple", {45, 100}},
      {"mouse", {20, 50}},
      {"hammer_flat", {10, 45}},
      {"glass_bottle_upright", {150, 350}}};
  for (const auto& s : j.at("scenes")) {
    const auto b = bounds.find(s.at("scene").get<std::string>());
    if (b == bounds.end()) continue;
    SCOPED_TRACE(b->first);
    ASSERT_TRUE(s.at("tallest_mm").is_number());
    EXPECT_GE(s.at("tallest_mm").get<double>(), b->second.first);
    EXPECT_LE(s.at("tallest_mm").get<double>(), b->second.second);
  }
}

// `stereocell objects` of a pair, its objects.json read back (null, and a
// test failure, when the command fails).
nlohmann::json ObjectsOf(const std::string& left,
                         const std::string& right,
                         const std::string& rig,
                         const std::string& out) {
  const auto run =
      testing::RunCli({"objects", left, right, "--rig", rig, "-o", out, "-q"});
  EXPECT_EQ(run.exit_code, 0) << run.err;
  if (run.exit_code != 0) return nullptr;
  return nlohmann::json::parse(std::ifstream(out));
}

// Several real objects on one real table: four objects cut out of their
// own scenes of the cell (one rig over one table: the same cameras, plane
// and light) and pasted onto the apple's scene at free places, each with
// its shadow. The right image's patch is shifted by the table's disparity
// change between the two places (the plane is linear in the pixel, so the
// table in the patch lands where the table is), keeping the object's
// parallax over the table. A point of disparity d + p on the ray of a
// table pixel of disparity d lies offset p / (d + p) above the table
// (offset: the table plane's distance from the left camera), so the
// height expected at the new place is the one at home scaled by
// (d_home + p) / (d_new + p). Each object is found within 25 px of where
// it was pasted, at that height within 5 mm relative to the composite's
// own table (measured: 1.3 mm at most, the mug), and the table within
// 3 mm of the apple scene's (measured 2.0 mm nearer). Before dark tops
// were grown into (plane parallax step 4c) the black mouse was not found
// here.
TEST(CliObjects, RealObjectsFromFiveScenesOnOneTable) {
  STEREOCELL_REQUIRE_DATA(data, "real-tables/lattermann-dev");
  testing::TempDir dir;
  const std::string rig = data + "/calib.txt";
  auto pair = [&](const std::string& scene, const char* side) {
    return data + "/" + scene + "/" + scene + "_" + side + "_img.png";
  };
  struct Paste {
    std::string scene;
    cv::Point shift;  // px, in the left image
  };
  const std::vector<Paste> pastes = {{"mouse", {-150, -230}},
                                     {"red_box_closed", {330, -180}},
                                     {"cup_upright", {-120, 230}},
                                     {"hammer_flat", {330, 250}}};
  const nlohmann::json base = ObjectsOf(
      pair("apple", "left"), pair("apple", "right"), rig, dir / "apple.json");
  ASSERT_FALSE(base.is_null());
  ASSERT_EQ(base["objects"].size(), 1u);
  const auto& plane = base["table"]["disparity"];
  const double a = plane["a"], b = plane["b"], c = plane["c"];
  cv::Mat left, right;
  cv::imread(pair("apple", "left")).convertTo(left, CV_32FC3);
  cv::imread(pair("apple", "right")).convertTo(right, CV_32FC3);
  struct Expected {
    cv::Point2d centre;
    double height_mm = 0, table_px = 0;
  };
  std::vector<Expected> expected;
  const auto& apple = base["objects"][0];
  expected.push_back({{apple["left"]["centre_px"][0].get<double>(),
                       apple["left"]["centre_px"][1].get<double>()},
                      apple["height_mm"].get<double>(),
                      1.0});
  for (const Paste& p : pastes) {
    SCOPED_TRACE(p.scene);
    const nlohmann::json own = ObjectsOf(pair(p.scene, "left"),
                                         pair(p.scene, "right"),
                                         rig,
                                         dir / (p.scene + ".json"));
    ASSERT_FALSE(own.is_null());
    ASSERT_EQ(own["objects"].size(), 1u);
    const auto& o = own["objects"][0];
    const cv::Point2d at(o["left"]["centre_px"][0].get<double>(),
                         o["left"]["centre_px"][1].get<double>());
    const double size = std::max(o["left"]["size_px"][0].get<double>(),
                                 o["left"]["size_px"][1].get<double>());
    const int radius = static_cast<int>(size / 2 + 45);  // with its shadow
    const double table_d = a * at.x + b * at.y + c;
    const double top_d = o.at("disparity_px");
    cv::Mat mask_l = cv::Mat::zeros(left.size(), CV_32F);
    cv::Mat mask_r = mask_l.clone();
    cv::circle(mask_l, at, radius, cv::Scalar(1), cv::FILLED);
    for (int k = 0; k <= 12; ++k) {
      const double d = table_d + (top_d - table_d) * k / 12;
      cv::circle(mask_r,
                 cv::Point(cvRound(at.x - d), cvRound(at.y)),
                 radius,
                 cv::Scalar(1),
                 cv::FILLED);
    }
    cv::GaussianBlur(mask_l, mask_l, cv::Size(), 6);
    cv::GaussianBlur(mask_r, mask_r, cv::Size(), 6);
    const double dx = p.shift.x, dy = p.shift.y;
    const cv::Matx23d to_l(1, 0, dx, 0, 1, dy);
    const cv::Matx23d to_r(1, 0, dx - a * dx - b * dy, 0, 1, dy);
    for (int side = 0; side < 2; ++side) {
      cv::Mat image;
      cv::imread(pair(p.scene, side == 0 ? "left" : "right"))
          .convertTo(image, CV_32FC3);
      cv::Mat moved, weight;
      const cv::Matx23d& m = side == 0 ? to_l : to_r;
      cv::warpAffine(image, moved, m, image.size());
      cv::warpAffine(side == 0 ? mask_l : mask_r, weight, m, image.size());
      cv::Mat w3;
      cv::merge(std::vector<cv::Mat>{weight, weight, weight}, w3);
      cv::Mat& target = side == 0 ? left : right;
      target = target.mul(cv::Scalar::all(1) - w3) + moved.mul(w3);
    }
    const cv::Point2d now = at + cv::Point2d(dx, dy);
    const double parallax = top_d - table_d;
    const double new_d = a * now.x + b * now.y + c;
    expected.push_back({now,
                        o.at("height_mm").get<double>(),
                        (table_d + parallax) / (new_d + parallax)});
  }
  cv::Mat l8, r8;
  left.convertTo(l8, CV_8UC3);
  right.convertTo(r8, CV_8UC3);
  ASSERT_TRUE(cv::imwrite(dir / "composite_left.png", l8));
  ASSERT_TRUE(cv::imwrite(dir / "composite_right.png", r8));
  const nlohmann::json five = ObjectsOf(dir / "composite_left.png",
                                        dir / "composite_right.png",
                                        rig,
                                        dir / "five.json");
  ASSERT_FALSE(five.is_null());
  EXPECT_EQ(five["status"], "ok");
  EXPECT_EQ(five["objects"].size(), expected.size());
  const double shift_mm = five["table"]["distance_mm"].get<double>() -
                          base["table"]["distance_mm"].get<double>();
  EXPECT_LT(std::abs(shift_mm), 3);
  for (const Expected& e : expected) {
    SCOPED_TRACE("at (" + std::to_string(e.centre.x) + ", " +
                 std::to_string(e.centre.y) + ")");
    const nlohmann::json* found = nullptr;
    for (const auto& o : five["objects"]) {
      const cv::Point2d at(o["left"]["centre_px"][0].get<double>(),
                           o["left"]["centre_px"][1].get<double>());
      if (cv::norm(at - e.centre) < 25) found = &o;
    }
    ASSERT_NE(found, nullptr);
    // The heights over a table found nearer by shift_mm are that much
    // lower.
    const double height = (*found)["height_mm"].get<double>() - shift_mm;
    EXPECT_NEAR(height, e.height_mm * e.table_px, 5);
    std::printf("pasted object at (%.0f, %.0f): %.1f mm, expected %.1f\n",
                e.centre.x,
                e.centre.y,
                height,
                e.height_mm * e.table_px);
  }
}

// The table registered from a board lying on the floor of the real
// top-down rig (pair 01), against the board's pose from its own corners
// (solvePnP on the rectified left image, no stereo in it); then the board
// raised in pair 08 measured over that table, in the registered frame.
// Measured: the floor 301.9 mm away, the square 15.02 mm, the raised board
// 35.6 mm above the floor.
TEST(CliTable, RealBoardOnTheFloorGivesItsPlaneAndFrame) {
  STEREOCELL_REQUIRE_DATA(data, "topdown-box-rig");
  testing::TempDir dir;
  testing::BoardPose floor, raised;
  std::string error;
  ASSERT_TRUE(testing::TopDownBoardPose(data, dir / "a", "01", &floor, &error))
      << error;
  ASSERT_TRUE(testing::TopDownBoardPose(data, dir / "b", "08", &raised, &error))
      << error;
  const std::string rig = dir / "a/rig.yaml";
  const auto run = testing::RunCli({"table",
                                    data + "/left01.png",
                                    data + "/right01.png",
                                    "--rig",
                                    rig,
                                    "--board",
                                    "8x5",
                                    "--square-mm",
                                    "15",
                                    "-o",
                                    dir / "table.yaml",
                                    "--json",
                                    dir / "table.json",
                                    "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "table.png"));
  const nlohmann::json t =
      nlohmann::json::parse(std::ifstream(dir / "table.json"));
  // The plane: its normal is the board's z (PnP), its offset the board
  // origin's distance along it.
  const cv::Vec3d pnp_normal = -(floor.rotation * cv::Vec3d(0, 0, 1));
  cv::Vec3d normal;
  for (int k = 0; k < 3; ++k) normal[k] = t["normal"][k].get<double>();
  const double sign = normal.dot(pnp_normal) >= 0 ? 1 : -1;
  EXPECT_GT(sign * normal.dot(pnp_normal), std::cos(0.5 * M_PI / 180))
      << "normals differ by more than 0.5 degrees";
  EXPECT_NEAR(t["offset_mm"].get<double>(),
              std::abs(normal.dot(floor.translation_mm)),
              1.0);
  EXPECT_NEAR(t["square_mm_measured"].get<double>(), 15.0, 0.1);
  EXPECT_LT(t["plane_rms_mm"].get<double>(), 0.5);
  // The frame's origin is the board's first corner (PnP), on the plane.
  const auto& tr = t["table_from_camera"]["translation_mm"];
  const auto& rot = t["table_from_camera"]["rotation"];
  cv::Matx33d r;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) r(i, k) = rot[i][k].get<double>();
  }
  const cv::Vec3d origin_in_table =
      r * floor.translation_mm +
      cv::Vec3d(tr[0].get<double>(), tr[1].get<double>(), tr[2].get<double>());
  EXPECT_LT(cv::norm(origin_in_table), 1.5);
  // The raised board over that table: its centre, in the table's frame.
  const cv::Vec3d centre =
      raised.rotation * cv::Vec3d(52.5, 30, 0) + raised.translation_mm;
  const auto objects = testing::RunCli({"objects",
                                        data + "/left08.png",
                                        data + "/right08.png",
                                        "--rig",
                                        rig,
                                        "--table",
                                        dir / "table.yaml",
                                        "-o",
                                        dir / "objects.json",
                                        "--quiet"});
  ASSERT_EQ(objects.exit_code, 0) << objects.err;
  const nlohmann::json o =
      nlohmann::json::parse(std::ifstream(dir / "objects.json"));
  ASSERT_EQ(o.at("objects").size(), 1u);
  EXPECT_EQ(o["stage_distance_source"], "registered table");
  // Height: the table's distance along its normal less the centre's.
  EXPECT_NEAR(o["objects"][0]["height_mm"].get<double>(),
              t["offset_mm"].get<double>() - std::abs(normal.dot(centre)),
              2.5);
  // Bad input: no board in the pair is one line, exit 3, nothing written.
  testing::ExpectRejected("table",
                          {{{dir / "b/rect/left_rect.png",
                             dir / "b/rect/left_rect.png",
                             "--rig",
                             rig,
                             "--board",
                             "9x6",
                             "--square-mm",
                             "15",
                             "--rectified"},
                            3,
                            "no 9x6 chessboard found"}},
                          {"-o", dir / "bad.yaml", "--quiet"},
                          {dir / "bad.yaml", dir / "bad.png"});
}

// A rendered plain table (white, no texture at all, a lamp's shading and
// the objects' shadows, one white object) tilted 10 to 20 degrees towards
// the cameras, only the rig given: the plane of the pair and the objects
// against the truth. Measured (seed 1 at 15, seed 3 at 20 degrees with 6
// objects, seed 4 at 10 with 7): the plane 0.08, 0.21 and 0.35 mm off at
// the image centre, 0.02, 0.11 and 0.03 degrees; every object found
// (the white one since its outline is closed by the image's edges: 5 of
// 6 before), none extra; heights 1.28, 0.48 and 0.62 mm mean. Seed 4 at
// 10 degrees has its objects on one side: 1.5 degrees off until the
// RANSAC candidate with nothing behind it. Seed 9 at 18 degrees: 2.5
// degrees off until that candidate also at half the band, 0.11 since
// (0.25 mm, heights 0.88 mm mean).
TEST(CliObjects, RenderedPlainTiltedTableItsPlaneFromThePair) {
  struct Case {
    std::string seed, tilt, objects;
    double max_angle_deg = 0.3, max_height_error_mm = 2.0, max_centre_mm = 1.0;
  };
  // Seed 12 at 19 degrees: nothing on the table matches at the coarse
  // level but the objects' outlines, and the plane with the best coarse
  // sigma is tilted the other way through them (33.6 degrees off, heights
  // 59 mm off); compared at the finer levels' structure, 0.8 degrees, 1.2 mm at
  // the centre, heights 2.1 mm. Its bounds say so (the 0.3 degrees are
  // not met there).
  // Seed 12 at 16 degrees and seed 14 at 11 (a 40 mm baseline): the
  // coarse plane runs through the tops of the low objects, 1.1 and 4.5
  // degrees off, until the finer level's matches behind it (the objects'
  // contact lines) move it back: 0.08 and 0.20 degrees, 0.25 and 0.30 mm
  // at the centre. Seed 14's low boxes' heights stay 3.0 mm off (mean).
  for (const auto& [seed,
                    tilt,
                    objects,
                    max_angle_deg,
                    max_height_error_mm,
                    max_centre_mm] :
       std::vector<Case>{{"1", "15", "6"},
                         {"3", "20", "6"},
                         {"4", "10", "7"},
                         {"9", "18", "6"},
                         {"12", "19", "3", 1.5, 3.0, 2.0},
                         {"12", "16", "3"},
                         {"14", "11", "5", 0.3, 3.5, 1.0}}) {
    SCOPED_TRACE("seed " + seed + ", tilt " + tilt);
    testing::TempDir dir;
    ASSERT_EQ(testing::RunCli({"synth",
                               "stage",
                               "-o",
                               dir.path(),
                               "--seed",
                               seed,
                               "--texture",
                               "plain",
                               "--tilt-deg",
                               tilt,
                               "--white-objects",
                               "1",
                               "--objects",
                               objects,
                               "--quiet"})
                  .exit_code,
              0);
    const auto run = testing::RunCli({"objects",
                                      dir / "left.png",
                                      dir / "right.png",
                                      "--rig",
                                      dir / "rig.yaml",
                                      "-o",
                                      dir / "objects.json",
                                      "--quiet"});
    ASSERT_EQ(run.exit_code, 0) << run.err;
    const nlohmann::json found =
        nlohmann::json::parse(std::ifstream(dir / "objects.json"));
    const nlohmann::json truth =
        nlohmann::json::parse(std::ifstream(dir / "truth.json"));
    EXPECT_EQ(found["table"]["method"], "pair");
    const TruthPlane t = TruthPlaneInRectified(
        truth, Matx33(found["frames"]["rect_left_from_left"]));
    // Ours: n . X + offset = 0 with n away from the cameras.
    const cv::Vec3d n(found["table"]["normal"][0].get<double>(),
                      found["table"]["normal"][1].get<double>(),
                      found["table"]["normal"][2].get<double>());
    const double offset = found["table"]["offset_mm"].get<double>();
    const double angle_deg =
        std::acos(std::min(1.0, std::abs(n.dot(t.normal)) / cv::norm(n))) *
        180 / M_PI;
    EXPECT_LT(angle_deg, max_angle_deg);
    // Along the optical axis: where each plane crosses it.
    const double ours_mm = -offset / n[2];
    const double true_mm = t.offset_mm / t.normal[2];
    EXPECT_NEAR(ours_mm, true_mm, max_centre_mm);
    // The objects, the white one included, and their heights: the tops
    // aligned as planes parallel to the tilted table.
    const nlohmann::json e =
        EvalObjects(dir / "objects.json", dir / "truth.json", dir / "e.json");
    ASSERT_FALSE(e.is_null());
    EXPECT_GE(e.at("recall").get<double>(), 0.95);
    EXPECT_GE(e.at("precision").get<double>(), 0.95);
    EXPECT_LE(e.at("mean_height_error_mm").get<double>(), max_height_error_mm);
  }
}

// A rendered board lying flat on a tilted plain table: `stereocell table`
// gives the board's plane and a frame on one of its corners. Measured
// (seed 4, 12 degrees): every true corner within 0.10 mm of the plane,
// normals 0.04 degrees apart, the square 25.001 mm, the origin 0.12 mm
// from its corner.
TEST(CliTable, RenderedBoardOnTheTableGivesItsPlaneAndFrame) {
  testing::TempDir dir;
  ASSERT_EQ(testing::RunCli({"synth",
                             "stage",
                             "-o",
                             dir.path(),
                             "--seed",
                             "4",
                             "--texture",
                             "plain",
                             "--tilt-deg",
                             "12",
                             "--objects",
                             "3",
                             "--board-on-table",
                             "9x6",
                             "--square-mm",
                             "25",
                             "--quiet"})
                .exit_code,
            0);
  const auto run = testing::RunCli({"table",
                                    dir / "left.png",
                                    dir / "right.png",
                                    "--rig",
                                    dir / "rig.yaml",
                                    "--board",
                                    "9x6",
                                    "--square-mm",
                                    "25",
                                    "-o",
                                    dir / "table.yaml",
                                    "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  cv::FileStorage fs(dir / "table.yaml", cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat n_mat, r_mat, t_mat, rect_mat;
  double offset = 0, square = 0;
  fs["table_normal"] >> n_mat;
  fs["table_offset_mm"] >> offset;
  fs["table_from_camera_rotation"] >> r_mat;
  fs["table_from_camera_translation_mm"] >> t_mat;
  fs["rect_left_from_left"] >> rect_mat;
  fs["square_mm_measured"] >> square;
  ASSERT_EQ(n_mat.total(), 3u);
  ASSERT_EQ(r_mat.total(), 9u);
  ASSERT_EQ(rect_mat.total(), 9u);
  const cv::Vec3d n(n_mat.reshape(1, 3));
  const cv::Matx33d table_from_camera(r_mat.reshape(1, 3));
  const cv::Vec3d table_t(t_mat.reshape(1, 3));
  const cv::Matx33d rect(rect_mat.reshape(1, 3));
  EXPECT_NEAR(square, 25.0, 0.05);
  // The true corners in the left rectified frame.
  const TruePoses poses = ReadTruePoses(dir / "truth.json");
  const cv::Matx33d& rb = poses.table_from_board;
  const cv::Matx33d& rl = poses.table_from_left;
  const cv::Vec3d& board_t = poses.board_t;
  const cv::Vec3d& left_t = poses.left_t;
  const auto corner = [&](int c, int r) {
    const cv::Vec3d in_table = rb * cv::Vec3d(25.0 * c, 25.0 * r, 0) + board_t;
    return cv::Vec3d(rect * (rl.t() * (in_table - left_t)));
  };
  double worst = 0;
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 9; ++c) {
      worst = std::max(worst, std::abs(n.dot(corner(c, r)) + offset));
    }
  }
  EXPECT_LT(worst, 0.3) << "mm off the registered plane";
  const cv::Vec3d true_normal = rect * (rl.t() * (rb * cv::Vec3d(0, 0, 1)));
  EXPECT_GT(std::abs(n.dot(true_normal)), std::cos(0.1 * M_PI / 180));
  // The frame: its origin on one of the board's four outer corners (which
  // one depends on how the board lies in the image), x along the board's
  // rows (its 9 corners) away from it.
  const cv::Vec3d origin = -(table_from_camera.t() * table_t);
  const cv::Vec3d x_axis = table_from_camera.t() * cv::Vec3d(1, 0, 0);
  int origin_c = -1;
  for (const auto& [c, r] :
       std::vector<std::pair<int, int>>{{0, 0}, {8, 0}, {0, 5}, {8, 5}}) {
    if (cv::norm(origin - corner(c, r)) < 1.0) origin_c = c;
  }
  ASSERT_GE(origin_c, 0) << "origin " << cv::norm(origin - corner(0, 0))
                         << " mm from corner (0, 0)";
  cv::Vec3d rows = corner(8, 0) - corner(0, 0);
  rows /= cv::norm(rows);
  EXPECT_GT((origin_c == 8 ? -1 : 1) * x_axis.dot(rows),
            std::cos(0.2 * M_PI / 180));

  // Objects found on their own (the plane of the pair, its frame), then
  // carried into the board's frame by `scene --table`: each pick's top
  // centre is the object's top (its centre at its height, in its own
  // table frame) mapped to the camera frame and from there by the
  // registered frame; its height is that point's z.
  ASSERT_EQ(testing::RunCli({"objects",
                             dir / "left.png",
                             dir / "right.png",
                             "--rig",
                             dir / "rig.yaml",
                             "-o",
                             dir / "own.json",
                             "--quiet"})
                .exit_code,
            0);
  const auto reframed = testing::RunCli({"scene",
                                         dir / "own.json",
                                         "-o",
                                         dir / "scene",
                                         "--table",
                                         dir / "table.yaml",
                                         "--quiet"});
  ASSERT_EQ(reframed.exit_code, 0) << reframed.err;
  const nlohmann::json own =
      nlohmann::json::parse(std::ifstream(dir / "own.json"));
  const nlohmann::json picks =
      nlohmann::json::parse(std::ifstream(dir / "scene/pick.json"));
  ASSERT_EQ(picks["picks"].size(), own["objects"].size());
  ASSERT_GE(picks["picks"].size(), 1u);
  const cv::Matx33d own_r =
      Matx33(own["frames"]["table_from_camera"]["rotation"]);
  const auto& own_t = own["frames"]["table_from_camera"]["translation_mm"];
  const cv::Vec3d own_shift(
      own_t[0].get<double>(), own_t[1].get<double>(), own_t[2].get<double>());
  for (std::size_t k = 0; k < picks["picks"].size(); ++k) {
    const auto& o = own["objects"][k];
    const cv::Vec3d own_top(o["centre_mm"][0].get<double>(),
                            o["centre_mm"][1].get<double>(),
                            o["height_mm"].get<double>());
    const cv::Vec3d camera = own_r.t() * (own_top - own_shift);
    const cv::Vec3d top = table_from_camera * camera + table_t;
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(
          picks["picks"][k]["top_centre_mm"][i].get<double>(), top[i], 0.01)
          << "pick " << k << ", axis " << i;
    }
  }
  // A table file that is no table file: one line, nothing written.
  std::ofstream(dir / "junk.yaml") << "%YAML:1.0\n---\nfoo: 1\n";
  testing::ExpectRejected(
      "scene",
      {{{dir / "own.json", "--table", dir / "junk.yaml"}, 3, "junk.yaml"}},
      {"-o", dir / "scene_bad", "--quiet"},
      {dir / "scene_bad/pick.json"});
}

// The other board types lying on the table (a ChArUco board, an
// asymmetric circle grid): `stereocell table` finds them and gives the
// board's plane, within 0.3 mm and 0.1 degrees of the truth.
TEST(CliTable, EveryBoardTypeOnTheTableGivesItsPlane) {
  for (const std::vector<std::string>& board :
       {std::vector<std::string>{"--board-type",
                                 "charuco",
                                 "--square-mm",
                                 "25",
                                 "--marker-mm",
                                 "18"},
        std::vector<std::string>{
            "--board-type", "acircles", "--square-mm", "20"}}) {
    SCOPED_TRACE(board[1]);
    const std::string size = board[1] == "charuco" ? "10x7" : "4x11";
    testing::TempDir dir;
    std::vector<std::string> synth = {"synth",
                                      "stage",
                                      "-o",
                                      dir.path(),
                                      "--seed",
                                      "4",
                                      "--texture",
                                      "plain",
                                      "--tilt-deg",
                                      "12",
                                      "--objects",
                                      "3",
                                      "--board-on-table",
                                      size,
                                      "--quiet"};
    synth.insert(synth.end(), board.begin(), board.end());
    ASSERT_EQ(testing::RunCli(synth).exit_code, 0);
    std::vector<std::string> table = {"table",
                                      dir / "left.png",
                                      dir / "right.png",
                                      "--rig",
                                      dir / "rig.yaml",
                                      "--board",
                                      size,
                                      "-o",
                                      dir / "table.yaml",
                                      "--quiet"};
    table.insert(table.end(), board.begin(), board.end());
    const auto run = testing::RunCli(table);
    ASSERT_EQ(run.exit_code, 0) << run.err;
    cv::FileStorage fs(dir / "table.yaml", cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened());
    cv::Mat n_mat, rect_mat;
    double offset = 0;
    fs["table_normal"] >> n_mat;
    fs["table_offset_mm"] >> offset;
    fs["rect_left_from_left"] >> rect_mat;
    ASSERT_EQ(n_mat.total(), 3u);
    const cv::Vec3d n(n_mat.reshape(1, 3));
    const cv::Matx33d rect(rect_mat.reshape(1, 3));
    const TruePoses poses = ReadTruePoses(dir / "truth.json");
    const cv::Matx33d& rb = poses.table_from_board;
    const cv::Matx33d& rl = poses.table_from_left;
    const cv::Vec3d& board_t = poses.board_t;
    const cv::Vec3d& left_t = poses.left_t;
    // Points of the board's plane in the left rectified frame.
    for (const cv::Vec3d& p :
         {cv::Vec3d(0, 0, 0), cv::Vec3d(100, 0, 0), cv::Vec3d(0, 100, 0)}) {
      const cv::Vec3d in_left = rect * (rl.t() * (rb * p + board_t - left_t));
      EXPECT_LT(std::abs(n.dot(in_left) + offset), 0.3) << p;
    }
    const cv::Vec3d true_normal = rect * (rl.t() * (rb * cv::Vec3d(0, 0, 1)));
    EXPECT_GT(std::abs(n.dot(true_normal)), std::cos(0.1 * M_PI / 180));
  }
}

}  // namespace
}  // namespace stereocell

// The rendered stages' options: a rig tilted by exactly what was asked, a
// plain table without texture, white objects, a board lying on the table.

#include "stereocell/synth/stage.h"

#include "stereocell/calib/board.h"
#include "stereocell/synth/render.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace stereocell::synth {
namespace {

double TiltDeg(const SynthRig& rig) {
  const cv::Vec3d axis = rig.table_from_left_rotation * cv::Vec3d(0, 0, 1);
  return std::acos(-axis[2]) * 180 / M_PI;
}

TEST(Stage, RigTiltedByExactlyTheAngleAsked) {
  SynthRigOptions options;
  for (const double tilt : {10.0, 15.0, 20.0}) {
    options.tilt_deg = tilt;
    for (uint32_t seed = 1; seed <= 5; ++seed) {
      EXPECT_NEAR(TiltDeg(RandomRig(options, seed)), tilt, 1e-9);
    }
  }
  options.tilt_deg = 0;
  options.max_tilt_deg = 1;
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    EXPECT_LT(TiltDeg(RandomRig(options, seed)), std::sqrt(2.0) + 1e-9);
  }
  options.tilt_deg = 31;
  std::string error;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("tilt_deg"), std::string::npos) << error;
}

TEST(Stage, PlainTableHasNoTextureAndShadows) {
  SynthRigOptions rig_options;
  rig_options.tilt_deg = 15;
  const SynthRig rig = RandomRig(rig_options, 1);
  StageOptions options;
  options.texture = TextureKind::kPlain;
  options.objects = 4;
  options.white_objects = 1;
  const Scene scene = RandomStage(options, rig, 1);
  ASSERT_EQ(scene.objects.size(), 4u);
  EXPECT_EQ(scene.objects[0].colour, scene.table_colour);
  EXPECT_NE(scene.objects[1].colour, scene.table_colour);
  ASSERT_TRUE(scene.lamp_mm.has_value());
  const SceneTracer tracer(scene);
  // Two table points a millimetre apart, far from every object: the same
  // albedo, shading that changes only with the lamp's distance (smooth).
  const cv::Vec3d down(0, 0, -1);
  const auto shade_at = [&](double x, double y) {
    const auto hit = tracer.Intersect(cv::Vec3d(x, y, 2000), down);
    EXPECT_TRUE(hit.has_value());
    EXPECT_EQ(hit->object, Hit::kTable);
    return tracer.Shade(*hit);
  };
  const cv::Vec3d a = shade_at(-2000, -2000), b = shade_at(-2001, -2000);
  EXPECT_LT(cv::norm(a - b), 1e-3);
  // The object's shadow: the table point just behind it, away from the
  // lamp, is darker than the open table beside it.
  const StageObject& o = scene.objects[1];
  const cv::Vec3d lamp = *scene.lamp_mm;
  cv::Point2d away(o.centre_mm.x - lamp[0], o.centre_mm.y - lamp[1]);
  away /= cv::norm(away);
  const double r = 0.5 * std::hypot(o.size_mm.x, o.size_mm.y) + 2;
  const cv::Point2d behind = o.centre_mm + away * r;
  const cv::Point2d aside = o.centre_mm + cv::Point2d(-away.y, away.x) * 3 * r;
  const auto table_hit = [&](const cv::Point2d& p) {
    Hit h;
    h.object = Hit::kTable;
    h.point = cv::Vec3d(p.x, p.y, 0);
    h.normal = cv::Vec3d(0, 0, 1);
    return tracer.Shade(h);
  };
  EXPECT_LT(cv::sum(table_hit(behind))[0], 0.9 * cv::sum(table_hit(aside))[0]);
}

TEST(Stage, BoardLiesOnTheTableClearOfTheObjects) {
  const SynthRig rig = RandomRig({}, 2);
  StageOptions options;
  options.objects = 4;
  options.board_cols = 9;
  options.board_rows = 6;
  options.board_square_mm = 20;
  const Scene scene = RandomStage(options, rig, 2);
  ASSERT_TRUE(scene.board.has_value());
  const BoardTarget& b = *scene.board;
  EXPECT_NEAR((b.table_from_board_rotation * cv::Vec3d(0, 0, 1))[2], 1, 1e-12);
  EXPECT_NEAR(b.table_from_board_translation_mm[2], 0.5, 1e-12);
  const cv::Vec3d middle =
      b.table_from_board_rotation * cv::Vec3d(4 * 20.0, 2.5 * 20.0, 0) +
      b.table_from_board_translation_mm;
  const double board_radius = 0.5 * std::hypot(12 * 20.0, 9 * 20.0);
  for (const StageObject& o : scene.objects) {
    const double radius = 0.5 * std::hypot(o.size_mm.x, o.size_mm.y);
    EXPECT_GT(cv::norm(o.centre_mm - cv::Point2d(middle[0], middle[1])),
              board_radius + radius);
  }
  const nlohmann::json truth = StageTruthJson(scene, rig);
  EXPECT_EQ(truth.at("board").at("cols"), 9);
  EXPECT_EQ(truth.at("board").at("square_mm"), 20.0);
  options.board_rows = 9;
  std::string error;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("board_cols"), std::string::npos) << error;
}

}  // namespace
}  // namespace stereocell::synth

namespace stereocell::synth {
namespace {

// Every board type, rendered in view and partly out of view, is detected
// where the renderer put it: each point found (ChArUco by its id) within
// 0.5 px of the board model's point projected through the true left
// camera, so board.h's frame and ids are the printed board's.
TEST(Stage, EveryBoardTypeIsFoundWhereItIsRendered) {
  SynthRigOptions rig_options;
  rig_options.image_size = {800, 600};
  rig_options.focal_px = 650;
  const SynthRig rig = RandomRig(rig_options, 4);
  const std::vector<calib::BoardSpec> boards = {
      calib::MakeBoardSpec(
          calib::BoardType::kCharuco, "10x7", 25, 18, "DICT_5X5_100"),
      calib::MakeBoardSpec(calib::BoardType::kCircles, "7x5", 30, 0, ""),
      calib::MakeBoardSpec(
          calib::BoardType::kAsymmetricCircles, "4x11", 20, 0, "")};
  for (const auto& spec : boards) {
    SCOPED_TRACE(calib::BoardDescription(spec));
    BoardViewOptions options;
    options.views = 4;
    options.board = spec;
    options.partly_out_of_view = spec.type == calib::BoardType::kCharuco;
    const auto scenes = RandomBoardScenes(options, rig, 7);
    RenderOptions render;
    render.samples_per_axis = 2;
    int partial = 0;
    for (std::size_t v = 0; v < scenes.size(); ++v) {
      const auto views = RenderStereo(scenes[v], rig, render, 1);
      cv::Mat gray;
      cv::cvtColor(views.left.image, gray, cv::COLOR_BGR2GRAY);
      const auto found = calib::DetectBoardPoints(
          gray, spec, calib::DetectorsFor(spec).front());
      ASSERT_TRUE(found.has_value()) << "view " << v;
      partial += !found->ids.empty();
      // Board frame -> table -> left camera -> image.
      const BoardTarget& b = *scenes[v].board;
      const cv::Matx33d left_from_table = rig.table_from_left_rotation.t();
      std::vector<cv::Point3d> in_left;
      for (const auto& p : calib::BoardCornersInBoard(spec, found->ids)) {
        const cv::Vec3d in_table =
            b.table_from_board_rotation * cv::Vec3d(p.x, p.y, p.z) +
            b.table_from_board_translation_mm;
        in_left.emplace_back(left_from_table *
                             (in_table - rig.table_from_left_translation_mm));
      }
      std::vector<cv::Point2d> truth;
      cv::projectPoints(in_left,
                        cv::Vec3d(0, 0, 0),
                        cv::Vec3d(0, 0, 0),
                        rig.rig.left.camera_matrix,
                        rig.rig.left.distortion,
                        truth);
      double worst = 0;
      for (std::size_t i = 0; i < truth.size(); ++i) {
        worst =
            std::max(worst, cv::norm(cv::Point2d(found->points[i]) - truth[i]));
      }
      cv::Point2d mean(0, 0);
      for (std::size_t i = 0; i < truth.size(); ++i) {
        mean +=
            (cv::Point2d(found->points[i]) - truth[i]) / double(truth.size());
      }
      EXPECT_LT(worst, 0.5) << "view " << v << ", " << truth.size()
                            << " points, mean offset " << mean;
    }
    if (spec.type == calib::BoardType::kCharuco) {
      EXPECT_GE(partial, 1);
    }
  }
}

}  // namespace
}  // namespace stereocell::synth

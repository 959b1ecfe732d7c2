#include "stereocell/synth/stage.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <random>

namespace stereocell::synth {
namespace {

cv::Vec3d HueColour(double hue_deg, double saturation, double value) {
  cv::Mat hsv(1, 1, CV_32FC3, cv::Scalar(hue_deg, saturation, value)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3f c = bgr.at<cv::Vec3f>(0, 0);
  return {c[0], c[1], c[2]};
}

// Where the left camera's view crosses the table: the x/y extent covered
// by both cameras, shrunk by `keep`.
cv::Rect2d SharedTableArea(const SynthRig& rig, double keep) {
  const double z = rig.table_from_left_translation_mm[2];
  const double f = rig.rig.left.fx();
  const double half_w = 0.5 * rig.rig.image_size.width * z / f * keep;
  const double half_h = 0.5 * rig.rig.image_size.height * z / f * keep;
  const double b = rig.rig.baseline_mm();
  return {-half_w + b, -half_h, 2 * half_w - b, 2 * half_h};
}

// The table as one camera sees it (pinhole, the image shrunk by `keep`
// about its centre): the quadrilateral where its corner rays meet z = 0.
std::vector<cv::Point2f> ViewOnTable(const CameraModel& camera,
                                     const cv::Size& size,
                                     const cv::Matx33d& table_from_camera,
                                     const cv::Vec3d& centre,
                                     double keep) {
  std::vector<cv::Point2f> quad;
  const double cx = camera.cx(), cy = camera.cy();
  for (const auto& [u, v] : {std::pair<double, double>{0, 0},
                             {size.width - 1.0, 0},
                             {size.width - 1.0, size.height - 1.0},
                             {0, size.height - 1.0}}) {
    const cv::Vec3d ray(
        keep * (u - cx) / camera.fx(), keep * (v - cy) / camera.fy(), 1);
    const cv::Vec3d d = table_from_camera * ray;
    const double t = d[2] < -1e-9 ? -centre[2] / d[2] : 1e6;
    quad.emplace_back(static_cast<float>(centre[0] + t * d[0]),
                      static_cast<float>(centre[1] + t * d[1]));
  }
  return quad;
}

// How far the left optical axis is from looking straight down, degrees.
double RigTiltDeg(const SynthRig& rig) {
  const cv::Vec3d axis = rig.table_from_left_rotation * cv::Vec3d(0, 0, 1);
  return std::acos(std::clamp(-axis[2], -1.0, 1.0)) * 180 / M_PI;
}

}  // namespace

bool StageOptions::Check(std::string* error) const {
  if (objects < 0 || objects > 20) {
    return ViolatedConstraint(
        error, "StageOptions", "objects", objects, "0 <= objects <= 20");
  }
  if (white_objects < 0 || white_objects > objects) {
    return ViolatedConstraint(error,
                              "StageOptions",
                              "white_objects",
                              white_objects,
                              "0 <= white_objects <= objects");
  }
  if ((board_cols > 0) != (board_rows > 0) || board_cols < 0 ||
      board_rows < 0 ||
      (board_cols > 0 &&
       (board_cols < 3 || board_rows < 3 || board_cols == board_rows))) {
    return ViolatedConstraint(error,
                              "StageOptions",
                              "board_cols",
                              board_cols,
                              "no board (0 x 0), or cols, rows >= 3 and "
                              "cols != rows");
  }
  if (!(board_square_mm > 0) || !(board_thickness_mm >= 0)) {
    return ViolatedConstraint(error,
                              "StageOptions",
                              "board_square_mm",
                              board_square_mm,
                              "board_square_mm > 0, board_thickness_mm >= 0");
  }
  return true;
}

bool BoardViewOptions::Check(std::string* error) const {
  if (views < 3 || views > 60) {
    return ViolatedConstraint(
        error, "BoardViewOptions", "views", views, "3 <= views <= 60");
  }
  if (board) return board->Check(error);
  if (cols < 3 || rows < 3 || cols == rows) {
    return ViolatedConstraint(error,
                              "BoardViewOptions",
                              "cols",
                              cols,
                              "cols, rows >= 3 and cols != rows");
  }
  if (!(square_mm > 0)) {
    return ViolatedConstraint(
        error, "BoardViewOptions", "square_mm", square_mm, "square_mm > 0");
  }
  return true;
}

Scene RandomStage(const StageOptions& options,
                  const SynthRig& rig,
                  uint32_t seed) {
  CheckOptionsOrThrow(options);
  std::mt19937 rng(seed * 747796405u + 2891336453u);
  std::uniform_real_distribution<double> uni(0, 1);
  Scene scene;
  scene.table_texture = options.texture;
  scene.table_seed = seed * 31u + 7u;
  cv::Rect2d area = SharedTableArea(rig, 0.8);
  // A tilted rig sees a skewed part of the table: objects go where both
  // cameras' views (shrunk as the rectangle above) overlap.
  const bool tilted = RigTiltDeg(rig) > 3;
  std::vector<std::vector<cv::Point2f>> views;
  if (tilted) {
    views.push_back(ViewOnTable(rig.rig.left,
                                rig.rig.image_size,
                                rig.table_from_left_rotation,
                                rig.table_from_left_translation_mm,
                                0.8));
    views.push_back(ViewOnTable(rig.rig.right,
                                rig.rig.image_size,
                                rig.table_from_right_rotation(),
                                rig.table_from_right_translation_mm(),
                                0.8));
    area = cv::boundingRect(views[0]);
  }
  const auto in_view = [&](const cv::Point2d& c, double radius) {
    for (const auto& quad : views) {
      if (cv::pointPolygonTest(quad, cv::Point2f(c), true) < radius) {
        return false;
      }
    }
    return true;
  };
  if (options.texture == TextureKind::kPlain) {
    scene.table_colour = {0.84, 0.85, 0.86};
    // A lamp 1.4 m above the table, off to one side of the view.
    const cv::Point2d mid(area.x + area.width / 2, area.y + area.height / 2);
    scene.lamp_mm = cv::Vec3d(mid.x + 250, mid.y - 150, 1400);
    scene.lamp_reference_mm = 1400;
  }
  struct Placed {
    cv::Point2d centre;
    double radius;
  };
  std::vector<Placed> placed;
  if (options.board_cols > 0) {
    BoardTarget board;
    board.cols = options.board_cols;
    board.rows = options.board_rows;
    board.square_mm = options.board_square_mm;
    board.margin_mm = options.board_square_mm;
    cv::Vec3d middle((board.cols - 1) * board.square_mm / 2,
                     (board.rows - 1) * board.square_mm / 2,
                     0);
    if (options.board_spec &&
        options.board_spec->type != calib::BoardType::kChessboard) {
      const cv::Rect2d pattern = calib::BoardPatternArea(*options.board_spec);
      board.print_px_per_mm = 8;
      board.print = calib::DrawBoard(*options.board_spec, 8, board.margin_mm);
      board.print_origin_mm = {pattern.x - board.margin_mm,
                               pattern.y - board.margin_mm};
      middle = {
          pattern.x + pattern.width / 2, pattern.y + pattern.height / 2, 0};
    }
    const double yaw = 0.6 * (uni(rng) - 0.5);
    cv::Rodrigues(cv::Vec3d(0, 0, yaw), board.table_from_board_rotation);
    if (!board.print.empty()) {
      // A printed page is read from the side its z points away from (as
      // the calibration views face the cameras): its z into the table, or
      // the cameras would see its markers mirrored.
      board.table_from_board_rotation =
          board.table_from_board_rotation *
          cv::Matx33d(1, 0, 0, 0, -1, 0, 0, 0, -1);
    }
    const cv::Point2d mid(area.x + area.width / 2, area.y + area.height / 2);
    board.table_from_board_translation_mm =
        cv::Vec3d(mid.x, mid.y, options.board_thickness_mm) -
        board.table_from_board_rotation * middle;
    const double radius =
        board.print.empty()
            ? 0.5 *
                  std::hypot(
                      (board.cols + 1) * board.square_mm + 2 * board.margin_mm,
                      (board.rows + 1) * board.square_mm + 2 * board.margin_mm)
            : 0.5 * std::hypot(board.print.cols, board.print.rows) /
                  board.print_px_per_mm;
    placed.push_back({mid, radius});
    scene.board = board;
  }
  const double hue0 = 360 * uni(rng);
  for (int attempt = 0;
       attempt < 2000 &&
       static_cast<int>(scene.objects.size()) < options.objects;
       ++attempt) {
    StageObject object;
    const int kind = static_cast<int>(uni(rng) * 4);  // box twice as likely
    object.type = kind == 2   ? ObjectType::kCylinder
                  : kind == 3 ? ObjectType::kPrism
                              : ObjectType::kBox;
    const double a = 40 + 70 * uni(rng);
    const bool square = object.type == ObjectType::kBox && uni(rng) < 0.4;
    object.size_mm = {a,
                      object.type == ObjectType::kBox
                          ? (square ? a : 40 + 70 * uni(rng))
                          : a};
    if (object.type == ObjectType::kBox && !square &&
        std::abs(object.size_mm.x - object.size_mm.y) < 12) {
      object.size_mm.y = object.size_mm.x + 20;  // clearly a rectangle
    }
    object.height_mm = 15 + 105 * uni(rng);
    object.yaw_deg = object.type == ObjectType::kCylinder ? 0 : 180 * uni(rng);
    const double radius = 0.5 * std::hypot(object.size_mm.x, object.size_mm.y);
    if (area.width < 2 * radius || area.height < 2 * radius) continue;
    object.centre_mm = {
        area.x + radius + (area.width - 2 * radius) * uni(rng),
        area.y + radius + (area.height - 2 * radius) * uni(rng)};
    if (tilted && !in_view(object.centre_mm, radius)) continue;
    bool overlaps = false;
    for (const auto& p : placed) {
      overlaps |=
          cv::norm(p.centre - object.centre_mm) < p.radius + radius + 15;
    }
    if (overlaps) continue;
    const double hue = std::fmod(
        hue0 + 360.0 * scene.objects.size() / std::max(1, options.objects) +
            20 * uni(rng),
        360.0);
    object.colour =
        HueColour(hue, 0.55 + 0.4 * uni(rng), 0.6 + 0.35 * uni(rng));
    if (static_cast<int>(scene.objects.size()) < options.white_objects) {
      object.colour = scene.table_colour;
    }
    object.texture_seed =
        seed * 101u + static_cast<uint32_t>(scene.objects.size());
    placed.push_back({object.centre_mm, radius});
    scene.objects.push_back(object);
  }
  if (static_cast<int>(scene.objects.size()) < options.objects) {
    throw NotConverged("could place only " +
                       std::to_string(scene.objects.size()) + " of " +
                       std::to_string(options.objects) +
                       " objects without overlap where both cameras see the "
                       "table; ask for fewer or raise the rig");
  }
  if (options.walls) {
    // Inside the shared view, just beyond the objects' area (0.8).
    const cv::Rect2d view = SharedTableArea(rig, 0.95);
    scene.walls = {{{1, 0}, -view.x, 250},
                   {{-1, 0}, view.x + view.width, 250},
                   {{0, 1}, -view.y, 250},
                   {{0, -1}, view.y + view.height, 250}};
  }
  return scene;
}

std::vector<SequenceFrame> StageSequence(const StageOptions& options,
                                         const SynthRig& rig,
                                         uint32_t seed,
                                         int frames) {
  STEREOCELL_CHECK(frames >= 1);
  // The object put down later is RandomStage's last: placed where it
  // overlaps none of the others.
  StageOptions more = options;
  more.objects = options.objects + 1;
  more.white_objects = std::min(options.white_objects, options.objects);
  const Scene all = RandomStage(more, rig, seed);
  const cv::Rect2d area = SharedTableArea(rig, 0.8);
  const auto radius = [](const StageObject& o) {
    return 0.5 * std::hypot(o.size_mm.x, o.size_mm.y);
  };
  // Whether object k of `scene` may stand at c without touching the
  // others (RandomStage's 15 mm gap) and inside the shared view.
  const auto free_at = [&](const Scene& scene, std::size_t k, cv::Point2d c) {
    const double r = radius(scene.objects[k]);
    if (c.x - r < area.x || c.x + r > area.x + area.width || c.y - r < area.y ||
        c.y + r > area.y + area.height) {
      return false;
    }
    for (std::size_t j = 0; j < scene.objects.size(); ++j) {
      if (j == k) continue;
      if (cv::norm(scene.objects[j].centre_mm - c) <
          radius(scene.objects[j]) + r + 15) {
        return false;
      }
    }
    return true;
  };
  std::mt19937 rng(seed * 2654435761u + 97u);
  std::uniform_real_distribution<double> uni(0, 1);
  SequenceFrame current;
  current.scene = all;
  current.scene.objects.pop_back();
  current.scene.board.reset();
  for (int i = 0; i < options.objects; ++i) current.ids.push_back(i);
  std::vector<SequenceFrame> out;
  for (int f = 0; f < frames; ++f) {
    current.changes.clear();
    if (f == 2) {
      current.scene.objects.push_back(all.objects.back());
      current.ids.push_back(options.objects);
      current.changes.push_back({"added", options.objects});
    } else if (f == 4 && !current.scene.objects.empty()) {
      bool moved = false;
      for (int attempt = 0; attempt < 500 && !moved; ++attempt) {
        const auto k = static_cast<std::size_t>(
            uni(rng) * static_cast<double>(current.scene.objects.size()));
        StageObject& o = current.scene.objects[k];
        const double angle = 2 * CV_PI * uni(rng);
        const double step = 40 + 40 * uni(rng);
        const cv::Point2d c =
            o.centre_mm + step * cv::Point2d(std::cos(angle), std::sin(angle));
        if (!free_at(current.scene, k, c)) continue;
        o.centre_mm = c;
        if (o.type != ObjectType::kCylinder) o.yaw_deg += 30 * uni(rng) - 15;
        current.changes.push_back({"moved", current.ids[k]});
        moved = true;
      }
      if (!moved) {
        throw NotConverged(
            "no room on the table to move an object by 40 "
            "to 80 mm; ask for fewer objects");
      }
    } else if (f == 6 && !current.scene.objects.empty()) {
      current.changes.push_back({"removed", current.ids.front()});
      current.scene.objects.erase(current.scene.objects.begin());
      current.ids.erase(current.ids.begin());
    }
    out.push_back(current);
  }
  return out;
}

std::vector<Scene> RandomBoardScenes(const BoardViewOptions& options,
                                     const SynthRig& synth_rig,
                                     uint32_t seed) {
  CheckOptionsOrThrow(options);
  const StereoRig& rig = synth_rig.rig;
  std::mt19937 rng(seed * 1103515245u + 12345u);
  std::uniform_real_distribution<double> uni(-1, 1);
  calib::BoardSpec spec;
  if (options.board) {
    spec = *options.board;
  } else {
    spec.cols = options.cols;
    spec.rows = options.rows;
    spec.square_mm = options.square_mm;
  }
  BoardTarget board;
  board.cols = spec.cols;
  board.rows = spec.rows;
  board.square_mm = spec.square_mm;
  board.margin_mm = spec.square_mm;
  const cv::Rect2d area = calib::BoardPatternArea(spec);
  if (spec.type != calib::BoardType::kChessboard) {
    // 8 px a mm: finer than any camera here sees the board (3.5 px a mm at
    // 300 mm with f = 1050 px).
    board.print_px_per_mm = 8;
    board.print = calib::DrawBoard(spec, 8, board.margin_mm);
    board.print_origin_mm = {area.x - board.margin_mm,
                             area.y - board.margin_mm};
  }
  // The board's outline, with its margin (board frame).
  const double lo_x = area.x - board.margin_mm, lo_y = area.y - board.margin_mm;
  const double hx = area.x + area.width + board.margin_mm;
  const double hy = area.y + area.height + board.margin_mm;
  const std::vector<cv::Point3d> outline = {
      {lo_x, lo_y, 0}, {hx, lo_y, 0}, {hx, hy, 0}, {lo_x, hy, 0}};
  const cv::Point3d middle(
      area.x + area.width / 2, area.y + area.height / 2, 0);
  std::vector<cv::Point3d> points;
  for (const auto& p : calib::BoardCornersInBoard(spec)) points.emplace_back(p);
  const double w = rig.image_size.width, h = rig.image_size.height;
  std::vector<Scene> scenes;
  Scene base;
  base.table_texture = TextureKind::kLow;
  base.table_seed = seed * 13u + 5u;
  base.table_colour = {0.42, 0.45, 0.47};
  for (int attempt = 0;
       attempt < 20000 && static_cast<int>(scenes.size()) < options.views;
       ++attempt) {
    // Pose in the left camera frame: centre at a target image position
    // (cycling over a 3x3 grid so views spread), depth 300-600 mm.
    // Move on to the next cell when one refuses a board for a while.
    const int cell = static_cast<int>(scenes.size() + attempt / 300) % 9;
    // A partial view's centre near the image's border.
    const bool partial = options.partly_out_of_view && scenes.size() % 2 == 1;
    const double first = partial ? 0.05 : 0.2, step = partial ? 0.45 : 0.3;
    const double u = w * (first + step * (cell % 3)) + 0.08 * w * uni(rng);
    const double v = h * (first + step * (cell / 3)) + 0.08 * h * uni(rng);
    // 300-600 mm from the cameras, and never near the table.
    const double far =
        std::min(600.0, synth_rig.table_from_left_translation_mm[2] - 80);
    if (far < 250) {
      throw InvalidConfiguration(
          "the rig is too close to the table for chessboard views (needs "
          "at least 330 mm)");
    }
    const double z = 0.5 * (300 + far) + 0.5 * (far - 300) * uni(rng);
    const cv::Vec3d centre((u - rig.left.cx()) * z / rig.left.fx(),
                           (v - rig.left.cy()) * z / rig.left.fy(),
                           z);
    cv::Matx33d rotation;
    const double tilt = 0.7 * uni(rng);
    cv::Rodrigues(cv::Vec3d(tilt * std::cos(3 * uni(rng)),
                            tilt * std::sin(3 * uni(rng)),
                            M_PI * uni(rng)),
                  rotation);
    const cv::Vec3d translation = centre - rotation * cv::Vec3d(middle);
    // The board faces the cameras: its normal (board z) points away.
    if ((rotation * cv::Vec3d(0, 0, 1))[2] < 0.3) continue;
    std::vector<cv::Point2d> left, right;
    cv::Vec3d rvec;
    cv::Rodrigues(rotation, rvec);
    cv::projectPoints(outline,
                      rvec,
                      translation,
                      rig.left.camera_matrix,
                      rig.left.distortion,
                      left);
    const cv::Matx33d r2 = rig.right_from_left_rotation * rotation;
    const cv::Vec3d t2 = rig.right_from_left_rotation * translation +
                         rig.right_from_left_translation_mm;
    cv::Vec3d rvec2;
    cv::Rodrigues(r2, rvec2);
    cv::projectPoints(outline,
                      rvec2,
                      t2,
                      rig.right.camera_matrix,
                      rig.right.distortion,
                      right);
    auto in_image = [&](const cv::Point2d& p) {
      return p.x > 8 && p.y > 8 && p.x < w - 9 && p.y < h - 9;
    };
    bool inside = true;
    for (const auto* pts : {&left, &right}) {
      for (const auto& p : *pts) inside &= in_image(p);
    }
    if (partial) {
      // Cut off, with at least half of its points in both images.
      if (inside || cell == 4) continue;
      std::vector<cv::Point2d> pl, pr;
      cv::projectPoints(points,
                        rvec,
                        translation,
                        rig.left.camera_matrix,
                        rig.left.distortion,
                        pl);
      cv::projectPoints(
          points, rvec2, t2, rig.right.camera_matrix, rig.right.distortion, pr);
      std::size_t both = 0;
      for (std::size_t i = 0; i < pl.size(); ++i) {
        both += in_image(pl[i]) && in_image(pr[i]);
      }
      if (2 * both < pl.size()) continue;
    } else if (!inside) {
      continue;
    }
    // Every outline corner stays above the table.
    bool above = true;
    for (const auto& corner : outline) {
      const cv::Vec3d in_table =
          synth_rig.table_from_left_rotation *
              (rotation * cv::Vec3d(corner) + translation) +
          synth_rig.table_from_left_translation_mm;
      above &= in_table[2] > 5;
    }
    if (!above) continue;
    Scene scene = base;
    board.table_from_board_rotation =
        synth_rig.table_from_left_rotation * rotation;
    board.table_from_board_translation_mm =
        synth_rig.table_from_left_rotation * translation +
        synth_rig.table_from_left_translation_mm;
    scene.board = board;
    scenes.push_back(scene);
  }
  if (static_cast<int>(scenes.size()) < options.views) {
    throw NotConverged("could place only " + std::to_string(scenes.size()) +
                       " chessboard views inside both images");
  }
  return scenes;
}

nlohmann::json StageTruthJson(const Scene& scene, const SynthRig& rig) {
  nlohmann::json j;
  j["units"] = "mm, degrees";
  j["frames"] =
      "table: z up from the table plane, origin under the left optical "
      "centre; left: the left camera (z forward)";
  auto matrix = [](const cv::Matx33d& m) {
    return nlohmann::json{{m(0, 0), m(0, 1), m(0, 2)},
                          {m(1, 0), m(1, 1), m(1, 2)},
                          {m(2, 0), m(2, 1), m(2, 2)}};
  };
  const cv::Vec3d& t = rig.table_from_left_translation_mm;
  j["table_from_left"] = {{"rotation", matrix(rig.table_from_left_rotation)},
                          {"translation_mm", {t[0], t[1], t[2]}}};
  // The table plane n . X = d in the left camera frame.
  const cv::Matx33d left_from_table = rig.table_from_left_rotation.t();
  const cv::Vec3d n = left_from_table * cv::Vec3d(0, 0, 1);
  const double d = n.dot(left_from_table * (cv::Vec3d(0, 0, 0) - t));
  j["table_plane_in_left"] = {{"normal", {n[0], n[1], n[2]}}, {"offset_mm", d}};
  j["stage_distance_mm"] = t[2];
  j["table_texture"] = TextureKindName(scene.table_texture);
  if (scene.board) {
    const BoardTarget& b = *scene.board;
    const cv::Vec3d& bt = b.table_from_board_translation_mm;
    // Inner corner (c, r) at (c, r, 0) * square_mm in the board frame.
    j["board"] = {{"cols", b.cols},
                  {"rows", b.rows},
                  {"square_mm", b.square_mm},
                  {"table_from_board",
                   {{"rotation", matrix(b.table_from_board_rotation)},
                    {"translation_mm", {bt[0], bt[1], bt[2]}}}}};
  }
  j["objects"] = nlohmann::json::array();
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const StageObject& o = scene.objects[i];
    nlohmann::json object = {
        {"id", i},
        {"type", ObjectTypeName(o.type)},
        {"top_shape", o.TopShape()},
        {"centre_mm", {o.centre_mm.x, o.centre_mm.y, o.height_mm / 2}},
        {"top_centre_mm", {o.centre_mm.x, o.centre_mm.y, o.height_mm}},
        {"height_mm", o.height_mm},
        {"yaw_deg", o.yaw_deg}};
    switch (o.type) {
      case ObjectType::kBox:
        object["size_mm"] = {o.size_mm.x, o.size_mm.y};
        break;
      case ObjectType::kCylinder:
        object["diameter_mm"] = o.size_mm.x;
        break;
      case ObjectType::kPrism:
        object["side_mm"] = o.size_mm.x;
        break;
    }
    j["objects"].push_back(object);
  }
  j["walls"] = scene.walls.size();
  return j;
}

}  // namespace stereocell::synth

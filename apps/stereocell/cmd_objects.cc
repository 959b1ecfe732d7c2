#include "apps/stereocell/cmd_objects.h"

#include "stereocell/cloud/plane_fit.h"
#include "stereocell/cloud/point_cloud.h"
#include "stereocell/core/error.h"
#include "stereocell/core/progress.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/rig_file.h"
#include "stereocell/objects/assignment.h"
#include "stereocell/objects/detection.h"
#include "stereocell/objects/matching.h"
#include "stereocell/objects/stage_objects.h"
#include "stereocell/rectify/rectification.h"

#include "apps/stereocell/cli_common.h"
#include "apps/stereocell/stereo_input.h"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>

namespace stereocell::cli {
namespace {

struct ObjectsArgs {
  std::string left, right, rig;
  bool rectified = false;
  double stage_distance_mm = 0;
  double max_height_mm = 300;
  bool no_dense = false;
  MatcherFlags matcher;
  std::string out = "objects.json";
  std::string debug_dir;
  CommonFlags common;
};

void RunObjects(const ObjectsArgs& args) {
  ApplyCommonFlags(args.common);
  if (args.stage_distance_mm < 0 || !(args.max_height_mm > 0)) {
    throw InvalidConfiguration(
        "--stage-distance-mm must be >= 0 and --max-height-mm > 0");
  }
  std::vector<std::string> inputs = {args.left, args.right, args.rig};
  if (!args.matcher.config.empty()) inputs.push_back(args.matcher.config);
  io::OutputSet outputs(inputs);
  const std::string left_png = WithExtension(args.out, "_left.png");
  const std::string right_png = WithExtension(args.out, "_right.png");
  outputs.Add(args.out);
  outputs.Add(left_png);
  outputs.Add(right_png);
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);

  StereoRig rig = io::ReadAnyRig(args.rig);
  if (!rig.has_rectification) rig = rectify::WithRectification({}, rig);
  const StereoPair pair =
      ReadStereoPair(args.left, args.right, args.rig, args.rectified);
  const double fb = rig.rectification.f_px() * rig.rectification.baseline_mm();
  const double doffs = rig.rectification.doffs_px();
  // The disparities of the stage: from the table (a little beyond) up to
  // max_height_mm above it, or, without a stage distance, 250 mm to 3 m.
  const double z_far =
      args.stage_distance_mm > 0 ? args.stage_distance_mm + 50 : 3000;
  const double z_near =
      args.stage_distance_mm > 0
          ? std::max(50.0, args.stage_distance_mm - args.max_height_mm)
          : 250;
  const double d_min = std::max(0.0, fb / z_far - doffs);
  const double d_max = std::min(fb / z_near - doffs, 0.6 * pair.left.cols);
  MatcherFlags flags = args.matcher;
  if (flags.num_option == nullptr || flags.num_option->count() == 0) {
    flags.min_disparity = static_cast<int>(std::floor(d_min));
    flags.num_disparities = std::max(
        16,
        static_cast<int>(std::ceil((d_max - flags.min_disparity) / 16)) * 16);
  }
  objects::StageModel stage;
  stage.stage_distance_mm = args.stage_distance_mm;
  stage.down_axis = rig.rectification.rect_left_from_left * cv::Vec3d(0, 0, 1);
  cv::Mat disparity, height;
  if (!args.no_dense) {
    const stereo::MatcherSpec spec = ResolveMatcherSpec(flags);
    auto matcher = stereo::MakeMatcher(spec);
    Progress progress("matching (" + spec.name + ")", 1, args.common.quiet);
    cv::Mat confidence;
    disparity = matcher->Compute(pair.left, pair.right, &confidence);
    disparity.setTo(NAN, confidence == 0);
    progress.Done();
    const cloud::OrganizedCloud cloud = cloud::Reproject(
        disparity, rig.rectification.disparity_to_depth, cv::Mat());
    const PointSet points = cloud::Flatten(cloud);
    if (points.size() > 1000) {
      try {
        const cloud::Plane plane = cloud::FitTablePlane(points, {});
        // The table, not an object's top: it holds a tenth of the image
        // and little lies behind it.
        std::size_t behind = 0;
        for (const auto& p : points.points) {
          behind += plane.SignedDistance(p) < -20;
        }
        if (plane.inliers >= pair.left.total() / 10 &&
            behind < plane.inliers / 50) {
          stage.plane = plane;
        }
      } catch (const NotConverged&) {
      }
    }
    // A plain table gives the matcher nothing to measure it by.
    if (!stage.plane && args.stage_distance_mm <= 0) {
      throw InvalidInput(
          "'" + args.left +
          "': the table plane could not be measured (too few matched "
          "points on it); give its distance with --stage-distance-mm");
    }
    if (stage.plane) {
      height.create(disparity.size(), CV_32F);
      for (int y = 0; y < height.rows; ++y) {
        for (int x = 0; x < height.cols; ++x) {
          const cv::Vec3f p = cloud.points.at<cv::Vec3f>(y, x);
          height.at<float>(y, x) =
              std::isfinite(p[2])
                  ? static_cast<float>(stage.plane->SignedDistance(
                        cv::Point3f(p[0], p[1], p[2])))
                  : NAN;
        }
      }
    }
  }
  objects::DetectOptions detect;
  // With heights in both views (the right one warped from the left by the
  // disparity), tops are cut by height alike in both.
  const cv::Mat height_right =
      height.empty() ? cv::Mat() : objects::WarpToRight(height, disparity);
  detect.top_from_heights = false;
  objects::DebugImages debug_left, debug_right;
  const bool debug = !args.debug_dir.empty();
  const auto left = objects::DetectObjects(
      pair.left, detect, height, debug ? &debug_left : nullptr);
  const auto right = objects::DetectObjects(
      pair.right, detect, height_right, debug ? &debug_right : nullptr);
  objects::MatchOptions match;
  match.min_disparity_px = d_min - 2;
  match.max_disparity_px = d_max + 2;
  const objects::MatchResult matches =
      objects::MatchObjects(left, right, match);
  const objects::StageObjects located = objects::LocateObjects(
      left, right, matches, rig, stage, disparity, pair.left, pair.right);
  nlohmann::json j =
      objects::StageObjectsJson(located, left, right, rig, stage);
  j["left_image"] = args.left;
  j["right_image"] = args.right;
  j["disparity_range_px"] = {d_min, d_max};
  outputs.Write(args.out, [&](const std::string& temp) {
    std::ofstream f(temp);
    f << j.dump(2) << "\n";
    if (!f) throw IoError("cannot write '" + args.out + "'");
  });
  std::vector<std::string> left_labels(left.size()), right_labels(right.size());
  for (std::size_t i = 0; i < left.size(); ++i) {
    left_labels[i] = objects::ShapeClassName(left[i].shape.shape) + " ?";
  }
  for (std::size_t i = 0; i < right.size(); ++i) {
    right_labels[i] = objects::ShapeClassName(right[i].shape.shape) + " ?";
  }
  for (std::size_t k = 0; k < located.objects.size(); ++k) {
    const auto& o = located.objects[k];
    char text[96];
    std::snprintf(text,
                  sizeof text,
                  "%zu %s %.0f mm",
                  k,
                  objects::ShapeClassName(o.shape).c_str(),
                  o.height_mm);
    left_labels[o.left] = text;
    right_labels[o.right] = text;
  }
  const cv::Mat left_overlay =
      objects::DrawDetections(pair.left, left, left_labels);
  const cv::Mat right_overlay =
      objects::DrawDetections(pair.right, right, right_labels);
  outputs.Write(left_png,
                [&](const std::string& t) { io::WriteImage(t, left_overlay); });
  outputs.Write(right_png, [&](const std::string& t) {
    io::WriteImage(t, right_overlay);
  });
  if (debug) {
    for (const auto& [side, images] :
         {std::pair{"left", &debug_left}, std::pair{"right", &debug_right}}) {
      for (const auto& [name, image] : *images) {
        const std::string path =
            args.debug_dir + "/" + side + "_" + name + ".png";
        outputs.Add(path);
        outputs.Write(path, [&, &im = image](const std::string& t) {
          io::WriteImage(t, im);
        });
      }
    }
  }
  char line[256];
  std::snprintf(line,
                sizeof line,
                "%zu objects (%zu left and %zu right tops unmatched); stage "
                "%.1f mm from the camera (%s)",
                located.objects.size(),
                located.unmatched_left.size(),
                located.unmatched_right.size(),
                located.reference.offset_mm,
                stage.plane ? "fitted table plane" : "given");
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs,
              args.common.json_path,
              {{"objects", located.objects.size()},
               {"unmatched_left", located.unmatched_left.size()},
               {"unmatched_right", located.unmatched_right.size()},
               {"objects_json", args.out},
               {"overlays", {left_png, right_png}}});
  }
  CommitAndReport(&outputs);
  Say(args.common, line);
}

struct EvalArgs {
  std::string truth, objects;
  double gate_mm = 25;
  CommonFlags common;
};

cv::Matx33d MatrixFrom(const nlohmann::json& j) {
  cv::Matx33d m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = j.at(r).at(c).get<double>();
  }
  return m;
}

nlohmann::json ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError("'" + path + "': cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInput("'" + path + "': not JSON (" + e.what() + ")");
  }
}

void RunEval(const EvalArgs& args) {
  ApplyCommonFlags(args.common);
  io::OutputSet outputs({args.truth, args.objects});
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);
  const nlohmann::json truth = ReadJsonFile(args.truth);
  const nlohmann::json found = ReadJsonFile(args.objects);
  struct Item {
    std::string cls;
    cv::Point2d xy;
    double height = 0;
  };
  std::vector<Item> t, f;
  try {
    for (const auto& o : truth.at("objects")) {
      const auto& c = o.at("top_centre_mm");
      t.push_back({o.at("top_shape").get<std::string>(),
                   {c[0].get<double>(), c[1].get<double>()},
                   o.at("height_mm").get<double>()});
    }
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInput("'" + args.truth + "': not a truth file (" + e.what() +
                       ")");
  }
  try {
    // Our top centres into the truth's table frame when both frames are
    // known (rectified left -> left -> truth table), else our table frame.
    const bool frames = truth.contains("table_from_left") &&
                        found.contains("frames") &&
                        found.at("frames").contains("rect_left_from_left");
    cv::Matx33d r1, r_tl;
    cv::Vec3d t_tl;
    if (frames) {
      r1 = MatrixFrom(found.at("frames").at("rect_left_from_left"));
      r_tl = MatrixFrom(truth.at("table_from_left").at("rotation"));
      const auto& tt = truth.at("table_from_left").at("translation_mm");
      t_tl = {tt[0].get<double>(), tt[1].get<double>(), tt[2].get<double>()};
    }
    for (const auto& o : found.at("objects")) {
      cv::Point2d xy;
      if (frames) {
        const auto& c = o.at("top_centre_camera_mm");
        const cv::Vec3d rect(
            c[0].get<double>(), c[1].get<double>(), c[2].get<double>());
        const cv::Vec3d table = r_tl * (r1.t() * rect) + t_tl;
        xy = {table[0], table[1]};
      } else {
        const auto& c = o.at("centre_mm");
        xy = {c[0].get<double>(), c[1].get<double>()};
      }
      f.push_back({o.at("class").get<std::string>(),
                   xy,
                   o.at("height_mm").get<double>()});
    }
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInput("'" + args.objects + "': not an objects file (" +
                       e.what() + ")");
  }
  // One-to-one by top-centre distance within the gate.
  constexpr double kForbidden = 1e9;
  std::vector<std::vector<double>> cost(t.size(),
                                        std::vector<double>(f.size()));
  for (std::size_t i = 0; i < t.size(); ++i) {
    for (std::size_t k = 0; k < f.size(); ++k) {
      const double d = cv::norm(t[i].xy - f[k].xy);
      cost[i][k] = d <= args.gate_mm ? d : kForbidden;
    }
  }
  const std::vector<int> pair = objects::SolveAssignment(cost, kForbidden);
  int matched = 0, same_class = 0;
  double height_sum = 0, height_max = 0, centre_sum = 0;
  nlohmann::json per = nlohmann::json::array();
  for (std::size_t i = 0; i < t.size(); ++i) {
    nlohmann::json row = {{"truth_class", t[i].cls},
                          {"truth_height_mm", t[i].height}};
    if (pair[i] >= 0) {
      const Item& o = f[pair[i]];
      ++matched;
      same_class += o.cls == t[i].cls;
      const double dh = std::abs(o.height - t[i].height);
      height_sum += dh;
      height_max = std::max(height_max, dh);
      centre_sum += cv::norm(o.xy - t[i].xy);
      row["class"] = o.cls;
      row["height_error_mm"] = o.height - t[i].height;
      row["centre_error_mm"] = cv::norm(o.xy - t[i].xy);
    }
    per.push_back(row);
  }
  const double recall = t.empty() ? 1.0 : matched / double(t.size());
  const double precision = f.empty() ? 1.0 : matched / double(f.size());
  const double n = std::max(1, matched);
  nlohmann::json e = {{"truth_objects", t.size()},
                      {"found_objects", f.size()},
                      {"matched", matched},
                      {"recall", recall},
                      {"precision", precision},
                      {"class_accuracy", same_class / n},
                      {"mean_height_error_mm", height_sum / n},
                      {"max_height_error_mm", height_max},
                      {"mean_centre_error_mm", centre_sum / n},
                      {"per_object", per}};
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs, args.common.json_path, e);
  }
  CommitAndReport(&outputs);
  char line[256];
  std::snprintf(line,
                sizeof line,
                "recall %.3f, precision %.3f, class accuracy %.3f, height "
                "error mean %.2f / max %.2f mm, centre error mean %.2f mm",
                recall,
                precision,
                same_class / n,
                height_sum / n,
                height_max,
                centre_sum / n);
  Say(args.common, line);
}

}  // namespace

void SetupObjects(CLI::App* app) {
  auto args = std::make_shared<ObjectsArgs>();
  CLI::App* cmd = app->add_subcommand(
      "objects",
      "Objects on the stage seen from above: tops classified, matched left "
      "to right, heights and positions -> objects.json + overlays");
  cmd->add_option("left", args->left, "Left image")->required();
  cmd->add_option("right", args->right, "Right image")->required();
  cmd->add_option("--rig",
                  args->rig,
                  "Rig: rig.yaml from 'stereocell calibrate' or a Middlebury "
                  "calib.txt")
      ->required();
  cmd->add_flag(
      "--rectified", args->rectified, "The images are already rectified");
  cmd->add_option("--stage-distance-mm",
                  args->stage_distance_mm,
                  "Distance from the cameras to the table (default: from the "
                  "table plane fitted to the dense cloud)");
  cmd->add_option("--max-height-mm",
                  args->max_height_mm,
                  "Tallest object expected (sets the disparity range with "
                  "the stage distance)")
      ->capture_default_str();
  cmd->add_flag("--no-dense",
                args->no_dense,
                "Shape cue only: no dense matching, no table plane "
                "(needs --stage-distance-mm)");
  AddMatcherFlags(cmd, &args->matcher);
  cmd->add_option("-o,--out",
                  args->out,
                  "objects.json; overlays go next to it as _left.png and "
                  "_right.png")
      ->capture_default_str();
  cmd->add_option("--debug-images",
                  args->debug_dir,
                  "Folder for each step's picture (meanshift, edges, "
                  "foreground, tops, Hough candidates) of both images");
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunObjects(*args); });
}

void SetupEval(CLI::App* app) {
  CLI::App* eval =
      app->add_subcommand("eval", "Score results against ground truth");
  eval->require_subcommand(1);
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = eval->add_subcommand(
      "objects",
      "objects.json against a truth.json from 'stereocell synth stage': "
      "recall, precision, class accuracy, height and centre errors");
  cmd->add_option("objects", args->objects, "objects.json")->required();
  cmd->add_option("--truth", args->truth, "truth.json")->required();
  cmd->add_option(
         "--gate-mm", args->gate_mm, "Largest top-centre distance of a match")
      ->capture_default_str();
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunEval(*args); });
}

}  // namespace stereocell::cli

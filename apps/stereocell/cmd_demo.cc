#include "apps/stereocell/cmd_demo.h"

#include "stereocell/calib/calib_report.h"
#include "stereocell/calib/stereo_calibration.h"
#include "stereocell/cloud/point_cloud.h"
#include "stereocell/core/error.h"
#include "stereocell/core/progress.h"
#include "stereocell/eval/disparity_metrics.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/mesh_file.h"
#include "stereocell/io/pfm.h"
#include "stereocell/io/point_cloud_file.h"
#include "stereocell/io/rig_yaml.h"
#include "stereocell/objects/score.h"
#include "stereocell/objects/stage_pipeline.h"
#include "stereocell/pipeline/chain.h"
#include "stereocell/rectify/rectification.h"
#include "stereocell/scene/stage_model.h"
#include "stereocell/stereo/matcher.h"
#include "stereocell/synth/render.h"
#include "stereocell/synth/stage.h"

#include <opencv2/imgproc.hpp>

#include "apps/stereocell/cli_common.h"
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

namespace stereocell::cli {
namespace {

struct DemoArgs {
  std::string out_dir = "out/demo";
  unsigned seed = 1;
  int views = 10;
  int objects = 5;
  CommonFlags common;
};

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since)
      .count();
}

void RunDemo(const DemoArgs& args) {
  ApplyCommonFlags(args.common);
  const auto start = std::chrono::steady_clock::now();
  const std::string& dir = args.out_dir;
  io::OutputSet outputs({});
  auto add = [&](const std::string& name) {
    outputs.Add(dir + "/" + name);
    return dir + "/" + name;
  };
  auto image = [&](const std::string& name, const cv::Mat& m) {
    outputs.Write(dir + "/" + name,
                  [&](const std::string& t) { io::WriteImage(t, m); });
  };
  auto pfm = [&](const std::string& name, const cv::Mat& m) {
    outputs.Write(dir + "/" + name,
                  [&](const std::string& t) { io::WritePfm(t, m); });
  };
  auto board_name = [](const char* side, int i) {
    char buffer[40];
    std::snprintf(buffer, sizeof(buffer), "boards/%s_%02d.png", side, i + 1);
    return std::string(buffer);
  };
  for (int i = 0; i < args.views; ++i) {
    add(board_name("left", i));
    add(board_name("right", i));
  }
  for (const char* name : {"rig_true.yaml",
                           "rig.yaml",
                           "calib.json",
                           "stage/left.png",
                           "stage/right.png",
                           "stage/truth.json",
                           "disparity_truth.pfm",
                           "disparity_truth.png",
                           "run.json",
                           "summary.json"}) {
    add(name);
  }
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);

  // 1. A true rig and chessboard views through it.
  synth::SynthRigOptions rig_options;
  const synth::SynthRig truth = synth::RandomRig(rig_options, args.seed);
  synth::BoardViewOptions board_options;
  board_options.views = args.views;
  const auto boards = synth::RandomBoardScenes(board_options, truth, args.seed);
  synth::RenderOptions render;
  render.samples_per_axis = 2;

  std::vector<calib::StereoImagePair> pairs;
  {
    Progress progress(
        "rendering chessboard views", boards.size(), args.common.quiet);
    for (int i = 0; i < args.views; ++i) {
      const synth::StereoViews views =
          synth::RenderStereo(boards[i], truth, render, 2 * i);
      const cv::Mat& l = views.left.image;
      const cv::Mat& r = views.right.image;
      image(board_name("left", i), l);
      image(board_name("right", i), r);
      calib::StereoImagePair pair;
      pair.left_name = dir + "/" + board_name("left", i);
      pair.right_name = dir + "/" + board_name("right", i);
      cv::cvtColor(l, pair.left, cv::COLOR_BGR2GRAY);
      cv::cvtColor(r, pair.right, cv::COLOR_BGR2GRAY);
      pairs.push_back(pair);
      progress.Step();
    }
  }
  const double t_boards = Seconds(start);

  // 2. Calibrate from the boards (not from the true rig).
  calib::CalibOptions calib_options;
  calib_options.board = calib::ParseBoardSize("9x6", board_options.square_mm);
  calib_options.quiet = args.common.quiet;
  calib_options.estimate_uncertainty = false;
  calib::CalibSummary calib_summary;
  StereoRig estimated =
      calib::CalibrateStereo(calib_options, pairs, &calib_summary);
  if (!calib_summary.usable) {
    throw NotConverged("demo calibration failed: " + calib_summary.message);
  }
  estimated = rectify::WithRectification({}, estimated);
  const StereoRig true_rig = rectify::WithRectification({}, truth.rig);
  outputs.Write(dir + "/rig_true.yaml",
                [&](const std::string& t) { io::WriteRigYaml(t, true_rig); });
  outputs.Write(dir + "/rig.yaml",
                [&](const std::string& t) { io::WriteRigYaml(t, estimated); });
  WriteJson(&outputs,
            dir + "/calib.json",
            calib::CalibSummaryToJson(calib_summary, estimated));
  const double t_calib = Seconds(start);

  // 3. A work stage, rectified with the estimated rig.
  synth::StageOptions stage_options;
  stage_options.objects = args.objects;
  const synth::Scene stage =
      synth::RandomStage(stage_options, truth, args.seed);
  Progress stage_progress("rendering the stage", 1, args.common.quiet);
  const synth::StereoViews stage_views =
      synth::RenderStereo(stage, truth, render, 7001);
  const cv::Mat& stage_left = stage_views.left.image;
  const cv::Mat& stage_right = stage_views.right.image;
  stage_progress.Step();
  stage_progress.Done();
  image("stage/left.png", stage_left);
  image("stage/right.png", stage_right);
  WriteJson(
      &outputs, dir + "/stage/truth.json", synth::StageTruthJson(stage, truth));
  const auto maps = rectify::BuildRectifyMaps(estimated);
  const auto rect = rectify::RectifyPair(maps, stage_left, stage_right);

  // 4. The whole chain on the rectified stage: disparity, cloud, clean,
  // objects (the table measured from the cloud), scene, cubes, assembly.
  // The stage distance is given as a user knows it, roughly (the rig's
  // height over the table), which sets the disparity range: from the
  // table to 200 mm above it.
  pipeline::ChainOptions chain;
  chain.rectified = true;
  chain.objects.stage_distance_mm = truth.table_from_left_translation_mm[2];
  chain.objects.max_height_mm = 200;
  chain.quiet = args.common.quiet;
  const pipeline::ChainResult run = pipeline::RunChain(rect.left,
                                                       rect.right,
                                                       estimated,
                                                       chain,
                                                       dir,
                                                       &outputs,
                                                       dir + "/stage/left.png");
  nlohmann::json run_json = run.RunJson();
  WriteJson(&outputs, dir + "/run.json", run_json);
  const cv::Mat& disparity = run.disparity;
  const double t_chain = Seconds(start);

  // 5. Against the truth, in the estimated rectified frame.
  const synth::RectifiedTruth gt =
      synth::RenderRectifiedTruth(stage, estimated, truth);
  const cv::Mat visible = gt.visibility == 255;
  const eval::DisparityScore score =
      eval::ScoreDisparity(disparity, gt.disparity, visible, 2.0);
  // 6. The depth error of the metric cloud (left rectified frame, mm).
  const cloud::OrganizedCloud points = cloud::Reproject(
      disparity, estimated.rectification.disparity_to_depth, rect.left);
  std::vector<double> depth_errors;
  std::size_t cloud_points = 0;
  for (int y = 0; y < disparity.rows; ++y) {
    for (int x = 0; x < disparity.cols; ++x) {
      const float z = points.points.at<cv::Vec3f>(y, x)[2];
      cloud_points += std::isfinite(z) ? 1 : 0;
      const float z_true = gt.depth.at<float>(y, x);
      if (!std::isfinite(z) || !std::isfinite(z_true) ||
          !visible.at<uchar>(y, x)) {
        continue;
      }
      depth_errors.push_back(std::abs(z - z_true));
    }
  }
  double depth_median = NAN;
  if (!depth_errors.empty()) {
    auto mid =
        depth_errors.begin() + static_cast<long>(depth_errors.size() / 2);
    std::nth_element(depth_errors.begin(), mid, depth_errors.end());
    depth_median = *mid;
  }
  const nlohmann::json& disparity_summary = run.stages[1].summary;
  const double max_d = disparity_summary.at("min_disparity").get<int>() +
                       disparity_summary.at("num_disparities").get<int>();
  pfm("disparity_truth.pfm", gt.disparity);
  image("disparity_truth.png", stereo::ColourizeDisparity(gt.disparity, max_d));

  // 7. The objects against the truth.
  if (run.objects.is_null()) {
    throw NotConverged("demo: the objects stage found nothing: " +
                       run.stages[4].note);
  }
  const nlohmann::json& objects_json = run.objects;
  const nlohmann::json object_score =
      objects::ScoreObjects(synth::StageTruthJson(stage, truth),
                            objects_json,
                            25.0,
                            "stage/truth.json",
                            "objects.json");
  const double t_objects = Seconds(start);
  const nlohmann::json cubes_summary = run.stages[6].summary;
  const nlohmann::json plan_summary = run.stages[7].summary;

  const double focal_error_pct =
      100 * (estimated.left.fx() / truth.rig.left.fx() - 1);
  const double baseline_error_pct =
      100 * (estimated.baseline_mm() / truth.rig.baseline_mm() - 1);
  const double pp_error_px =
      std::hypot(estimated.left.cx() - truth.rig.left.cx(),
                 estimated.left.cy() - truth.rig.left.cy());
  const double total_s = Seconds(start);
  nlohmann::json summary = {
      {"seed", args.seed},
      {"calibration",
       {{"rms_px", calib_summary.rms_px},
        {"epipolar_px", calib_summary.epipolar_px},
        {"pairs_used", calib_summary.pairs_used},
        {"focal_error_pct", focal_error_pct},
        {"baseline_error_pct", baseline_error_pct},
        {"principal_point_error_px", pp_error_px},
        {"true_baseline_mm", truth.rig.baseline_mm()},
        {"baseline_mm", estimated.baseline_mm()}}},
      {"disparity",
       {{"matcher", disparity_summary.at("matcher")},
        {"min_disparity", disparity_summary.at("min_disparity")},
        {"num_disparities", disparity_summary.at("num_disparities")},
        {"bad2_pct", score.bad_pct},
        {"bad2_valid_pct", score.bad_valid_pct},
        {"coverage_pct", score.coverage_pct},
        {"mean_abs_error_px", score.mean_abs_error_px},
        {"evaluated_px", score.evaluated}}},
      {"depth", {{"median_abs_error_mm", depth_median}}},
      {"cloud", {{"points", cloud_points}, {"frame", points.frame}}},
      {"cubes", cubes_summary},
      {"assembly", plan_summary},
      {"objects",
       {{"recall", object_score.at("recall")},
        {"precision", object_score.at("precision")},
        {"class_accuracy", object_score.at("class_accuracy")},
        {"mean_height_error_mm", object_score.at("mean_height_error_mm")},
        {"max_height_error_mm", object_score.at("max_height_error_mm")},
        {"mean_centre_error_mm", object_score.at("mean_centre_error_mm")},
        {"found", object_score.at("found_objects")},
        {"truth", object_score.at("truth_objects")},
        {"stage_distance_mm",
         run.stages[4].summary.value("stage_distance_mm", 0.0)}}},
      {"timing_s",
       {{"boards", t_boards},
        {"calibration", t_calib - t_boards},
        {"chain", t_chain - t_calib},
        {"scoring", t_objects - t_chain},
        {"total", total_s}}},
      {"artifacts",
       {{"rig", dir + "/rig.yaml"},
        {"rig_true", dir + "/rig_true.yaml"},
        {"calibration_report", dir + "/calib.json"},
        {"stage_left", dir + "/stage/left.png"},
        {"stage_right", dir + "/stage/right.png"},
        {"stage_truth", dir + "/stage/truth.json"},
        {"rectified_left", dir + "/rectified/left_rect.png"},
        {"disparity", dir + "/disparity.pfm"},
        {"disparity_png", dir + "/disparity.png"},
        {"disparity_truth", dir + "/disparity_truth.pfm"},
        {"cloud", dir + "/cloud.ply"},
        {"objects", dir + "/objects.json"},
        {"objects_left", dir + "/objects_left.png"},
        {"objects_right", dir + "/objects_right.png"},
        {"stage_model", dir + "/stage.ply"},
        {"pick_list", dir + "/pick.json"},
        {"cubes", dir + "/cubes.json"},
        {"cube_mesh", dir + "/cubes.ply"},
        {"plan", dir + "/plan.json"},
        {"run", dir + "/run.json"}}}};
  WriteJson(&outputs, dir + "/summary.json", summary);
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs, args.common.json_path, summary);
  }
  CommitAndReport(&outputs);

  char cubes_text[200] = "", plan_text[200] = "";
  std::string cubes_line = "none (" + run.stages[6].note + ")";
  std::string plan_line = "none (" + run.stages[7].note + ")";
  if (run.cubes) {
    std::snprintf(cubes_text,
                  sizeof cubes_text,
                  "%zu of %.0f mm, %.1f %% of the points inside, Chamfer "
                  "%.1f mm",
                  run.cubes->cubes.size(),
                  run.cubes->cube_mm,
                  100 * cubes_summary.at("fidelity")
                            .at("points_inside_share")
                            .get<double>(),
                  cubes_summary.at("fidelity").at("chamfer_mm").get<double>());
    cubes_line = cubes_text;
  }
  if (run.plan_stats) {
    std::snprintf(plan_text,
                  sizeof plan_text,
                  "%d of %d placed, %lld moves, %d steps, %d moving at most",
                  run.plan_stats->placed,
                  run.plan_stats->total,
                  run.plan_stats->moves,
                  run.plan_stats->makespan_steps,
                  run.plan_stats->max_moving);
    plan_line = plan_text;
  }
  char table[2048];
  std::snprintf(
      table,
      sizeof(table),
      "\nstereocell demo (seed %u), compared with the synthetic truth\n"
      "  stage                result                      truth / reference\n"
      "  calibration          RMS %.3f px, %d pairs        -\n"
      "  focal length         %.2f px (%+.3f %%)       %.2f px\n"
      "  baseline             %.3f mm (%+.3f %%)       %.3f mm\n"
      "  principal point      off by %.2f px              -\n"
      "  disparity (SGM)      bad-2 %.2f %% dense        (%.2f %% of valid, "
      "%.1f %% coverage)\n"
      "  depth (cloud)        median |error| %.2f mm      at ~%.0f mm\n"
      "  cloud                %zu points (rect_left, mm)\n"
      "  objects              %d of %d found, %d classes right, "
      "height error mean %.2f / max %.2f mm\n"
      "  cubes                %s\n"
      "  assembly             %s\n"
      "  time                 %.1f s\n",
      args.seed,
      calib_summary.rms_px,
      calib_summary.pairs_used,
      estimated.left.fx(),
      focal_error_pct,
      truth.rig.left.fx(),
      estimated.baseline_mm(),
      baseline_error_pct,
      truth.rig.baseline_mm(),
      pp_error_px,
      score.bad_pct,
      score.bad_valid_pct,
      score.coverage_pct,
      depth_median,
      truth.table_from_left_translation_mm[2],
      cloud_points,
      object_score.at("matched").get<int>(),
      object_score.at("truth_objects").get<int>(),
      static_cast<int>(
          std::lround(object_score.at("class_accuracy").get<double>() *
                      object_score.at("matched").get<int>())),
      object_score.at("mean_height_error_mm").get<double>(),
      object_score.at("max_height_error_mm").get<double>(),
      cubes_line.c_str(),
      plan_line.c_str(),
      total_s);
  Say(args.common, table);
}

}  // namespace

void SetupDemo(CLI::App* app) {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* cmd = app->add_subcommand(
      "demo",
      "The main job on a synthetic rig: render boards and a stage, "
      "calibrate, rectify, match, and compare every result with the truth");
  cmd->add_option("-o,--out", args->out_dir, "Output folder")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "Scene seed")->capture_default_str();
  cmd->add_option("--views", args->views, "Chessboard pairs")
      ->capture_default_str()
      ->check(CLI::Range(4, 40));
  cmd->add_option("--objects", args->objects, "Objects on the stage")
      ->capture_default_str()
      ->check(CLI::Range(0, 20));
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunDemo(*args); });
}

}  // namespace stereocell::cli

#include "apps/stereocell/cmd_bench.h"

#include "stereocell/core/error.h"
#include "stereocell/core/progress.h"
#include "stereocell/eval/disparity_metrics.h"
#include "stereocell/eval/middlebury_dataset.h"
#include "stereocell/stereo/opencv_matcher.h"
#include "stereocell/stereo/sgm.h"

#include <opencv2/core.hpp>

#include "apps/stereocell/cli_common.h"
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <sstream>

namespace stereocell::cli {
namespace {

struct BenchArgs {
  std::string data = "../shared/data/middlebury/eval3-trainingQ";
  std::string matchers = "opencv-sgbm3way,opencv-sgbm3way-tuned";
  int threads = 2;
  int repeat = 3;
  CommonFlags common;
};

std::vector<std::string> Split(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream s(list);
  std::string item;
  while (std::getline(s, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

void RunBench(const BenchArgs& args) {
  ApplyCommonFlags(args.common);
  const std::vector<std::string> matchers = Split(args.matchers);
  if (matchers.empty()) throw InvalidConfiguration("--matchers is empty");
  for (const auto& m : matchers) {
    if (m != "sgm") stereo::OpenCvPreset(m, {});  // validates the name
  }
  io::OutputSet outputs({});
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);
  const std::vector<std::string> dirs = eval::FindScenes(args.data);
  if (dirs.empty()) {
    throw InvalidInput::InFile(args.data, "holds no Middlebury scene");
  }
  cv::setNumThreads(args.threads);
  nlohmann::json json = {{"matchers", nlohmann::json::object()},
                         {"threads", args.threads},
                         {"repeat", args.repeat},
                         {"data", args.data}};
  std::string table =
      "matcher                  scene          bad2%   bad1%  valid-bad2% "
      "cover%  avgerr   ms\n";
  Progress progress(
      "benchmarking", dirs.size() * matchers.size(), args.common.quiet);
  std::vector<eval::StereoScene> scenes;
  for (const auto& dir : dirs) scenes.push_back(eval::LoadScene(dir));
  for (const auto& name : matchers) {
    nlohmann::json m = {{"scenes", nlohmann::json::object()}};
    double bad2_sum = 0;
    std::vector<double> times;
    for (const auto& scene : scenes) {
      const stereo::DisparityRange range{0, scene.num_disparities};
      std::unique_ptr<stereo::SgmMatcher> sgm;
      if (name == "sgm") {
        stereo::SgmOptions options;
        options.range = range;
        options.threads = args.threads;
        sgm = std::make_unique<stereo::SgmMatcher>(options);
      }
      auto match = [&]() {
        if (sgm) return sgm->Compute(scene.left, scene.right);
        return stereo::ComputeOpenCvSgbm(
            stereo::OpenCvPreset(name, range), scene.left, scene.right);
      };
      cv::Mat d = match();  // warm-up
      std::vector<double> ms;
      for (int r = 0; r < args.repeat; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        d = match();
        ms.push_back(std::chrono::duration<double, std::milli>(
                         std::chrono::steady_clock::now() - t0)
                         .count());
      }
      std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
      const double median_ms = ms[ms.size() / 2];
      times.push_back(median_ms);
      const auto s2 = eval::ScoreDisparity(d, scene.truth, scene.mask, 2.0);
      const auto s1 = eval::ScoreDisparity(d, scene.truth, scene.mask, 1.0);
      const auto s05 = eval::ScoreDisparity(d, scene.truth, scene.mask, 0.5);
      const auto s4 = eval::ScoreDisparity(d, scene.truth, scene.mask, 4.0);
      bad2_sum += s2.bad_pct;
      m["scenes"][scene.name] = {{"bad2_pct", s2.bad_pct},
                                 {"bad1_pct", s1.bad_pct},
                                 {"bad05_pct", s05.bad_pct},
                                 {"bad4_pct", s4.bad_pct},
                                 {"bad2_valid_pct", s2.bad_valid_pct},
                                 {"avgerr_px", s2.mean_abs_error_px},
                                 {"coverage_pct", s2.coverage_pct},
                                 {"ms", median_ms}};
      char line[256];
      std::snprintf(line,
                    sizeof(line),
                    "%-24s %-12s %7.2f %7.2f %8.2f %8.1f %7.2f %6.1f\n",
                    name.c_str(),
                    scene.name.c_str(),
                    s2.bad_pct,
                    s1.bad_pct,
                    s2.bad_valid_pct,
                    s2.coverage_pct,
                    s2.mean_abs_error_px,
                    median_ms);
      table += line;
      progress.Step();
    }
    std::nth_element(
        times.begin(), times.begin() + times.size() / 2, times.end());
    m["mean_bad2_pct"] = bad2_sum / static_cast<double>(scenes.size());
    m["median_ms"] = times[times.size() / 2];
    char line[160];
    std::snprintf(line,
                  sizeof(line),
                  "%-24s %-12s %7.2f %42.1f\n",
                  name.c_str(),
                  "MEAN",
                  m["mean_bad2_pct"].get<double>(),
                  m["median_ms"].get<double>());
    table += line;
    json["matchers"][name] = m;
  }
  progress.Done();
  std::fputs(table.c_str(), stdout);
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs, args.common.json_path, json);
    CommitAndReport(&outputs);
  }
}

}  // namespace

void SetupBench(CLI::App* app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* cmd = app->add_subcommand(
      "bench",
      "Disparity matchers side by side on Middlebury scenes (bad-N % on "
      "non-occluded pixels, invalid counted as bad; coverage; time)");
  cmd->add_option("--data",
                  args->data,
                  "A scene folder or a tree of them (eval3, 2006, 2003, 2001 "
                  "layouts)")
      ->capture_default_str();
  cmd->add_option("--matchers", args->matchers, "Comma-separated matchers")
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "Threads for every matcher")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  cmd->add_option("--repeat",
                  args->repeat,
                  "Timed runs per scene after one warm-up (median reported)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunBench(*args); });
}

}  // namespace stereocell::cli

#include "apps/stereocell/cmd_bench.h"

#include "stereocell/core/error.h"
#include "stereocell/core/process_memory.h"
#include "stereocell/core/progress.h"
#include "stereocell/eval/disparity_metrics.h"
#include "stereocell/eval/middlebury_dataset.h"
#include "stereocell/stereo/matcher.h"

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
  std::string matchers = "sgm,opencv-sgbm3way,opencv-sgbm3way-tuned";
  std::vector<std::string> matcher_configs;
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

struct BenchMatcher {
  std::string label;
  stereo::MatcherSpec spec;
};

// "name" or "name+wls" from --matchers; files from --matcher-config,
// labelled by their file name without the extension.
std::vector<BenchMatcher> ParseMatchers(const BenchArgs& args) {
  std::vector<BenchMatcher> out;
  for (const std::string& item : Split(args.matchers)) {
    BenchMatcher m;
    m.label = item;
    m.spec.name = item;
    const std::string suffix = "+wls";
    if (item.size() > suffix.size() &&
        item.compare(item.size() - suffix.size(), suffix.size(), suffix) == 0) {
      m.spec.name = item.substr(0, item.size() - suffix.size());
      m.spec.wls = true;
    }
    out.push_back(m);
  }
  for (const std::string& path : args.matcher_configs) {
    BenchMatcher m;
    m.spec = stereo::ReadMatcherConfig(path);
    std::string stem = path.substr(path.find_last_of('/') + 1);
    m.label = stem.substr(0, stem.find_last_of('.'));
    out.push_back(m);
  }
  if (out.empty()) {
    throw InvalidConfiguration(
        "no matcher: give --matchers or "
        "--matcher-config");
  }
  for (auto& m : out) {
    // The same range and threads for all; validates names and settings.
    if (m.spec.name == "sgm" && !m.spec.settings.contains("threads")) {
      m.spec.settings["threads"] = args.threads;
    }
    stereo::MakeMatcher(m.spec);
  }
  return out;
}

void RunBench(const BenchArgs& args) {
  ApplyCommonFlags(args.common);
  std::vector<BenchMatcher> matchers = ParseMatchers(args);
  std::vector<std::string> inputs = args.matcher_configs;
  io::OutputSet outputs(inputs);
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);
  const std::vector<std::string> dirs = eval::FindScenes(args.data);
  if (dirs.empty()) {
    const std::vector<std::string> incomplete =
        eval::FindIncompleteScenes(args.data);
    throw InvalidInput::InFile(
        args.data,
        "holds no Middlebury scene" +
            (incomplete.empty()
                 ? std::string(" (no folder holds the files of any layout "
                               "Middlebury published; see docs/FILES.md)")
                 : ": " + incomplete.front() +
                       (incomplete.size() > 1
                            ? " (and " + std::to_string(incomplete.size() - 1) +
                                  " more such folders)"
                            : std::string())));
  }
  cv::setNumThreads(args.threads);
  nlohmann::json json = {{"matchers", nlohmann::json::object()}};
  std::string table =
      "matcher                  scene         bad0.5%  bad1%   bad2%   bad4%  "
      "valid-bad2% cover%  avgerr  depthmm     ms  peakMB\n";
  Progress progress(
      "benchmarking", dirs.size() * matchers.size(), args.common.quiet);
  std::vector<eval::StereoScene> scenes;
  scenes.reserve(dirs.size());
  for (const auto& dir : dirs) scenes.push_back(eval::LoadScene(dir));
  struct Tally {
    nlohmann::json json = {{"scenes", nlohmann::json::object()}};
    double bad2_sum = 0, peak_max = 0;
    std::vector<double> times;
    std::string rows;
  };
  std::vector<Tally> tallies(matchers.size());
  for (const auto& scene : scenes) {
    // Every matcher of the run on this scene: a warm-up each (which also
    // gives its map and its peak memory), a second untimed call each, then
    // the timed runs interleaved matcher by matcher, so that load from
    // elsewhere on the machine falls on all of them alike. The second call
    // is there because the peak needs freed memory handed back before each
    // first call: without it, the first timed run of a matcher that
    // allocates per call faulted its pages in again (2001 Venus, `sgm`: a
    // median of 12.2 ms over 3 runs, 9.1 over 20).
    std::vector<std::unique_ptr<stereo::Matcher>> instances;
    std::vector<cv::Mat> maps;
    std::vector<double> peaks;
    for (auto& bm : matchers) {
      bm.spec.range = {0, scene.num_disparities};
      ReleaseFreedMemory();  // the peak then counts what this call adds
      ResetPeakResident();
      const double before = ResidentMb();
      instances.push_back(stereo::MakeMatcher(bm.spec));
      maps.push_back(instances.back()->Compute(scene.left, scene.right));
      peaks.push_back(std::max(0.0, PeakResidentMb() - before));
    }
    for (std::size_t i = 0; i < matchers.size(); ++i) {
      maps[i] = instances[i]->Compute(scene.left, scene.right);
    }
    std::vector<std::vector<double>> ms(matchers.size());
    for (int r = 0; r < args.repeat; ++r) {
      for (std::size_t i = 0; i < matchers.size(); ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        maps[i] = instances[i]->Compute(scene.left, scene.right);
        ms[i].push_back(std::chrono::duration<double, std::milli>(
                            std::chrono::steady_clock::now() - t0)
                            .count());
      }
    }
    for (std::size_t i = 0; i < matchers.size(); ++i) {
      Tally& t = tallies[i];
      const cv::Mat& d = maps[i];
      std::vector<double>& times = ms[i];
      std::nth_element(
          times.begin(), times.begin() + times.size() / 2, times.end());
      const double median_ms = times[times.size() / 2];
      t.times.push_back(median_ms);
      t.peak_max = std::max(t.peak_max, peaks[i]);
      const auto s2 = eval::ScoreDisparity(d, scene.truth, scene.mask, 2.0);
      const auto s1 = eval::ScoreDisparity(d, scene.truth, scene.mask, 1.0);
      const auto s05 = eval::ScoreDisparity(d, scene.truth, scene.mask, 0.5);
      const auto s4 = eval::ScoreDisparity(d, scene.truth, scene.mask, 4.0);
      t.bad2_sum += s2.bad_pct;
      const double depth_mm = scene.focal_px > 0
                                  ? eval::MedianDepthErrorMm(d,
                                                             scene.truth,
                                                             scene.mask,
                                                             scene.focal_px,
                                                             scene.baseline_mm,
                                                             scene.doffs_px)
                                  : NAN;
      t.json["scenes"][scene.name] = {{"bad2_pct", s2.bad_pct},
                                      {"bad1_pct", s1.bad_pct},
                                      {"avgerr_px", s2.mean_abs_error_px},
                                      {"coverage_pct", s2.coverage_pct},
                                      {"ms", median_ms}};
      char line[256];
      std::snprintf(line,
                    sizeof(line),
                    "%-24s %-12s %7.2f %7.2f %7.2f %7.2f %8.2f %8.1f %7.2f "
                    "%8.1f %6.1f %7.0f\n",
                    matchers[i].label.c_str(),
                    scene.name.c_str(),
                    s05.bad_pct,
                    s1.bad_pct,
                    s2.bad_pct,
                    s4.bad_pct,
                    s2.bad_valid_pct,
                    s2.coverage_pct,
                    s2.mean_abs_error_px,
                    depth_mm,
                    median_ms,
                    peaks[i]);
      t.rows += line;
      progress.Step();
    }
  }
  for (std::size_t i = 0; i < matchers.size(); ++i) {
    Tally& t = tallies[i];
    std::nth_element(
        t.times.begin(), t.times.begin() + t.times.size() / 2, t.times.end());
    t.json["mean_bad2_pct"] = t.bad2_sum / static_cast<double>(scenes.size());
    t.json["median_ms"] = t.times[t.times.size() / 2];
    char line[200];
    std::snprintf(line,
                  sizeof(line),
                  "%-24s %-12s %23.2f %59.1f %7.0f\n",
                  matchers[i].label.c_str(),
                  "MEAN",
                  t.json["mean_bad2_pct"].get<double>(),
                  t.json["median_ms"].get<double>(),
                  t.peak_max);
    table += t.rows + line;
    json["matchers"][matchers[i].label] = t.json;
  }
  progress.Done();
  std::fputs(table.c_str(), stdout);
  std::printf(
      "(bad-N: %% of non-occluded pixels off by more than N px, no estimate "
      "counted as bad; depthmm: median |Z - Z_true| in mm on the same "
      "pixels where both are valid, for scenes with a calib.txt; MEAN: mean "
      "bad2 and median ms over the scenes; "
      "peakMB: the most resident memory the matcher's first call on a "
      "scene added to the process)\n");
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
  std::string names;
  for (const auto& n : stereo::MatcherNames()) {
    names += (names.empty() ? "" : ", ") + n;
  }
  cmd->add_option("--matchers",
                  args->matchers,
                  "Comma-separated matchers (" + names +
                      "); NAME+wls adds OpenCV's WLS filter")
      ->capture_default_str();
  cmd->add_option("--matcher-config",
                  args->matcher_configs,
                  "More matchers from saved settings (JSON, see 'stereocell "
                  "disparity'), labelled by file name; their disparity "
                  "range is the scene's");
  cmd->add_option("--threads", args->threads, "Threads for every matcher")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  cmd->add_option("--repeat",
                  args->repeat,
                  "Timed runs per scene after two warm-ups (median reported)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunBench(*args); });
}

}  // namespace stereocell::cli

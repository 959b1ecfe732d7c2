// The real plain-table scenes (`real-tables/lattermann-dev`, 18 rectified
// 1280 x 960 pairs, only the rig given): what `stereocell objects` and
// `stereocell run` do on each pair, without writing files. The targets are
// medians over the scenes (objects 1.5 s, run 3 s on 2 cores), given as
// counters; each iteration runs every scene once. The reference in the
// same run is OpenCV's semi-global matcher (3-way, 5 x 5 blocks) over one
// of these pairs and a 128-disparity range: the yardstick for the machine's
// load, and for how many matcher runs the whole job costs. And the live
// cell over the scenes as a sequence, beside OpenCV's depth alone.
#include "stereocell/io/rig_file.h"
#include "stereocell/objects/stage_pipeline.h"
#include "stereocell/objects/table_plane.h"
#include "stereocell/pipeline/chain.h"
#include "stereocell/pipeline/live_cell.h"
#include "stereocell/rectify/rectification.h"

#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "bench/bench_data.h"
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <vector>

namespace stereocell::bench {
namespace {

struct Scene {
  cv::Mat left, right;
};

struct RealTables {
  StereoRig rig;
  std::vector<Scene> scenes;
};

// Every <name>/<name>_left_img.png with its right image; none when the
// data is absent.
const RealTables& Tables() {
  static const RealTables tables = [] {
    RealTables t;
    const std::string root = DataDir().empty()
                                 ? std::string()
                                 : DataDir() + "/real-tables/lattermann-dev";
    if (root.empty() || !std::filesystem::exists(root + "/calib.txt")) {
      return t;
    }
    t.rig = io::ReadAnyRig(root + "/calib.txt");
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(root)) {
      if (e.is_directory()) names.push_back(e.path().filename().string());
    }
    std::sort(names.begin(), names.end());
    for (const std::string& n : names) {
      const std::string base = root + "/" + n + "/" + n;
      Scene s{cv::imread(base + "_left_img.png"),
              cv::imread(base + "_right_img.png")};
      if (!s.left.empty() && !s.right.empty()) t.scenes.push_back(s);
    }
    return t;
  }();
  return tables;
}

// OpenCV's SGBM 3-way, 5 x 5 blocks, over 128 disparities, its usual
// penalties.
cv::Ptr<cv::StereoSGBM> Sgbm3Way() {
  return cv::StereoSGBM::create(0,
                                128,
                                5,
                                8 * 3 * 25,
                                32 * 3 * 25,
                                1,
                                0,
                                10,
                                100,
                                2,
                                cv::StereoSGBM::MODE_SGBM_3WAY);
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

template <typename Work>
void OverScenes(benchmark::State& state, Work work) {
  const RealTables& t = Tables();
  if (t.scenes.empty()) {
    state.SkipWithError("no real-tables/lattermann-dev in the data folder");
    return;
  }
  std::vector<double> ms;
  for (auto _ : state) {
    for (const Scene& s : t.scenes) {
      const auto start = std::chrono::steady_clock::now();
      work(t.rig, s);
      ms.push_back(std::chrono::duration<double, std::milli>(
                       std::chrono::steady_clock::now() - start)
                       .count());
    }
  }
  state.counters["scenes"] = static_cast<double>(t.scenes.size());
  state.counters["median_scene_ms"] = Median(ms);
  state.counters["max_scene_ms"] = *std::max_element(ms.begin(), ms.end());
}

// `stereocell objects L R --rig calib.txt`: the table plane of the pair,
// the matcher over the range above it, the foreground, tops and heights.
void BM_RealTableObjectsOurs(benchmark::State& state) {
  OverScenes(state, [](const StereoRig& rig, const Scene& s) {
    const objects::StagePipelineOptions options;
    benchmark::DoNotOptimize(
        objects::FindStageObjects(s.left, s.right, rig, options, "bench"));
  });
}
BENCHMARK(BM_RealTableObjectsOurs)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// The table plane of each pair alone (objects::FitTablePlaneOfPair, the
// whole-image direct alignment of stereo::FitDisparityPlane), the largest
// part of the objects' time.
void BM_RealTablePlaneOurs(benchmark::State& state) {
  OverScenes(state, [](const StereoRig& rig, const Scene& s) {
    const objects::TablePlaneOptions options;
    benchmark::DoNotOptimize(
        objects::FitTablePlaneOfPair(s.left, s.right, rig, options, "bench"));
  });
}
BENCHMARK(BM_RealTablePlaneOurs)->Unit(benchmark::kMillisecond)->Iterations(1);

// `stereocell run L R --rig calib.txt`: the whole chain down to the cube
// model and its assembly plan.
void BM_RealTableRunOurs(benchmark::State& state) {
  OverScenes(state, [](const StereoRig& rig, const Scene& s) {
    pipeline::ChainOptions options;
    options.rectified = true;
    options.quiet = true;
    benchmark::DoNotOptimize(pipeline::RunChain(
        s.left, s.right, rig, options, "", nullptr, "bench"));
  });
}
BENCHMARK(BM_RealTableRunOurs)->Unit(benchmark::kMillisecond)->Iterations(1);

// `stereocell live` over the 18 scenes played as one sequence (a
// pipeline::LiveCell, as the command runs it, without writing files):
// the time is each frame's median latency (pair in memory to scene
// ready), the target 250 ms on 2 cores (goal 100 ms). Counters: the 95th
// percentile, and how many frames have the one-shot objects command's
// objects (count and classes, heights within 5 mm: the test).
void BM_LiveFrameOurs(benchmark::State& state) {
  const RealTables& t = Tables();
  if (t.scenes.empty()) {
    state.SkipWithError("no real-tables/lattermann-dev in the data folder");
    return;
  }
  // The one-shot objects of each scene, once, outside the timing.
  static const std::vector<objects::StagePipelineResult> one_shot = [&] {
    std::vector<objects::StagePipelineResult> r;
    for (const Scene& s : t.scenes) {
      r.push_back(
          objects::FindStageObjects(s.left, s.right, t.rig, {}, "bench"));
    }
    return r;
  }();
  std::vector<double> ms;
  int same = 0;
  for (auto _ : state) {
    pipeline::LiveCellOptions options;
    options.rectified = true;
    pipeline::LiveCell cell(t.rig, options);
    std::vector<double> frame_ms;
    same = 0;
    for (std::size_t k = 0; k < t.scenes.size(); ++k) {
      const auto start = std::chrono::steady_clock::now();
      const pipeline::LiveFrame f = cell.Process(t.scenes[k].left,
                                                 t.scenes[k].right,
                                                 static_cast<int>(k),
                                                 nullptr,
                                                 "bench");
      frame_ms.push_back(std::chrono::duration<double, std::milli>(
                             std::chrono::steady_clock::now() - start)
                             .count());
      const auto& want = one_shot[k].objects.objects;
      const auto& got = f.line.value("objects", nlohmann::json::array());
      bool ok = got.size() == want.size();
      for (std::size_t i = 0; ok && i < want.size(); ++i) {
        ok = got[i]["class"] == objects::ShapeClassName(want[i].shape) &&
             std::abs(got[i]["height_mm"].get<double>() - want[i].height_mm) <=
                 5.0;
      }
      same += ok;
    }
    std::sort(frame_ms.begin(), frame_ms.end());
    state.SetIterationTime(Median(frame_ms) / 1000);
    ms.insert(ms.end(), frame_ms.begin(), frame_ms.end());
  }
  std::sort(ms.begin(), ms.end());
  state.counters["frames"] = static_cast<double>(t.scenes.size());
  state.counters["p95_frame_ms"] =
      ms[std::min(ms.size() - 1,
                  static_cast<std::size_t>(std::ceil(0.95 * ms.size())) - 1)];
  state.counters["frames_as_one_shot"] = same;
}
BENCHMARK(BM_LiveFrameOurs)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->Iterations(1);

// The reference for one frame: OpenCV's depth alone, as a user would glue
// it (both images remapped, SGBM 3-way over 128 disparities,
// reprojectImageTo3D), 2 threads.
void BM_LiveFrameOpenCvDepth(benchmark::State& state) {
  const RealTables& t = Tables();
  if (t.scenes.empty()) {
    state.SkipWithError("no real-tables/lattermann-dev in the data folder");
    return;
  }
  cv::setNumThreads(2);
  const StereoRig rig = rectify::WithRectification({}, t.rig);
  const rectify::RectifyMaps maps = rectify::BuildRectifyMaps(rig);
  const auto sgbm = Sgbm3Way();
  const cv::Mat q(rig.rectification.disparity_to_depth);
  cv::Mat left, right, disparity, points;
  std::size_t k = 0;
  for (auto _ : state) {
    const Scene& s = t.scenes[k++ % t.scenes.size()];
    const auto rect = rectify::RectifyPair(maps, s.left, s.right);
    sgbm->compute(rect.left, rect.right, disparity);
    cv::reprojectImageTo3D(disparity, points, q, true, CV_32F);
    benchmark::DoNotOptimize(points.data);
  }
}
BENCHMARK(BM_LiveFrameOpenCvDepth)->Unit(benchmark::kMillisecond);

// The yardstick: OpenCV's SGBM on the first pair, per pair.
void BM_RealTableOpenCvSgbm(benchmark::State& state) {
  const RealTables& t = Tables();
  if (t.scenes.empty()) {
    state.SkipWithError("no real-tables/lattermann-dev in the data folder");
    return;
  }
  const auto sgbm = Sgbm3Way();
  cv::Mat disparity;
  for (auto _ : state) {
    sgbm->compute(t.scenes[0].left, t.scenes[0].right, disparity);
    benchmark::DoNotOptimize(disparity.data);
  }
}
BENCHMARK(BM_RealTableOpenCvSgbm)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace stereocell::bench

BENCHMARK_MAIN();

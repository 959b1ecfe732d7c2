// The cloud of one 1280 x 960 frame (a rendered work stage, its true
// disparity) and the clean steps on it, ours against Open3D doing the same
// step on the same cloud in the same run.
#include "stereocell/cloud/plane_fit.h"
#include "stereocell/cloud/point_cloud.h"
#include "stereocell/cloud/voxel_grid.h"
#include "stereocell/rectify/rectification.h"
#include "stereocell/synth/render.h"
#include "stereocell/synth/stage.h"

#include <benchmark/benchmark.h>
#include <open3d/geometry/PointCloud.h>

namespace stereocell::cloud {
namespace {

struct Frame {
  cv::Mat disparity, left;
  cv::Matx44d q;
  PointSet cloud;
  open3d::geometry::PointCloud o3d;
};

const Frame& BenchFrame() {
  static const Frame frame = [] {
    synth::SynthRigOptions rig_options;  // 1280 x 960
    const synth::SynthRig rig = synth::RandomRig(rig_options, 3);
    const synth::Scene scene = synth::RandomStage({}, rig, 3);
    const StereoRig rectified = rectify::WithRectification({}, rig.rig);
    const auto truth = synth::RenderRectifiedTruth(scene, rectified, rig);
    Frame f;
    f.disparity = truth.disparity;
    f.left = cv::Mat(truth.disparity.size(), CV_8UC3, cv::Scalar(90, 120, 150));
    f.q = rectified.rectification.disparity_to_depth;
    f.cloud = Flatten(Reproject(f.disparity, f.q, f.left));
    for (const auto& p : f.cloud.points)
      f.o3d.points_.emplace_back(p.x, p.y, p.z);
    for (const auto& c : f.cloud.colours) {
      f.o3d.colors_.emplace_back(c[0] / 255.0, c[1] / 255.0, c[2] / 255.0);
    }
    return f;
  }();
  return frame;
}

void BM_Reproject(benchmark::State& state) {
  const Frame& f = BenchFrame();
  for (auto _ : state) {
    PointSet c = Flatten(Reproject(f.disparity, f.q, f.left));
    benchmark::DoNotOptimize(c.points.data());
  }
}
BENCHMARK(BM_Reproject)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_VoxelOurs(benchmark::State& state) {
  const Frame& f = BenchFrame();
  for (auto _ : state) {
    PointSet c = VoxelDownsample(f.cloud, 2.0);
    benchmark::DoNotOptimize(c.points.data());
  }
}
BENCHMARK(BM_VoxelOurs)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_VoxelOpen3d(benchmark::State& state) {
  const Frame& f = BenchFrame();
  for (auto _ : state) {
    auto c = f.o3d.VoxelDownSample(2.0);
    benchmark::DoNotOptimize(c->points_.data());
  }
}
BENCHMARK(BM_VoxelOpen3d)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TablePlaneOurs(benchmark::State& state) {
  const Frame& f = BenchFrame();
  for (auto _ : state) {
    Plane p = FitTablePlane(f.cloud, {});
    benchmark::DoNotOptimize(p.offset_mm);
  }
}
BENCHMARK(BM_TablePlaneOurs)->Unit(benchmark::kMillisecond)->UseRealTime();

// Open3D's RANSAC plane (no normal constraint) with the same band and
// sample count.
void BM_TablePlaneOpen3d(benchmark::State& state) {
  const Frame& f = BenchFrame();
  for (auto _ : state) {
    auto [model, inliers] = f.o3d.SegmentPlane(3.0, 3, 400);
    benchmark::DoNotOptimize(model.data());
  }
}
BENCHMARK(BM_TablePlaneOpen3d)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_StatisticalOutliersOpen3d(benchmark::State& state) {
  const Frame& f = BenchFrame();
  const auto down = f.o3d.VoxelDownSample(2.0);
  for (auto _ : state) {
    auto [kept, index] = down->RemoveStatisticalOutliers(20, 2.0);
    benchmark::DoNotOptimize(index.data());
  }
}
BENCHMARK(BM_StatisticalOutliersOpen3d)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace stereocell::cloud

BENCHMARK_MAIN();

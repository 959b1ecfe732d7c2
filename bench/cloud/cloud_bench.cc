// The cloud of one 1280 x 960 frame (a rendered work stage, its true
// disparity) and the clean steps on it, ours against Open3D doing the same
// step on the same cloud in the same run.
#include "stereocell/cloud/clean.h"
#include "stereocell/cloud/outlier_filters.h"
#include "stereocell/cloud/plane_fit.h"
#include "stereocell/cloud/point_cloud.h"
#include "stereocell/cloud/voxel_grid.h"
#include "stereocell/rectify/rectification.h"
#include "stereocell/synth/render.h"
#include "stereocell/synth/stage.h"

#include <benchmark/benchmark.h>
#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/RGBDImage.h>

#include <algorithm>
#include <cstring>
#include <string>

namespace stereocell::cloud {
namespace {

struct Frame {
  cv::Mat disparity, left;
  cv::Matx44d q;
  PointSet cloud, voxel;
  open3d::geometry::PointCloud o3d;
  std::shared_ptr<open3d::geometry::PointCloud> o3d_voxel;
  // What Open3D starts from: the depth image (Z = f B / d, computed
  // outside the timed loop) and the colour image, with the pinhole model
  // of the rectified left camera.
  open3d::geometry::Image depth, colour;
  open3d::camera::PinholeCameraIntrinsic intrinsic;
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
    f.voxel = VoxelDownsample(f.cloud, 2.0);
    f.o3d_voxel = f.o3d.VoxelDownSample(2.0);
    const int w = f.disparity.cols, h = f.disparity.rows;
    f.depth.Prepare(w, h, 1, 4);
    f.colour.Prepare(w, h, 3, 1);
    const double fb = f.q(2, 3) / f.q(3, 2);  // f B
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const float d = f.disparity.at<float>(y, x);
        const float z = d > 0 ? static_cast<float>(fb / d) : 0.0f;
        std::memcpy(f.depth.PointerAt<float>(x, y), &z, 4);
        const cv::Vec3b bgr = f.left.at<cv::Vec3b>(y, x);
        for (int k = 0; k < 3; ++k)
          *f.colour.PointerAt<uint8_t>(x, y, k) = bgr[2 - k];
      }
    }
    f.intrinsic =
        open3d::camera::PinholeCameraIntrinsic(w,
                                               h,
                                               rectified.rectification.f_px(),
                                               rectified.rectification.f_px(),
                                               -f.q(0, 3),
                                               -f.q(1, 3));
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
  for (auto _ : state) {
    auto [kept, index] = f.o3d_voxel->RemoveStatisticalOutliers(20, 2.0);
    benchmark::DoNotOptimize(index.data());
  }
}
BENCHMARK(BM_StatisticalOutliersOpen3d)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_StatisticalOutliersOurs(benchmark::State& state) {
  const Frame& f = BenchFrame();
  for (auto _ : state) {
    auto kept = StatisticalOutlierInliers(f.voxel.points, 20, 2.0);
    benchmark::DoNotOptimize(kept.data());
  }
  state.counters["points"] = static_cast<double>(f.voxel.size());
}
BENCHMARK(BM_StatisticalOutliersOurs)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_RadiusOutliersOurs(benchmark::State& state) {
  const Frame& f = BenchFrame();
  for (auto _ : state) {
    auto kept = RadiusOutlierInliers(f.voxel.points, 6, 5.0);
    benchmark::DoNotOptimize(kept.data());
  }
}
BENCHMARK(BM_RadiusOutliersOurs)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RadiusOutliersOpen3d(benchmark::State& state) {
  const Frame& f = BenchFrame();
  for (auto _ : state) {
    auto [kept, index] = f.o3d_voxel->RemoveRadiusOutliers(6, 5.0);
    benchmark::DoNotOptimize(index.data());
  }
}
BENCHMARK(BM_RadiusOutliersOpen3d)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The whole frame: disparity -> coloured cloud -> 2 mm voxels ->
// statistical outliers (20, 2) -> table plane (3 mm band, 400 samples) ->
// table frame. Ours is `stereocell cloud` + `stereocell clean`'s code;
// Open3D starts from the depth and colour images (its RGBD entry point)
// and does the same steps with its own functions.
void BM_CloudAndCleanOurs(benchmark::State& state) {
  const Frame& f = BenchFrame();
  CleanOptions o;
  o.voxel_mm = 2.0;
  o.outlier_neighbours = 20;
  o.outlier_std_ratio = 2.0;
  CleanResult r;
  for (auto _ : state) {
    r = Clean(Flatten(Reproject(f.disparity, f.q, f.left)), o);
    benchmark::DoNotOptimize(r.cloud.points.data());
  }
  for (const CleanStep& step : r.steps) {  // the last run's step times
    std::string name = step.name;
    std::replace(name.begin(), name.end(), ' ', '_');
    state.counters[name + "_ms"] = step.ms;
  }
}
BENCHMARK(BM_CloudAndCleanOurs)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CloudAndCleanOpen3d(benchmark::State& state) {
  const Frame& f = BenchFrame();
  for (auto _ : state) {
    const auto rgbd = open3d::geometry::RGBDImage::CreateFromColorAndDepth(
        f.colour, f.depth, 1.0, 1e9, false);
    const auto cloud =
        open3d::geometry::PointCloud::CreateFromRGBDImage(*rgbd, f.intrinsic);
    const auto down = cloud->VoxelDownSample(2.0);
    auto [kept, index] = down->RemoveStatisticalOutliers(20, 2.0);
    auto [model, inliers] = kept->SegmentPlane(3.0, 3, 400);
    // The table frame: z along the plane normal, origin under the camera.
    Eigen::Vector3d z = model.head<3>().normalized();
    if (model[3] < 0) z = -z;
    const Eigen::Vector3d x =
        (Eigen::Vector3d::UnitX() - z * z.x()).normalized();
    Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
    t.block<1, 3>(0, 0) = x.transpose();
    t.block<1, 3>(1, 0) = z.cross(x).transpose();
    t.block<1, 3>(2, 0) = z.transpose();
    t(2, 3) = std::abs(model[3]) / model.head<3>().norm();
    kept->Transform(t);
    benchmark::DoNotOptimize(kept->points_.data());
  }
}
BENCHMARK(BM_CloudAndCleanOpen3d)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace stereocell::cloud

BENCHMARK_MAIN();

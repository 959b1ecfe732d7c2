// Rectifying one 640x480 pair: stereocell's exact float maps against
// OpenCV's usual fixed-point (CV_16SC2, 1/32 px) maps.
#include "stereocell/rectify/rectification.h"

#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "bench/bench_data.h"

namespace stereocell {
namespace {

StereoRig BenchRig() {
  StereoRig rig;
  rig.image_size = {640, 480};
  rig.left.camera_matrix = {526.0, 0, 318.0, 0, 526.0, 243.0, 0, 0, 1};
  rig.left.distortion = (cv::Mat_<double>(1, 5) << -0.28, 0.09, 0.001, 0, 0);
  rig.right.camera_matrix = {525.0, 0, 325.0, 0, 525.0, 236.0, 0, 0, 1};
  rig.right.distortion = (cv::Mat_<double>(1, 5) << -0.25, 0.07, 0, 0, 0);
  cv::Rodrigues(cv::Vec3d(0.02, -0.015, 0.01), rig.right_from_left_rotation);
  rig.right_from_left_translation_mm = {-60.0, 0.7, -0.9};
  return rectify::WithRectification({}, rig);
}

cv::Mat NoiseImage() {
  cv::Mat image(480, 640, CV_8UC3);
  cv::randu(image, 0, 255);
  return image;
}

void BM_RectifyFloatMaps(benchmark::State& state) {
  const StereoRig rig = BenchRig();
  const rectify::RectifyMaps maps = rectify::BuildRectifyMaps(rig);
  const cv::Mat image = NoiseImage();
  for (auto _ : state) {
    auto out = rectify::RectifyPair(maps, image, image);
    benchmark::DoNotOptimize(out.left.data);
  }
}
BENCHMARK(BM_RectifyFloatMaps)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_RectifyOpenCvFixedPointMaps(benchmark::State& state) {
  const StereoRig rig = BenchRig();
  const Rectification& r = rig.rectification;
  cv::Mat lx, ly, rx, ry;
  cv::initUndistortRectifyMap(rig.left.camera_matrix,
                              rig.left.distortion,
                              r.rect_left_from_left,
                              r.projection_left,
                              rig.image_size,
                              CV_16SC2,
                              lx,
                              ly);
  cv::initUndistortRectifyMap(rig.right.camera_matrix,
                              rig.right.distortion,
                              r.rect_right_from_right,
                              r.projection_right,
                              rig.image_size,
                              CV_16SC2,
                              rx,
                              ry);
  const cv::Mat image = NoiseImage();
  for (auto _ : state) {
    cv::Mat a, b;
    cv::remap(image, a, lx, ly, cv::INTER_LINEAR);
    cv::remap(image, b, rx, ry, cv::INTER_LINEAR);
    benchmark::DoNotOptimize(a.data);
  }
}
BENCHMARK(BM_RectifyOpenCvFixedPointMaps)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

void BM_BuildMaps(benchmark::State& state) {
  const StereoRig rig = BenchRig();
  for (auto _ : state) {
    auto maps = rectify::BuildRectifyMaps(rig);
    benchmark::DoNotOptimize(maps.left_x.data);
  }
}
BENCHMARK(BM_BuildMaps)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace stereocell

BENCHMARK_MAIN();

// Calibration cost: stereocell's full calibrate (both detectors, the
// measured choice, outlier rounds, leave-one-out uncertainty) against a
// plain OpenCV baseline (classic detector + cornerSubPix, calibrateCamera
// per camera, stereoCalibrate) on the same real pairs.
#include "stereocell/calib/image_pairs.h"
#include "stereocell/calib/stereo_calibration.h"

#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "bench/bench_data.h"

namespace stereocell {
namespace {

const std::vector<calib::StereoImagePair>* Pairs() {
  static const auto* pairs = [] {
    const std::string dir = bench::DataDir() + "/topdown-box-rig";
    return new std::vector<calib::StereoImagePair>(
        calib::LoadImagePairs(dir + "/left*.png", dir + "/right*.png", true));
  }();
  return pairs;
}

bool HaveData(benchmark::State& state) {
  if (bench::DataDir().empty()) {
    state.SkipWithError("real data not found (set STEREOCELL_DATA)");
    return false;
  }
  return true;
}

void BM_CalibrateStereocell(benchmark::State& state) {
  if (!HaveData(state)) return;
  calib::CalibOptions options;
  options.board = calib::ParseBoardSize("8x5", 15);
  options.quiet = true;
  options.estimate_uncertainty = state.range(0) != 0;
  double rms = 0;
  for (auto _ : state) {
    calib::CalibSummary summary;
    calib::CalibrateStereo(options, *Pairs(), &summary);
    rms = summary.rms_px;
  }
  state.counters["rms_px"] = rms;
}
BENCHMARK(BM_CalibrateStereocell)
    ->Arg(1)
    ->Arg(0)
    ->ArgName("uncertainty")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

void BM_CalibrateOpenCvBaseline(benchmark::State& state) {
  if (!HaveData(state)) return;
  const cv::Size pattern(8, 5);
  std::vector<cv::Point3f> board;
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 8; ++c) board.emplace_back(c * 15.f, r * 15.f, 0.f);
  double rms = 0;
  for (auto _ : state) {
    std::vector<std::vector<cv::Point2f>> left, right;
    for (const auto& pair : *Pairs()) {
      std::vector<cv::Point2f> l, r;
      const int flags =
          cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;
      if (!cv::findChessboardCorners(pair.left, pattern, l, flags) ||
          !cv::findChessboardCorners(pair.right, pattern, r, flags)) {
        continue;
      }
      const cv::TermCriteria term(
          cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01);
      cv::cornerSubPix(pair.left, l, {11, 11}, {-1, -1}, term);
      cv::cornerSubPix(pair.right, r, {11, 11}, {-1, -1}, term);
      left.push_back(l);
      right.push_back(r);
    }
    const std::vector<std::vector<cv::Point3f>> object(left.size(), board);
    cv::Mat k1, d1, k2, d2, rot, t, e, f;
    std::vector<cv::Mat> rv, tv;
    const cv::Size size = (*Pairs())[0].left.size();
    cv::calibrateCamera(object, left, size, k1, d1, rv, tv);
    cv::calibrateCamera(object, right, size, k2, d2, rv, tv);
    rms = cv::stereoCalibrate(object,
                              left,
                              right,
                              k1,
                              d1,
                              k2,
                              d2,
                              size,
                              rot,
                              t,
                              e,
                              f,
                              cv::CALIB_USE_INTRINSIC_GUESS);
  }
  state.counters["rms_px"] = rms;
}
BENCHMARK(BM_CalibrateOpenCvBaseline)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

}  // namespace
}  // namespace stereocell

BENCHMARK_MAIN();

// The SGM kernels against their scalar references on one 450 x 375 pair
// with 64 disparities (MiddEval3 quarter size), and the whole matcher
// against OpenCV's StereoSGBM (3-way, default settings) on the same pair.
#include "stereocell/stereo/opencv_matcher.h"
#include "stereocell/stereo/sgm.h"
#include "stereocell/stereo/sgm_kernels.h"

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdint>
#include <vector>

namespace stereocell::stereo {
namespace {

constexpr int kWidth = 450, kHeight = 375, kDisparities = 64;

struct Pair {
  cv::Mat left, right;
};

// A blurred random texture and its copy shifted by a slanted disparity.
const Pair& BenchPair() {
  static const Pair pair = [] {
    cv::Mat base(kHeight, kWidth + 64, CV_8U);
    cv::RNG rng(1);
    rng.fill(base, cv::RNG::UNIFORM, 0, 256);
    cv::GaussianBlur(base, base, cv::Size(5, 5), 1.2);
    Pair p;
    p.left = base(cv::Rect(32, 0, kWidth, kHeight)).clone();
    p.right.create(kHeight, kWidth, CV_8U);
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < kWidth; ++x) {
        p.right.at<uchar>(y, x) =
            base.at<uchar>(y, 32 + x + 8 + x * 24 / kWidth);
      }
    return p;
  }();
  return pair;
}

SgmOptions BenchOptions(bool simd, int threads) {
  SgmOptions o;
  o.range = {0, kDisparities};
  o.use_simd = simd;
  o.threads = threads;
  return o;
}

void BM_CensusReference(benchmark::State& state) {
  for (auto _ : state) {
    cv::Mat c = CensusTransform(BenchPair().left, 9, 7);
    benchmark::DoNotOptimize(c.data);
  }
}
BENCHMARK(BM_CensusReference)->Unit(benchmark::kMillisecond)->UseRealTime();

// Arg: 1 = AVX2 (when the CPU has it), 0 = portable; one thread.
void BM_CensusFast(benchmark::State& state) {
  cv::Mat c;
  for (auto _ : state) {
    sgm_internal::FastCensus(
        BenchPair().left, 9, 7, state.range(0) != 0, 1, &c);
    benchmark::DoNotOptimize(c.data);
  }
}
BENCHMARK(BM_CensusFast)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Cost volume and 8-path aggregation, scalar reference.
void BM_CostAndAggregationReference(benchmark::State& state) {
  const SgmOptions o = BenchOptions(false, 1);
  const cv::Mat cl = CensusTransform(BenchPair().left, 9, 7);
  const cv::Mat cr = CensusTransform(BenchPair().right, 9, 7);
  for (auto _ : state) {
    cv::Mat sum =
        AggregateCosts(CostVolume(cl, cr, o.range), BenchPair().left, o);
    benchmark::DoNotOptimize(sum.data);
  }
}
BENCHMARK(BM_CostAndAggregationReference)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The same from the fast sweeps; args: simd, threads.
void BM_CostAndAggregationFast(benchmark::State& state) {
  const SgmOptions o =
      BenchOptions(state.range(0) != 0, static_cast<int>(state.range(1)));
  const cv::Mat cl = CensusTransform(BenchPair().left, 9, 7);
  const cv::Mat cr = CensusTransform(BenchPair().right, 9, 7);
  for (auto _ : state) {
    cv::Mat sum = AggregateCensusFast(cl, cr, BenchPair().left, o);
    benchmark::DoNotOptimize(sum.data);
  }
}
BENCHMARK(BM_CostAndAggregationFast)
    ->Args({0, 1})
    ->Args({1, 1})
    ->Args({1, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Winner-takes-all with the left-right check (no confidence) over the
// pair's rows of total sums; args: simd, disparities.
void BM_WinnerTakesAll(benchmark::State& state) {
  const int n = static_cast<int>(state.range(1));
  const int stride = sgm_internal::PaddedStride(n);
  SgmOptions o = BenchOptions(true, 2);
  o.range = {0, n};
  const cv::Mat packed =
      AggregateCensusFast(CensusTransform(BenchPair().left, 9, 7),
                          CensusTransform(BenchPair().right, 9, 7),
                          BenchPair().left,
                          o);
  const std::size_t row = static_cast<std::size_t>(kWidth) * stride;
  std::vector<uint16_t> sums(row * kHeight);
  for (int p = 0; p < kWidth * kHeight; ++p) {
    std::copy_n(packed.ptr<uint16_t>(p),
                n,
                sums.data() + static_cast<std::size_t>(p) * stride);
  }
  sgm_internal::WtaInput in;
  in.width = kWidth;
  in.num_disparities = n;
  in.stride = stride;
  in.uniqueness = o.uniqueness;
  in.lr_max_diff = o.lr_max_diff;
  cv::Mat out(kHeight, kWidth, CV_32F);
  for (auto _ : state) {
    for (int y = 0; y < kHeight; ++y) {
      sgm_internal::WinnerTakesAllRow(sums.data() + row * (y % 4 + 100),
                                      in,
                                      state.range(0) != 0,
                                      out.ptr<float>(y),
                                      nullptr);
    }
    benchmark::DoNotOptimize(out.data);
  }
}
BENCHMARK(BM_WinnerTakesAll)
    ->Args({0, 32})
    ->Args({1, 32})
    ->Args({1, 64})
    ->Args({1, 128})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_SgmReference(benchmark::State& state) {
  const SgmOptions o = BenchOptions(false, 1);
  for (auto _ : state) {
    cv::Mat d = ComputeSgmReference(o, BenchPair().left, BenchPair().right);
    benchmark::DoNotOptimize(d.data);
  }
}
BENCHMARK(BM_SgmReference)->Unit(benchmark::kMillisecond)->UseRealTime();

// The whole matcher (with fill and median); args: simd, threads.
void BM_Sgm(benchmark::State& state) {
  SgmMatcher matcher(
      BenchOptions(state.range(0) != 0, static_cast<int>(state.range(1))));
  for (auto _ : state) {
    cv::Mat d = matcher.Compute(BenchPair().left, BenchPair().right);
    benchmark::DoNotOptimize(d.data);
  }
}
BENCHMARK(BM_Sgm)
    ->Args({0, 2})
    ->Args({1, 1})
    ->Args({1, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// OpenCV's StereoSGBM, 3-way, default settings; arg: threads.
void BM_OpenCvSgbm3Way(benchmark::State& state) {
  cv::setNumThreads(static_cast<int>(state.range(0)));
  const OpenCvSgbmOptions o =
      OpenCvPreset("opencv-sgbm3way", {0, kDisparities});
  for (auto _ : state) {
    cv::Mat d = ComputeOpenCvSgbm(o, BenchPair().left, BenchPair().right);
    benchmark::DoNotOptimize(d.data);
  }
}
BENCHMARK(BM_OpenCvSgbm3Way)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace stereocell::stereo

BENCHMARK_MAIN();

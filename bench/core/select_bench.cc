// KthSmallestNonNegative against std::nth_element on what the plane fit
// gives it: the absolute band-passed differences of 400 000 pixels
// (half-normal, a few grey levels wide, a tail of outliers), the median.
#include "stereocell/core/select.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace stereocell::bench {
namespace {

std::vector<float> Residuals() {
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0, 2.5f);
  std::uniform_real_distribution<float> outlier(0, 60);
  std::bernoulli_distribution is_outlier(0.1);
  std::vector<float> v(400'000);
  for (float& x : v) x = is_outlier(rng) ? outlier(rng) : std::abs(noise(rng));
  return v;
}

void BM_MedianNthElement(benchmark::State& state) {
  const std::vector<float> input = Residuals();
  std::vector<float> v;
  for (auto _ : state) {
    v = input;  // nth_element reorders: a fresh copy each time
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    benchmark::DoNotOptimize(v[v.size() / 2]);
  }
}
BENCHMARK(BM_MedianNthElement)->Unit(benchmark::kMicrosecond);

void BM_MedianRadixSelect(benchmark::State& state) {
  const std::vector<float> input = Residuals();
  std::vector<float> v, scratch;
  for (auto _ : state) {
    v = input;  // the same copy as the reference's, for a like comparison
    benchmark::DoNotOptimize(
        KthSmallestNonNegative(v.data(), v.size(), v.size() / 2, &scratch));
  }
}
BENCHMARK(BM_MedianRadixSelect)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace stereocell::bench

BENCHMARK_MAIN();

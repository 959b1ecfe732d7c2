#include "stereocell/core/select.h"

#include "stereocell/core/error.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace stereocell {
namespace {

// The reference: std::nth_element on a copy.
float Reference(std::vector<float> v, std::size_t k) {
  std::nth_element(
      v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

void ExpectAgreesAtEveryRankTested(const std::vector<float>& v,
                                   std::mt19937* rng) {
  std::vector<float> scratch;
  const std::vector<float> before = v;
  std::uniform_int_distribution<std::size_t> rank(0, v.size() - 1);
  std::vector<std::size_t> ks = {0, v.size() / 2, v.size() - 1};
  for (int i = 0; i < 5; ++i) ks.push_back(rank(*rng));
  for (const std::size_t k : ks) {
    ASSERT_EQ(KthSmallestNonNegative(v.data(), v.size(), k, &scratch),
              Reference(v, k))
        << "n " << v.size() << " k " << k;
  }
  EXPECT_EQ(v, before);  // the input is left as it was
}

TEST(KthSmallestNonNegative, AgreesWithNthElementOnOddSizesAndSpreads) {
  std::mt19937 rng(7);
  for (const std::size_t n : {1u, 2u, 3u, 17u, 1001u, 40'013u}) {
    // Residual-like (half-normal), wide (log-uniform over 60 octaves) and
    // coarse (few distinct values, many ties).
    std::normal_distribution<float> normal(0, 3);
    std::uniform_real_distribution<float> exponent(-30, 30);
    std::uniform_int_distribution<int> level(0, 4);
    std::vector<float> half_normal(n), wide(n), ties(n);
    for (std::size_t i = 0; i < n; ++i) {
      half_normal[i] = std::abs(normal(rng));
      wide[i] = std::exp2(exponent(rng));
      ties[i] = 0.25f * static_cast<float>(level(rng));
    }
    ExpectAgreesAtEveryRankTested(half_normal, &rng);
    ExpectAgreesAtEveryRankTested(wide, &rng);
    ExpectAgreesAtEveryRankTested(ties, &rng);
  }
}

// -0 and +0, a denormal, infinities: in the order of their values.
TEST(KthSmallestNonNegative, ZerosAndInfinitiesOrderAsValues) {
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<float> v = {inf, 0.f, 3.5f, inf, -0.f, 1e-40f, 2.f};
  std::vector<float> scratch;
  std::vector<float> sorted = v;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t k = 0; k < v.size(); ++k) {
    EXPECT_EQ(KthSmallestNonNegative(v.data(), v.size(), k, &scratch),
              sorted[k]);
  }
}

TEST(KthSmallestNonNegative, ARankPastTheEndIsABrokenPrecondition) {
  const std::vector<float> v = {1.f, 2.f};
  std::vector<float> scratch;
  EXPECT_THROW(KthSmallestNonNegative(v.data(), v.size(), 2, &scratch),
               InvalidArgument);
}

}  // namespace
}  // namespace stereocell

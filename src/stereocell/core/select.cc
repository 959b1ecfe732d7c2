#include "stereocell/core/select.h"

#include "stereocell/core/error.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>

namespace stereocell {
namespace {

// The top 12 bits of a non-negative float: its exponent and the first 4
// bits of its mantissa (bins a sixteenth of an octave wide).
constexpr int kShift = 20;
constexpr std::size_t kBins = std::size_t{1} << (32 - kShift);

// The sign bit dropped: -0 is binned with +0 (they compare equal).
uint32_t Bits(float v) {
  uint32_t u = 0;
  std::memcpy(&u, &v, sizeof u);
  return u & 0x7FFFFFFFu;
}

}  // namespace

float KthSmallestNonNegative(const float* values,
                             std::size_t n,
                             std::size_t k,
                             std::vector<float>* scratch) {
  STEREOCELL_CHECK(k < n);
  std::array<std::size_t, kBins> count{};
  for (std::size_t i = 0; i < n; ++i) ++count[Bits(values[i]) >> kShift];
  std::size_t bin = 0, below = 0;
  while (below + count[bin] <= k) below += count[bin++];
  scratch->clear();
  scratch->reserve(count[bin]);
  for (std::size_t i = 0; i < n; ++i) {
    if ((Bits(values[i]) >> kShift) == bin) scratch->push_back(values[i]);
  }
  const auto kth = scratch->begin() + static_cast<std::ptrdiff_t>(k - below);
  std::nth_element(scratch->begin(), kth, scratch->end());
  return *kth;
}

}  // namespace stereocell

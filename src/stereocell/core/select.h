// The k-th smallest of non-negative floats, by radix selection.
//
// The bit patterns of non-negative IEEE floats (+0 up to +inf) order as
// the values do, so one histogram pass over their top bits finds the bin
// that holds the k-th smallest, and std::nth_element finishes within that
// bin alone. The result is the same value std::nth_element gives over the
// whole range. On the plane fit's 400 000 robust-sigma samples it is 5-8x
// faster than std::nth_element (bench/core/select_bench.cc).
#pragma once

#include <cstddef>
#include <vector>

namespace stereocell {

// The k-th smallest (0-based) of values[0, n); every value must be
// non-negative (-0 included) or +inf (no NaN, no negative numbers, not
// checked) and
// k < n. `scratch` holds one bin's values; the input is not modified.
float KthSmallestNonNegative(const float* values,
                             std::size_t n,
                             std::size_t k,
                             std::vector<float>* scratch);

}  // namespace stereocell

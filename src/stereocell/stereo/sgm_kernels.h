// The fast kernels behind ComputeSgm: census transform, Hamming cost rows
// and the two aggregation sweeps, each in a portable scalar version and an
// AVX2 version picked at run time (any x86-64 runs the portable one). Both
// give exactly the results of the scalar reference in sgm.cc; tests compare
// them on random images of odd sizes.
//
// Layout: costs and path sums of one image row are W pixels of `stride`
// lanes (stride = num_disparities rounded up to 16); lanes past
// num_disparities are padding and hold no meaning.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace stereocell::stereo::sgm_internal {

// True when this CPU runs the AVX2 kernels.
bool CpuHasAvx2();

inline int PaddedStride(int num_disparities) {
  return (num_disparities + 15) / 16 * 16;
}

// Census signatures as CensusTransform in sgm.h (CV_64F holding uint64
// bits), with the window clamped at the borders, into *census (reused when
// it has the right size).
void FastCensus(const cv::Mat& gray,
                int width,
                int height,
                bool simd,
                int threads,
                cv::Mat* census);

// What a sweep needs; all pointers stay owned by the caller.
struct SweepInput {
  int width = 0, height = 0;
  int min_disparity = 0, num_disparities = 0, stride = 0;
  int p1 = 0;
  const uint16_t* p2_by_intensity_step = nullptr;  // 256 entries
  bool diagonals = false;                          // 8 paths instead of 4
  const cv::Mat* gray = nullptr;                   // CV_8U
  const cv::Mat* census_left = nullptr;            // from FastCensus
  const cv::Mat* census_right = nullptr;
};

// Where a sweep finds the costs of row y and puts the sums of its paths:
// begin(y, own) returns the sum buffer to fill (`own` or one of the sink's),
// the cost row (W * stride lanes, plus 32 bytes of slack) with compute_cost
// telling the sweep to compute it, `add` (may be null): sums the sweep adds
// to its own (W * stride lanes, wrapping as the reference adds), and
// `stream`: the sums are read back much later (the kernels may store them
// past the caches; sum is then 32-byte aligned); end(y, row) receives the
// filled sums.
struct RowBuffers {
  uint16_t* sum = nullptr;
  uint8_t* cost = nullptr;
  bool compute_cost = false;
  const uint16_t* add = nullptr;
  bool stream = false;
};
struct RowSink {
  RowBuffers (*begin)(void* context, int y, uint16_t* own) = nullptr;
  void (*end)(void* context, int y, uint16_t* row) = nullptr;
  void* context = nullptr;
};

// One aggregation sweep over all rows: forward = top to bottom with the
// paths from the left, above, above-left and above-right; backward = bottom
// to top with the other four (4 paths: horizontal and vertical only).
// Row buffers of one sweep, kept by the caller between calls.
struct SweepScratch {
  std::vector<uint8_t> planes;
  std::vector<uint16_t> sum, paths, zero, mins;
  std::vector<uint8_t> paths8, zero8, mins8;  // 8-bit path values
};

void Sweep(const SweepInput& input,
           bool forward,
           bool simd,
           const RowSink& sink,
           SweepScratch* scratch);

struct WtaInput {
  int width = 0, min_disparity = 0, num_disparities = 0, stride = 0;
  double uniqueness = 1;
  bool subpixel = true;
  int lr_max_diff = 1;
};

// Winner-takes-all for one row of total sums: the best lane among those
// whose right pixel exists; NaN where the best is not `uniqueness` times
// better than the best non-adjacent lane; parabola sub-pixel refinement;
// NaN where the right image's winner (from the same sums: right pixel xr at
// lane k is left pixel xr + d) differs by more than lr_max_diff lanes.
// `confidence` (may be null): 0 where out is NaN, else 255 (second - best)
// / second with the best non-adjacent lane as second, at least 1.
void WinnerTakesAllRow(const uint16_t* sum,
                       const WtaInput& input,
                       bool simd,
                       float* out,
                       uint8_t* confidence = nullptr);

}  // namespace stereocell::stereo::sgm_internal

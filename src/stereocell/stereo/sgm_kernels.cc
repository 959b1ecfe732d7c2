#include "stereocell/stereo/sgm_kernels.h"

#include "stereocell/core/error.h"
#include "stereocell/core/parallel.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <utility>
#include <vector>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define STEREOCELL_SGM_X86 1
#endif

namespace stereocell::stereo::sgm_internal {
namespace {

constexpr uint8_t kOutside = 64;  // == kOutsideCost in sgm.h

struct SweepBuffers {
  uint8_t* cost = nullptr;       // W * stride
  uint16_t* sum = nullptr;       // W * stride
  uint16_t* prev[3] = {};        // per row path: W * stride
  uint16_t* cur[3] = {};         // per row path: W * stride
  uint16_t* min_prev[3] = {};    // per row path: W
  uint16_t* min_cur[3] = {};     // per row path: W
  uint16_t* horizontal[2] = {};  // stride each
};

// ---- Portable path update --------------------------------------------------

// L = C where the path starts; returns min_k L.
inline uint16_t InitGeneric(
    const uint8_t* c, uint16_t* l, uint16_t* s, int n, int /*stride*/) {
  int m = 0xFFFF;
  for (int k = 0; k < n; ++k) {
    l[k] = c[k];
    s[k] = static_cast<uint16_t>(s[k] + c[k]);
    m = std::min<int>(m, c[k]);
  }
  return static_cast<uint16_t>(m);
}

// L(p, d) = C(p, d) + min(L(q, d), L(q, d +- 1) + P1, min L(q) + P2)
//           - min L(q); returns min_k L(p, k).
inline uint16_t StepGeneric(const uint16_t* lp,
                            int min_prev,
                            const uint8_t* c,
                            uint16_t* l,
                            uint16_t* s,
                            int p1,
                            int p2,
                            int n,
                            int /*stride*/) {
  int m = 0xFFFF;
  const int jump = min_prev + p2;
  for (int k = 0; k < n; ++k) {
    int best = std::min<int>(lp[k], jump);
    if (k > 0) best = std::min(best, lp[k - 1] + p1);
    if (k + 1 < n) best = std::min(best, lp[k + 1] + p1);
    const int v = c[k] + best - min_prev;
    l[k] = static_cast<uint16_t>(v);
    s[k] = static_cast<uint16_t>(s[k] + v);
    m = std::min(m, v);
  }
  return static_cast<uint16_t>(m);
}

// ---- Winner-takes-all -------------------------------------------------------

struct WtaScratch {
  std::vector<int> best, right_best;
  std::vector<uint16_t> right_cost;  // AVX2: reversed, see WtaRowAvx2
  std::vector<int16_t> right_lane;   // AVX2: reversed
};

// Sub-pixel refinement, uniqueness decision and output of one pixel.
inline float Decide(const uint16_t* s,
                    int k_best,
                    int second,
                    int k_lo,
                    int k_hi,
                    const WtaInput& o) {
  if (second != 0xFFFF && s[k_best] > o.uniqueness * second) return NAN;
  double d = o.min_disparity + k_best;
  if (o.subpixel && k_best - 1 >= k_lo && k_best + 1 < k_hi) {
    const double a = s[k_best - 1], b = s[k_best], e = s[k_best + 1];
    const double den = a - 2 * b + e;
    if (den > 0) d += 0.5 * (a - e) / den;
  }
  return static_cast<float>(d);
}

// Valid lanes of pixel x: its right pixel x - min_disparity - k exists.
inline std::pair<int, int> ValidLanes(int x, const WtaInput& o) {
  return {std::clamp(x - o.min_disparity - o.width + 1, 0, o.num_disparities),
          std::clamp(x - o.min_disparity + 1, 0, o.num_disparities)};
}

void WtaRowGeneric(const uint16_t* sum,
                   const WtaInput& o,
                   float* out,
                   WtaScratch* scratch) {
  const int w = o.width;
  scratch->best.assign(static_cast<std::size_t>(w), -1);
  scratch->right_best.assign(static_cast<std::size_t>(w), -1);
  scratch->right_cost.assign(static_cast<std::size_t>(w), 0xFFFF);
  for (int x = 0; x < w; ++x) {
    out[x] = NAN;
    const uint16_t* s = sum + static_cast<std::size_t>(x) * o.stride;
    const auto [k_lo, k_hi] = ValidLanes(x, o);
    if (k_lo >= k_hi) continue;
    int k_best = k_lo;
    for (int k = k_lo; k < k_hi; ++k) {
      if (s[k] < s[k_best]) k_best = k;
      const auto xr = static_cast<std::size_t>(x - o.min_disparity - k);
      if (s[k] < scratch->right_cost[xr]) {
        scratch->right_cost[xr] = s[k];
        scratch->right_best[xr] = k;
      }
    }
    scratch->best[static_cast<std::size_t>(x)] = k_best;
    int second = 0xFFFF;
    for (int k = k_lo; k < k_hi; ++k) {
      if (std::abs(k - k_best) > 1) second = std::min<int>(second, s[k]);
    }
    out[x] = Decide(s, k_best, second, k_lo, k_hi, o);
  }
  if (o.lr_max_diff < 0) return;
  for (int x = 0; x < w; ++x) {
    const int k = scratch->best[static_cast<std::size_t>(x)];
    if (k < 0 || std::isnan(out[x])) continue;
    const int kr =
        scratch->right_best[static_cast<std::size_t>(x - o.min_disparity - k)];
    if (kr < 0 || std::abs(kr - k) > o.lr_max_diff) out[x] = NAN;
  }
}

#define SGM_SUFFIX Generic
#define SGM_TARGET
#include "stereocell/stereo/sgm_sweep.inc"
#undef SGM_TARGET
#undef SGM_SUFFIX

// ---- AVX2 path update ------------------------------------------------------
// 16 disparities per vector. Padding lanes (k >= n) are kept at 0xFFFF so
// that they never win a minimum; saturating adds keep them there.
#ifdef STEREOCELL_SGM_X86
#define SGM_AVX2 __attribute__((target("avx2,popcnt")))

// Lanes [lower15, v0 .. v14]: L(d - 1) for each lane of v.
SGM_AVX2 inline __m256i ShiftInLow(__m256i lower, __m256i v) {
  const __m256i x = _mm256_permute2x128_si256(lower, v, 0x21);
  return _mm256_alignr_epi8(v, x, 14);
}

// Lanes [v1 .. v15, upper0]: L(d + 1) for each lane of v.
SGM_AVX2 inline __m256i ShiftInHigh(__m256i v, __m256i upper) {
  const __m256i x = _mm256_permute2x128_si256(v, upper, 0x21);
  return _mm256_alignr_epi8(x, v, 2);
}

SGM_AVX2 inline uint16_t HorizontalMin(__m256i v) {
  const __m128i m =
      _mm_min_epu16(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  return static_cast<uint16_t>(_mm_extract_epi16(_mm_minpos_epu16(m), 0));
}

// 0xFFFF in the padding lanes of the last vector of n disparities.
SGM_AVX2 inline __m256i PaddingMask(int n) {
  const int real = n - (n - 1) / 16 * 16;  // lanes used in the last vector
  const __m256i lane =
      _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  return _mm256_cmpgt_epi16(lane, _mm256_set1_epi16(real - 1));
}

SGM_AVX2 inline uint16_t InitAvx2(
    const uint8_t* c, uint16_t* l, uint16_t* s, int n, int stride) {
  const int vectors = stride / 16;
  __m256i acc = _mm256_set1_epi16(-1);
  for (int i = 0; i < vectors; ++i) {
    __m256i t = _mm256_cvtepu8_epi16(
        _mm_loadu_si128(reinterpret_cast<const __m128i*>(c + 16 * i)));
    if (i == vectors - 1) t = _mm256_or_si256(t, PaddingMask(n));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(l + 16 * i), t);
    acc = _mm256_min_epu16(acc, t);
    auto* sp = reinterpret_cast<__m256i*>(s + 16 * i);
    _mm256_storeu_si256(sp, _mm256_adds_epu16(_mm256_loadu_si256(sp), t));
  }
  return HorizontalMin(acc);
}

SGM_AVX2 inline uint16_t StepAvx2(const uint16_t* lp,
                                  int min_prev,
                                  const uint8_t* c,
                                  uint16_t* l,
                                  uint16_t* s,
                                  int p1,
                                  int p2,
                                  int n,
                                  int stride) {
  const int vectors = stride / 16;
  const __m256i ones = _mm256_set1_epi16(-1);
  const __m256i vp1 = _mm256_set1_epi16(static_cast<int16_t>(p1));
  const __m256i vmin = _mm256_set1_epi16(static_cast<int16_t>(min_prev));
  const __m256i vjump = _mm256_set1_epi16(static_cast<int16_t>(min_prev + p2));
  __m256i acc = ones, lower = ones;
  __m256i v = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(lp));
  for (int i = 0; i < vectors; ++i) {
    const __m256i upper =
        i + 1 < vectors ? _mm256_loadu_si256(reinterpret_cast<const __m256i*>(
                              lp + 16 * (i + 1)))
                        : ones;
    __m256i t = _mm256_min_epu16(v, vjump);
    t = _mm256_min_epu16(t, _mm256_adds_epu16(ShiftInLow(lower, v), vp1));
    t = _mm256_min_epu16(t, _mm256_adds_epu16(ShiftInHigh(v, upper), vp1));
    t = _mm256_sub_epi16(t, vmin);
    t = _mm256_add_epi16(t,
                         _mm256_cvtepu8_epi16(_mm_loadu_si128(
                             reinterpret_cast<const __m128i*>(c + 16 * i))));
    if (i == vectors - 1) t = _mm256_or_si256(t, PaddingMask(n));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(l + 16 * i), t);
    acc = _mm256_min_epu16(acc, t);
    auto* sp = reinterpret_cast<__m256i*>(s + 16 * i);
    _mm256_storeu_si256(sp, _mm256_adds_epu16(_mm256_loadu_si256(sp), t));
    lower = v;
    v = upper;
  }
  return HorizontalMin(acc);
}

// The right image's winners are kept reversed, at q = origin - xr, so that
// the lanes k of one left pixel map to consecutive q and update 16 at a
// time; a masked lane holds 0xFFFF and never updates.
SGM_AVX2 void WtaRowAvx2(const uint16_t* sum,
                         const WtaInput& o,
                         float* out,
                         WtaScratch* scratch) {
  const int w = o.width, vectors = o.stride / 16;
  const int origin = w - 1 + std::max(0, -o.min_disparity);
  const std::size_t reversed = static_cast<std::size_t>(
      origin + std::abs(o.min_disparity) + o.stride + 16);
  scratch->best.assign(static_cast<std::size_t>(w), -1);
  scratch->right_cost.assign(reversed, 0xFFFF);
  scratch->right_lane.assign(reversed, -1);
  const __m256i ones = _mm256_set1_epi16(-1);
  const __m256i lane =
      _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  for (int x = 0; x < w; ++x) {
    out[x] = NAN;
    const uint16_t* s = sum + static_cast<std::size_t>(x) * o.stride;
    const auto [k_lo, k_hi] = ValidLanes(x, o);
    if (k_lo >= k_hi) continue;
    const __m256i lo = _mm256_set1_epi16(static_cast<int16_t>(k_lo));
    const __m256i hi = _mm256_set1_epi16(static_cast<int16_t>(k_hi));
    // q of lane 0: origin - (x - min_disparity).
    const int q0 = origin - x + o.min_disparity;
    uint16_t* rc = scratch->right_cost.data() + q0;
    int16_t* rl = scratch->right_lane.data() + q0;
    __m256i vmin = ones;
    for (int i = 0; i < vectors; ++i) {
      const __m256i k = _mm256_add_epi16(lane, _mm256_set1_epi16(16 * i));
      const __m256i invalid = _mm256_or_si256(
          _mm256_cmpgt_epi16(lo, k),
          _mm256_cmpgt_epi16(k, _mm256_sub_epi16(hi, _mm256_set1_epi16(1))));
      const __m256i v = _mm256_or_si256(
          _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s + 16 * i)),
          invalid);
      vmin = _mm256_min_epu16(vmin, v);
      auto* rcp = reinterpret_cast<__m256i*>(rc + 16 * i);
      auto* rlp = reinterpret_cast<__m256i*>(rl + 16 * i);
      const __m256i old = _mm256_loadu_si256(rcp);
      // v < old, unsigned: min(v, old) == v and v != old.
      const __m256i less =
          _mm256_andnot_si256(_mm256_cmpeq_epi16(v, old),
                              _mm256_cmpeq_epi16(_mm256_min_epu16(v, old), v));
      _mm256_storeu_si256(rcp, _mm256_min_epu16(v, old));
      _mm256_storeu_si256(rlp,
                          _mm256_blendv_epi8(_mm256_loadu_si256(rlp), k, less));
    }
    const uint16_t best_value = HorizontalMin(vmin);
    const __m256i vbest = _mm256_set1_epi16(static_cast<int16_t>(best_value));
    int k_best = -1;
    for (int i = 0; i < vectors && k_best < 0; ++i) {
      const __m256i k = _mm256_add_epi16(lane, _mm256_set1_epi16(16 * i));
      const __m256i valid = _mm256_andnot_si256(
          _mm256_or_si256(_mm256_cmpgt_epi16(lo, k),
                          _mm256_cmpgt_epi16(
                              k, _mm256_sub_epi16(hi, _mm256_set1_epi16(1)))),
          ones);
      const __m256i v =
          _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s + 16 * i));
      const auto mask = static_cast<uint32_t>(_mm256_movemask_epi8(
          _mm256_and_si256(valid, _mm256_cmpeq_epi16(v, vbest))));
      if (mask != 0) k_best = 16 * i + __builtin_ctz(mask) / 2;
    }
    scratch->best[static_cast<std::size_t>(x)] = k_best;
    const __m256i vk = _mm256_set1_epi16(static_cast<int16_t>(k_best));
    const __m256i two = _mm256_set1_epi16(2);
    __m256i vsecond = ones;
    for (int i = 0; i < vectors; ++i) {
      const __m256i k = _mm256_add_epi16(lane, _mm256_set1_epi16(16 * i));
      const __m256i excluded = _mm256_or_si256(
          _mm256_or_si256(_mm256_cmpgt_epi16(lo, k),
                          _mm256_cmpgt_epi16(
                              k, _mm256_sub_epi16(hi, _mm256_set1_epi16(1)))),
          _mm256_cmpgt_epi16(two, _mm256_abs_epi16(_mm256_sub_epi16(k, vk))));
      vsecond = _mm256_min_epu16(
          vsecond,
          _mm256_or_si256(
              _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s + 16 * i)),
              excluded));
    }
    out[x] = Decide(s, k_best, HorizontalMin(vsecond), k_lo, k_hi, o);
  }
  if (o.lr_max_diff < 0) return;
  for (int x = 0; x < w; ++x) {
    const int k = scratch->best[static_cast<std::size_t>(x)];
    if (k < 0 || std::isnan(out[x])) continue;
    const int kr = scratch->right_lane[static_cast<std::size_t>(
        origin - (x - o.min_disparity - k))];
    if (kr < 0 || std::abs(kr - k) > o.lr_max_diff) out[x] = NAN;
  }
}

#define SGM_SUFFIX Avx2
#define SGM_TARGET SGM_AVX2
#include "stereocell/stereo/sgm_sweep.inc"
#undef SGM_TARGET
#undef SGM_SUFFIX
#endif  // STEREOCELL_SGM_X86

}  // namespace

bool CpuHasAvx2() {
#ifdef STEREOCELL_SGM_X86
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("popcnt");
  }();
  return has;
#else
  return false;
#endif
}

cv::Mat FastCensus(
    const cv::Mat& gray, int width, int height, bool simd, int threads) {
  STEREOCELL_CHECK(gray.type() == CV_8UC1);
  cv::Mat padded;
  cv::copyMakeBorder(gray,
                     padded,
                     height / 2,
                     height / 2,
                     width / 2,
                     width / 2,
                     cv::BORDER_REPLICATE);
  cv::Mat out(gray.size(), CV_64F);
  const int rows = gray.rows;
  const int blocks = std::min(rows, 32);
  ParallelFor(
      static_cast<std::size_t>(blocks),
      [&](std::size_t b) {
        const int y0 = static_cast<int>(b) * rows / blocks;
        const int y1 = static_cast<int>(b + 1) * rows / blocks;
#ifdef STEREOCELL_SGM_X86
        if (simd && CpuHasAvx2()) {
          CensusRowsAvx2(padded, width, height, y0, y1, &out);
          return;
        }
#endif
        CensusRowsGeneric(padded, width, height, y0, y1, &out);
      },
      threads);
  return out;
}

void Sweep(const SweepInput& input,
           bool forward,
           bool simd,
           const RowSink& sink) {
  STEREOCELL_CHECK(input.stride % 16 == 0 &&
                   input.stride >= input.num_disparities);
  const std::size_t lanes =
      static_cast<std::size_t>(input.width) * input.stride;
  const int row_paths = input.diagonals ? 3 : 1;
  std::vector<uint8_t> cost(lanes);
  std::vector<uint16_t> rows(lanes * (1 + 2 * row_paths));
  std::vector<uint16_t> mins(static_cast<std::size_t>(input.width) * 2 *
                             row_paths);
  std::vector<uint16_t> horizontal(static_cast<std::size_t>(input.stride) * 2);
  SweepBuffers b;
  b.cost = cost.data();
  b.sum = rows.data();
  for (int j = 0; j < row_paths; ++j) {
    b.prev[j] = rows.data() + lanes * (1 + 2 * j);
    b.cur[j] = rows.data() + lanes * (2 + 2 * j);
    b.min_prev[j] = mins.data() + static_cast<std::size_t>(input.width) * 2 * j;
    b.min_cur[j] = b.min_prev[j] + input.width;
  }
  b.horizontal[0] = horizontal.data();
  b.horizontal[1] = horizontal.data() + input.stride;
#ifdef STEREOCELL_SGM_X86
  if (simd && CpuHasAvx2()) {
    SweepRowsAvx2(input, forward, b, sink);
    return;
  }
#endif
  SweepRowsGeneric(input, forward, b, sink);
}

void WinnerTakesAllRow(const uint16_t* sum,
                       const WtaInput& input,
                       bool simd,
                       float* out) {
  thread_local WtaScratch scratch;
#ifdef STEREOCELL_SGM_X86
  if (simd && CpuHasAvx2() && input.stride % 16 == 0) {
    WtaRowAvx2(sum, input, out, &scratch);
    return;
  }
#endif
  WtaRowGeneric(sum, input, out, &scratch);
}

}  // namespace stereocell::stereo::sgm_internal

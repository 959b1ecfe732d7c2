#include "stereocell/stereo/sgm_kernels.h"

#include "stereocell/core/error.h"
#include "stereocell/core/parallel.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <type_traits>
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
  uint16_t* sum = nullptr;  // W * stride
  // AVX2 costs: the 8 byte planes of the right census row, reversed.
  uint8_t* planes = nullptr;
  std::size_t plane_size = 0;
  std::size_t plane_offset = 0;
  bool bitalg = false;  // the AVX2 cost row may use AVX-512 BITALG
};

// The path values L of one sweep, in 16-bit lanes or (when they fit, see
// Sweep) 8-bit ones; `block` lanes a pixel, guards included.
template <class Lane>
struct PathBuffers {
  std::size_t block = 0;
  Lane* prev[3] = {};          // per row path: x = -1 .. W (see SweepRows)
  Lane* cur[3] = {};           // per row path: x = -1 .. W
  Lane* min_prev[3] = {};      // per row path: x = -1 .. W
  Lane* min_cur[3] = {};       // per row path: x = -1 .. W
  Lane* horizontal[2] = {};    // one block each
  const Lane* zero = nullptr;  // one block of zeros
};

// ---- Portable path update --------------------------------------------------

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

// NaN where `nan`, else v, as a select on the bits (no branch).
inline float NanWhere(bool nan, float v) {
  const uint32_t mask = 0U - static_cast<uint32_t>(nan);
  const uint32_t bits = (std::bit_cast<uint32_t>(v) & ~mask) |
                        (std::bit_cast<uint32_t>(NAN) & mask);
  return std::bit_cast<float>(bits);
}

struct WtaScratch {
  std::vector<int> best, right_best;
  std::vector<uint16_t> right_cost;  // AVX2: reversed, see WtaRowAvx2
  std::vector<int16_t> right_lane;   // AVX2: reversed
  // AVX2: the row's values and confidences, streamed out when complete.
  std::vector<float> row;
  std::vector<uint8_t> row_confidence;
};

// A map's confidence where its value is NaN: 0 (the kernels' own rows).
inline void ZeroConfidenceWhereNan(const float* out,
                                   int w,
                                   uint8_t* confidence) {
  for (int x = 0; x < w; ++x) {
    confidence[x] = std::isnan(out[x]) ? 0 : confidence[x];
  }
}

// round(255 (second - best) / second), halves up, in integers: equal to
// std::lround of the quotient in double, since a quotient of integers below
// 2^16 is never within rounding error of a half; at least 1.
inline uint8_t Confidence(int best, int second) {
  const int m = std::max(second, 1);
  const int margin =
      second == 0xFFFF ? 255 : (510 * (second - best) + m) / (2 * m);
  return static_cast<uint8_t>(std::clamp(margin, 1, 255));
}

// Sub-pixel refinement, uniqueness decision and output of one pixel; its
// confidence (if asked) is 255 (second - best) / second, at least 1.
// Without branches on the outcome: whether a pixel passes is as good as
// random in weak texture, and a mispredicted branch per pixel cost more
// than the whole decision (BM_WinnerTakesAll, see docs/BENCHMARKS.md).
inline float Decide(const uint16_t* s,
                    int k_best,
                    int second,
                    int k_lo,
                    int k_hi,
                    const WtaInput& o,
                    uint8_t* confidence) {
  const int best = s[k_best];
  const bool rejected = second != 0xFFFF && best > o.uniqueness * second;
  if (confidence != nullptr) *confidence = Confidence(best, second);
  double d = o.min_disparity + k_best;
  if (o.subpixel && k_best - 1 >= k_lo && k_best + 1 < k_hi) {
    // Equiangular (V) fit, which suits L1-like census costs: the parabola
    // locked sub-pixel values towards whole pixels (+-0.1 px, tilting a
    // rendered table's fitted plane by 0.64 degrees). k_best is the
    // smallest, so rise >= 0, and a rise of 0 means a == e (no shift).
    const double a = s[k_best - 1], b = best, e = s[k_best + 1];
    const double rise = std::max(a, e) - b;
    d += 0.5 * (a - e) / std::max(rise, 1.0);
  }
  return NanWhere(rejected, static_cast<float>(d));
}

// Valid lanes of pixel x: its right pixel x - min_disparity - k exists.
inline std::pair<int, int> ValidLanes(int x, const WtaInput& o) {
  return {std::clamp(x - o.min_disparity - o.width + 1, 0, o.num_disparities),
          std::clamp(x - o.min_disparity + 1, 0, o.num_disparities)};
}

// NaN where the right image's winner at the matched pixel xr (right(xr))
// differs from the left winner by more than lr_max_diff lanes. No branch on
// the outcome (see Decide); a pixel without a winner (best -1) is NaN
// already and looks up xr of lane 0, clamped into the row.
template <class RightWinner>
void LeftRightCheck(const WtaInput& o,
                    const std::vector<int>& best,
                    float* out,
                    RightWinner right) {
  if (o.lr_max_diff < 0) return;
  for (int x = 0; x < o.width; ++x) {
    const int k = best[static_cast<std::size_t>(x)];
    const int xr =
        std::clamp(x - o.min_disparity - std::max(k, 0), 0, o.width - 1);
    const int kr = right(xr);
    out[x] = NanWhere(kr < 0 || std::abs(kr - k) > o.lr_max_diff, out[x]);
  }
}

void WtaRowGeneric(const uint16_t* sum,
                   const WtaInput& o,
                   float* out,
                   uint8_t* confidence,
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
    out[x] = Decide(s,
                    k_best,
                    second,
                    k_lo,
                    k_hi,
                    o,
                    confidence == nullptr ? nullptr : confidence + x);
  }
  LeftRightCheck(o, scratch->best, out, [&](int xr) {
    return scratch->right_best[static_cast<std::size_t>(xr)];
  });
}

// Hamming costs of row y: lane k of pixel x is left x against right
// x - min_disparity - k, or kOutside where that pixel does not exist.
void CostRowGeneric(const SweepInput& in,
                    int y,
                    uint8_t* out,
                    const SweepBuffers& /*b*/) {
  const auto* cl = in.census_left->ptr<uint64_t>(y);
  const auto* cr = in.census_right->ptr<uint64_t>(y);
  const int w = in.width, n = in.num_disparities, stride = in.stride,
            dmin = in.min_disparity;
  for (int x = 0; x < w; ++x) {
    uint8_t* o = out + static_cast<std::size_t>(x) * stride;
    const uint64_t l = cl[x];
    const int k_lo = std::clamp(x - dmin - w + 1, 0, n);
    const int k_hi = std::clamp(x - dmin + 1, 0, n);
    int k = 0;
    for (; k < k_lo; ++k) o[k] = kOutside;
    const uint64_t* r = cr + (x - dmin);  // right pixel of lane k: r[-k]
    for (; k < k_hi; ++k) {
      o[k] = static_cast<uint8_t>(__builtin_popcountll(l ^ r[-k]));
    }
    for (; k < stride; ++k) o[k] = kOutside;
  }
}

// All paths of one pixel; lp[p] of a path without a previous pixel is a
// block of zeros with min 0 (then L = C; see SweepRows). kVectors: see the
// 8-bit PixelAvx2.
template <int kPaths, int /*kVectors*/>
inline void PixelGeneric(const uint16_t* const* lp,
                         const uint16_t* min_prev,
                         const uint16_t* p2,
                         const uint8_t* c,
                         uint16_t* const* l,
                         uint16_t* min_new,
                         uint16_t* s,
                         const uint16_t* add,
                         bool /*stream*/,
                         int p1,
                         int n,
                         int stride) {
  if (add != nullptr) {
    std::copy(add, add + n, s);
  } else {
    std::fill(s, s + n, uint16_t{0});
  }
  for (int p = 0; p < kPaths; ++p) {
    min_new[p] =
        StepGeneric(lp[p], min_prev[p], c, l[p], s, p1, p2[p], n, stride);
  }
}

inline void FenceGeneric() {}

// The P2 table by groups of 16 steps, for 16-lane byte lookups (P2Steps of
// the AVX2 suffix, 8-bit lanes): steps from 16 * groups on all take `tail`.
struct P2Groups {
  bool bytes = false;  // every P2 fits a byte (else the lookups are scalar)
  int groups = 0;
  uint8_t tail = 0;
  uint8_t group[16][16] = {};

  explicit P2Groups(const uint16_t* p2) {
    bytes = *std::max_element(p2, p2 + 256) <= 0xFF;
    int constant_from = 256;  // p2[constant_from ..] all equal p2[255]
    while (constant_from > 0 && p2[constant_from - 1] == p2[255]) {
      --constant_from;
    }
    groups = (constant_from + 15) / 16;
    tail = static_cast<uint8_t>(p2[255]);
    for (int d = 0; d < 256; ++d) {
      group[d / 16][d % 16] = static_cast<uint8_t>(p2[d]);
    }
  }
};

// out[x] = p2[|a[x] - b[x]|] for x < count: P2 of each pixel of a row's
// path from its intensity step.
template <class Lane>
inline void P2StepsGeneric(const uint8_t* a,
                           const uint8_t* b,
                           int count,
                           const uint16_t* p2,
                           const P2Groups& /*groups*/,
                           Lane* out) {
  for (int x = 0; x < count; ++x) {
    out[x] = static_cast<Lane>(p2[std::abs(a[x] - b[x])]);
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

// A vector of sums; `stream`: to the sum volume, where the other sweep
// reads it much later: stored past the caches (no read for ownership; the
// address is 32-byte aligned there), made visible by FenceAvx2 before the
// row is handed over.
SGM_AVX2 inline void StoreSum(uint16_t* at, __m256i v, bool stream) {
  if (stream) {
    _mm256_stream_si256(reinterpret_cast<__m256i*>(at), v);
  } else {
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(at), v);
  }
}
SGM_AVX2 inline void FenceAvx2() { _mm_sfence(); }

// P2StepsGeneric, 32 pixels at a time where the lanes are bytes: the step's
// low 4 bits index a 16-entry group of the table, its high 4 bits pick the
// group (only those before the table turns constant). Measured on 2001
// Venus (434 x 383, 32 disparities): the matcher without its
// post-processing 6.4 -> 6.1 ms on 2 threads, against four scalar lookups
// a pixel in the sweep's loop (or in a pass of their own: no faster).
template <class Lane>
SGM_AVX2 inline void P2StepsAvx2(const uint8_t* a,
                                 const uint8_t* b,
                                 int count,
                                 const uint16_t* p2,
                                 const P2Groups& groups,
                                 Lane* out) {
  int x = 0;
  if constexpr (std::is_same_v<Lane, uint8_t>) {
    if (groups.bytes) {
      const __m256i low_bits = _mm256_set1_epi8(0x0F);
      for (; x + 32 <= count; x += 32) {
        const __m256i u =
            _mm256_loadu_si256(reinterpret_cast<const __m256i*>(a + x));
        const __m256i v =
            _mm256_loadu_si256(reinterpret_cast<const __m256i*>(b + x));
        const __m256i step =
            _mm256_or_si256(_mm256_subs_epu8(u, v), _mm256_subs_epu8(v, u));
        const __m256i low = _mm256_and_si256(step, low_bits);
        const __m256i high =
            _mm256_and_si256(_mm256_srli_epi16(step, 4), low_bits);
        __m256i p = _mm256_set1_epi8(static_cast<char>(groups.tail));
        for (int g = 0; g < groups.groups; ++g) {
          const __m256i table = _mm256_broadcastsi128_si256(_mm_loadu_si128(
              reinterpret_cast<const __m128i*>(groups.group[g])));
          p = _mm256_blendv_epi8(
              p,
              _mm256_shuffle_epi8(table, low),
              _mm256_cmpeq_epi8(high, _mm256_set1_epi8(static_cast<char>(g))));
        }
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + x), p);
      }
    }
  }
  P2StepsGeneric(a + x, b + x, count - x, p2, groups, out + x);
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

// The per-pixel part of CostRowAvx2 where the CPU counts the bits of each
// byte itself (AVX-512 BITALG, on 256-bit vectors): one instruction per
// plane instead of the nibble table's six. Measured on sgm_bench's pair:
// the cost rows in half the time.
#define SGM_BITALG                                    \
  __attribute__((                                     \
      target("avx2,popcnt,avx512f,avx512vl,avx512bw," \
             "avx512bitalg")))
SGM_BITALG inline __m256i ByteCountsBitalg(__m256i v) {
  return _mm256_popcnt_epi8(v);
}
#define SGM_COST_PIXELS CostPixelsBitalg
#define SGM_COST_TARGET SGM_BITALG
#define SGM_BYTE_COUNTS ByteCountsBitalg
#include "stereocell/stereo/sgm_cost_pixels.inc"
#undef SGM_BYTE_COUNTS
#undef SGM_COST_TARGET
#undef SGM_COST_PIXELS

// STEREOCELL_NO_AVX512 set (to anything) keeps to AVX2: for tests of the
// AVX2 kernels on CPUs that have both.
bool CpuHasBitalg() {
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") &&
           __builtin_cpu_supports("avx512vl") &&
           __builtin_cpu_supports("avx512bw") &&
           __builtin_cpu_supports("avx512bitalg") &&
           std::getenv("STEREOCELL_NO_AVX512") == nullptr;
  }();
  return has;
}

// The popcount of each byte from a nibble table.
SGM_AVX2 inline __m256i ByteCountsLut(__m256i v) {
  const __m256i lut = _mm256_setr_epi8(0,
                                       1,
                                       1,
                                       2,
                                       1,
                                       2,
                                       2,
                                       3,
                                       1,
                                       2,
                                       2,
                                       3,
                                       2,
                                       3,
                                       3,
                                       4,
                                       0,
                                       1,
                                       1,
                                       2,
                                       1,
                                       2,
                                       2,
                                       3,
                                       1,
                                       2,
                                       2,
                                       3,
                                       2,
                                       3,
                                       3,
                                       4);
  const __m256i low = _mm256_set1_epi8(0x0F);
  return _mm256_add_epi8(
      _mm256_shuffle_epi8(lut, _mm256_and_si256(v, low)),
      _mm256_shuffle_epi8(lut, _mm256_and_si256(_mm256_srli_epi16(v, 4), low)));
}
#define SGM_COST_PIXELS CostPixelsLut
#define SGM_COST_TARGET SGM_AVX2
#define SGM_BYTE_COUNTS ByteCountsLut
#include "stereocell/stereo/sgm_cost_pixels.inc"
#undef SGM_BYTE_COUNTS
#undef SGM_COST_TARGET
#undef SGM_COST_PIXELS

// Hamming costs of row y, 32 lanes at a time: the right census row is
// split into 8 byte planes stored in reverse (lane k of left pixel x is
// then at plane index j0 + k), and each byte's popcount comes from a
// nibble table. Measured on eval3 Adirondack (80 lanes): about 3x faster
// than one scalar popcnt per lane. Lanes whose right pixel does not exist
// are set to kOutside afterwards; padding lanes are left undefined.
SGM_AVX2 void CostRowAvx2(const SweepInput& in,
                          int y,
                          uint8_t* out,
                          const SweepBuffers& b) {
  const auto* cr = in.census_right->ptr<uint64_t>(y);
  const int w = in.width;
  const std::size_t plane = b.plane_size;
  for (int xr = 0; xr < w; ++xr) {
    const auto j = static_cast<std::size_t>(w - 1 - xr) + b.plane_offset;
    const uint64_t v = cr[xr];
    for (int k = 0; k < 8; ++k) {
      b.planes[plane * k + j] = static_cast<uint8_t>(v >> (8 * k));
    }
  }
  if (b.bitalg) {
    CostPixelsBitalg(in, y, out, b);
    return;
  }
  CostPixelsLut(in, y, out, b);
}

// Lane arithmetic of the path kernels: 16-bit lanes (16 a vector) or 8-bit
// ones (32), unsigned and saturating where the recursion needs it.
struct Lanes16 {
  static constexpr int kBytes = 2;
  SGM_AVX2 static __m256i Min(__m256i a, __m256i b) {
    return _mm256_min_epu16(a, b);
  }
  SGM_AVX2 static __m256i AddSat(__m256i a, __m256i b) {
    return _mm256_adds_epu16(a, b);
  }
  SGM_AVX2 static __m256i Add(__m256i a, __m256i b) {
    return _mm256_add_epi16(a, b);
  }
  SGM_AVX2 static __m256i Sub(__m256i a, __m256i b) {
    return _mm256_sub_epi16(a, b);
  }
};
struct Lanes8 {
  static constexpr int kBytes = 1;
  SGM_AVX2 static __m256i Min(__m256i a, __m256i b) {
    return _mm256_min_epu8(a, b);
  }
  SGM_AVX2 static __m256i AddSat(__m256i a, __m256i b) {
    return _mm256_adds_epu8(a, b);
  }
  SGM_AVX2 static __m256i Add(__m256i a, __m256i b) {
    return _mm256_add_epi8(a, b);
  }
  SGM_AVX2 static __m256i Sub(__m256i a, __m256i b) {
    return _mm256_sub_epi8(a, b);
  }
};

// One vector of one path's new L: C + min(L(d), L(d -+ 1) + P1, min L + P2)
// - min L. Path 0 (along the row, `row` true) reads what the previous
// pixel has just stored: its L(d -+ 1) are built in registers from the
// whole vectors before, at and after (loads one lane off would span two
// stores, which the store buffer does not forward: about 15 cycles a
// vector, 32 % of the sweep on sgm_bench's pair); the other paths read the
// previous row, long stored, with loads one lane off (the guard lanes make
// the ends saturate). One saturating add of P1 serves both neighbours.
template <class L, class Lane>
SGM_AVX2 inline __m256i PathStep(bool row,
                                 const Lane* at,
                                 __m256i before,
                                 __m256i here,
                                 __m256i after,
                                 __m256i jump,
                                 __m256i min,
                                 __m256i p1,
                                 __m256i cost) {
  __m256i q, neighbours;
  if (row) {
    q = here;
    const __m256i below = _mm256_alignr_epi8(
        q, _mm256_permute2x128_si256(before, q, 0x21), 16 - L::kBytes);
    const __m256i above = _mm256_alignr_epi8(
        _mm256_permute2x128_si256(q, after, 0x21), q, L::kBytes);
    neighbours = L::Min(below, above);
  } else {
    q = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(at));
    neighbours =
        L::Min(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(at - 1)),
               _mm256_loadu_si256(reinterpret_cast<const __m256i*>(at + 1)));
  }
  const __m256i t = L::Min(L::Min(q, jump), L::AddSat(neighbours, p1));
  return L::Add(L::Sub(t, min), cost);
}

// All paths of one pixel at once (PathStep), 16 disparities per vector:
// the sum is written once. Measured on eval3 Adirondack (718 x 496, 80
// lanes): the fused loop takes about half the time of one path at a time
// with in-register lane shifts.
template <int kPaths, int /*kVectors*/>
SGM_AVX2 inline void PixelAvx2(const uint16_t* const* lp,
                               const uint16_t* min_prev,
                               const uint16_t* p2,
                               const uint8_t* c,
                               uint16_t* const* l,
                               uint16_t* min_new,
                               uint16_t* s,
                               const uint16_t* add,
                               bool stream,
                               int p1,
                               int n,
                               int stride) {
  const int vectors = stride / 16;
  const __m256i ones = _mm256_set1_epi16(-1);
  const __m256i vp1 = _mm256_set1_epi16(static_cast<int16_t>(p1));
  const __m256i pad = PaddingMask(n);
  __m256i vmin[kPaths], vjump[kPaths], acc[kPaths];
  for (int p = 0; p < kPaths; ++p) {
    vmin[p] = _mm256_set1_epi16(static_cast<int16_t>(min_prev[p]));
    vjump[p] = _mm256_set1_epi16(static_cast<int16_t>(min_prev[p] + p2[p]));
    acc[p] = ones;
  }
  // Path 0's previous L: vectors i - 1, i and i + 1 (0xFFFF past the ends).
  __m256i row_before = ones;
  __m256i row_at = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(lp[0]));
  for (std::ptrdiff_t i = 0; i < vectors; ++i) {
    const __m256i cost = _mm256_cvtepu8_epi16(
        _mm_loadu_si128(reinterpret_cast<const __m128i*>(c + 16 * i)));
    const __m256i row_after =
        i + 1 < vectors ? _mm256_loadu_si256(reinterpret_cast<const __m256i*>(
                              lp[0] + 16 * (i + 1)))
                        : ones;
    __m256i total = _mm256_setzero_si256();
    for (int p = 0; p < kPaths; ++p) {
      __m256i t = PathStep<Lanes16>(p == 0,
                                    lp[p] + 16 * i,
                                    row_before,
                                    row_at,
                                    row_after,
                                    vjump[p],
                                    vmin[p],
                                    vp1,
                                    cost);
      if (i == vectors - 1) t = _mm256_or_si256(t, pad);
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(l[p] + 16 * i), t);
      acc[p] = _mm256_min_epu16(acc[p], t);
      total = _mm256_adds_epu16(total, t);
    }
    if (add != nullptr) {  // the other sweep's paths (wrapping, as the
                           // reference adds)
      total = _mm256_add_epi16(
          total,
          _mm256_loadu_si256(reinterpret_cast<const __m256i*>(add + 16 * i)));
    }
    StoreSum(s + 16 * i, total, stream);
    row_before = row_at;
    row_at = row_after;
  }
  for (int p = 0; p < kPaths; ++p) min_new[p] = HorizontalMin(acc[p]);
}

// 8-bit lanes: every path value L = C + min(...) - min L(q) is at most
// kOutside + P2, so when 2 (kOutside + P2) < 256 the paths run 32
// disparities to a vector, two paths are summed in 8 bits, and only the sum
// is widened to 16 (Sweep picks it; the values are those of the 16-bit
// kernel). The path blocks are PathLanes8(n) + 32 lanes (32 guards at
// 0xFF); lanes n and up of the last vector are padding at 0xFF. The cost
// row's lanes past n, the next pixel's included, only reach padding lanes.
// Measured on sgm_bench's pair (450 x 375, 64 disparities): the 8 paths'
// aggregation in 0.6 of the 16-bit kernel's time.
inline int PathLanes8(int n) { return (n + 31) / 32 * 32; }

SGM_AVX2 inline uint8_t HorizontalMin8(__m256i v) {
  __m128i m =
      _mm_min_epu8(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  m = _mm_min_epu8(m, _mm_srli_epi16(m, 8));  // low byte of each 16 bits
  m = _mm_and_si128(m, _mm_set1_epi16(0x00FF));
  return static_cast<uint8_t>(_mm_extract_epi16(_mm_minpos_epu16(m), 0));
}

// kVectors: the vectors a path block holds, PathLanes8(n) / 32, when the
// caller knows it at compile time (0: from n). Measured on 2001 Venus (32
// disparities, one vector): the matcher without its post-processing 6.9 ->
// 6.5 ms on 2 threads, the loop's branches and its carried vectors gone.
template <int kPaths, int kVectors>
SGM_AVX2 inline void PixelAvx2(const uint8_t* const* lp,
                               const uint8_t* min_prev,
                               const uint16_t* p2,
                               const uint8_t* c,
                               uint8_t* const* l,
                               uint8_t* min_new,
                               uint16_t* s,
                               const uint16_t* add,
                               bool stream,
                               int p1,
                               int n,
                               int stride) {
  const int vectors = kVectors > 0 ? kVectors : PathLanes8(n) / 32;
  const __m256i ones = _mm256_set1_epi8(-1);
  const __m256i vp1 = _mm256_set1_epi8(static_cast<char>(p1));
  const int real = n - (vectors - 1) * 32;  // lanes used in the last vector
  const __m256i pad =
      _mm256_cmpgt_epi8(_mm256_setr_epi8(0,
                                         1,
                                         2,
                                         3,
                                         4,
                                         5,
                                         6,
                                         7,
                                         8,
                                         9,
                                         10,
                                         11,
                                         12,
                                         13,
                                         14,
                                         15,
                                         16,
                                         17,
                                         18,
                                         19,
                                         20,
                                         21,
                                         22,
                                         23,
                                         24,
                                         25,
                                         26,
                                         27,
                                         28,
                                         29,
                                         30,
                                         31),
                        _mm256_set1_epi8(static_cast<char>(real - 1)));
  __m256i vmin[kPaths], vjump[kPaths], acc[kPaths];
  for (int p = 0; p < kPaths; ++p) {
    vmin[p] = _mm256_set1_epi8(static_cast<char>(min_prev[p]));
    vjump[p] = _mm256_set1_epi8(static_cast<char>(min_prev[p] + p2[p]));
    acc[p] = ones;
  }
  __m256i row_before = ones;
  __m256i row_at = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(lp[0]));
  for (std::ptrdiff_t i = 0; i < vectors; ++i) {
    const __m256i cost =
        _mm256_loadu_si256(reinterpret_cast<const __m256i*>(c + 32 * i));
    const __m256i row_after =
        i + 1 < vectors ? _mm256_loadu_si256(reinterpret_cast<const __m256i*>(
                              lp[0] + 32 * (i + 1)))
                        : ones;
    __m256i pair[2] = {_mm256_setzero_si256(), _mm256_setzero_si256()};
    for (int p = 0; p < kPaths; ++p) {
      __m256i t = PathStep<Lanes8>(p == 0,
                                   lp[p] + 32 * i,
                                   row_before,
                                   row_at,
                                   row_after,
                                   vjump[p],
                                   vmin[p],
                                   vp1,
                                   cost);
      if (i == vectors - 1) t = _mm256_or_si256(t, pad);
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(l[p] + 32 * i), t);
      acc[p] = _mm256_min_epu8(acc[p], t);
      pair[p / 2] = _mm256_adds_epu8(pair[p / 2], t);
    }
    __m256i lo = _mm256_cvtepu8_epi16(_mm256_castsi256_si128(pair[0]));
    __m256i hi = _mm256_cvtepu8_epi16(_mm256_extracti128_si256(pair[0], 1));
    if (kPaths > 2) {
      lo = _mm256_add_epi16(
          lo, _mm256_cvtepu8_epi16(_mm256_castsi256_si128(pair[1])));
      hi = _mm256_add_epi16(
          hi, _mm256_cvtepu8_epi16(_mm256_extracti128_si256(pair[1], 1)));
    }
    if (add != nullptr) {
      lo = _mm256_add_epi16(
          lo,
          _mm256_loadu_si256(reinterpret_cast<const __m256i*>(add + 32 * i)));
    }
    StoreSum(s + 32 * i, lo, stream);
    if (32 * i + 16 < stride) {
      if (add != nullptr) {
        hi = _mm256_add_epi16(
            hi,
            _mm256_loadu_si256(
                reinterpret_cast<const __m256i*>(add + 32 * i + 16)));
      }
      StoreSum(s + 32 * i + 16, hi, stream);
    }
    row_before = row_at;
    row_at = row_after;
  }
  for (int p = 0; p < kPaths; ++p) min_new[p] = HorizontalMin8(acc[p]);
}

struct MinU16 {
  SGM_AVX2 __m256i operator()(__m256i a, __m256i b) const {
    return _mm256_min_epu16(a, b);
  }
};
struct MinU32 {
  SGM_AVX2 __m256i operator()(__m256i a, __m256i b) const {
    return _mm256_min_epu32(a, b);
  }
};

// The steps that MinOfEach8 and MinOfEach16 share, a transpose as they
// reduce. First, for r[0 .. 4 quads): u[q] holds, per 128 bits, two 64-bit
// partial minima of r(4q) and two of r(4q + 2) (low half), of r(4q + 1)
// and r(4q + 3) (high half).
template <class Min>
SGM_AVX2 inline void MinOfQuads(const __m256i* r,
                                int quads,
                                __m256i* u,
                                Min min) {
  for (int q = 0; q < quads; ++q) {
    __m256i t[2];
    for (int i = 0; i < 2; ++i) {
      // [r lows | next r lows] against the highs.
      const __m256i a = r[4 * q + 2 * i], b = r[4 * q + 2 * i + 1];
      t[i] = min(_mm256_permute2x128_si256(a, b, 0x20),
                 _mm256_permute2x128_si256(a, b, 0x31));
    }
    u[q] = min(_mm256_unpacklo_epi64(t[0], t[1]),
               _mm256_unpackhi_epi64(t[0], t[1]));
  }
}

// Then two quads' u into one 32-bit partial minimum of each of the 8
// vectors, lanes in the order 0 4 2 6 1 5 3 7.
template <class Min>
SGM_AVX2 inline __m256i MinOfOctet(__m256i u0, __m256i u1, Min min) {
  const __m256i lo = _mm256_unpacklo_epi32(u0, u1);
  const __m256i hi = _mm256_unpackhi_epi32(u0, u1);
  return min(_mm256_unpacklo_epi64(lo, hi), _mm256_unpackhi_epi64(lo, hi));
}

// Lane p of the result: the smallest of vector r[p]'s 8 32-bit lanes (3
// steps of shuffles and minima for 8 pixels instead of a horizontal
// minimum each).
SGM_AVX2 inline __m256i MinOfEach8(const __m256i* r) {
  __m256i u[2];
  MinOfQuads(r, 2, u, MinU32());
  // The order 0 4 2 6 1 5 3 7 is its own inverse.
  return _mm256_permutevar8x32_epi32(MinOfOctet(u[0], u[1], MinU32()),
                                     _mm256_setr_epi32(0, 4, 2, 6, 1, 5, 3, 7));
}

// Lane p of the result: the smallest of vector r[p]'s 16 16-bit lanes, as
// MinOfEach8 for 16 pixels.
SGM_AVX2 inline __m256i MinOfEach16(const __m256i* r) {
  __m256i u[4], w[2];
  MinOfQuads(r, 4, u, MinU16());
  for (std::ptrdiff_t i = 0; i < 2; ++i) {
    w[i] = MinOfOctet(u[2 * i], u[2 * i + 1], MinU16());
    // Each 32 bits: two partials; the smaller into the low half, 0 above.
    w[i] = _mm256_min_epu16(w[i], _mm256_srli_epi32(w[i], 16));
    w[i] = _mm256_and_si256(w[i], _mm256_set1_epi32(0xFFFF));
  }
  // Lanes: pixels 0 4 2 6 8 12 10 14 | 1 5 3 7 9 13 11 15.
  const __m256i packed = _mm256_packus_epi32(w[0], w[1]);
  alignas(32) static constexpr uint8_t kOrder[32] = {
      0, 1, 8, 9, 4, 5, 12, 13, 2, 3, 10, 11, 6, 7, 14, 15,
      0, 1, 8, 9, 4, 5, 12, 13, 2, 3, 10, 11, 6, 7, 14, 15};
  return _mm256_shuffle_epi8(
      _mm256_permute4x64_epi64(packed, 0xD8),
      _mm256_load_si256(reinterpret_cast<const __m256i*>(kOrder)));
}

// What Decide needs of the pixels of a block: the winner k, its cost, the
// costs either side (the winner's own where the fit does not apply: the
// fit then adds 0), the best non-adjacent cost, and -1 where the pixel has
// a valid lane at all (0: NaN).
struct DecideInputs {
  alignas(32) int32_t k[16], best[16], left[16], right[16], second[16],
      valid[16];
};

SGM_AVX2 inline __m128i LoadQuad(const int32_t* v) {
  return _mm_load_si128(reinterpret_cast<const __m128i*>(v));
}

// Decide for pixels p .. p + 3 of a block, in double as Decide computes
// (the same operations in the same order: the same floats), into out[0, 4).
// Measured on 2001 Venus (434 x 383, 32 disparities): the matcher without
// its post-processing 6.3 -> 6.0 ms on 2 threads, against Decide a pixel
// at a time.
SGM_AVX2 inline void DecideQuadAvx2(const DecideInputs& in,
                                    int p,
                                    const WtaInput& o,
                                    float* out) {
  const __m256d best = _mm256_cvtepi32_pd(LoadQuad(in.best + p));
  const __m256d second = _mm256_cvtepi32_pd(LoadQuad(in.second + p));
  const __m256d left = _mm256_cvtepi32_pd(LoadQuad(in.left + p));
  const __m256d right = _mm256_cvtepi32_pd(LoadQuad(in.right + p));
  // Rejected: no valid lane, or a second best that the best does not beat
  // by the uniqueness ratio (the 64-bit comparison masks to 32 bits).
  const __m256i over = _mm256_castpd_si256(_mm256_cmp_pd(
      best, _mm256_mul_pd(_mm256_set1_pd(o.uniqueness), second), _CMP_GT_OQ));
  const __m128i over_ratio = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(
      over, _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7)));
  const __m128i no_second =
      _mm_cmpeq_epi32(LoadQuad(in.second + p), _mm_set1_epi32(0xFFFF));
  const __m128i rejected =
      _mm_or_si128(_mm_andnot_si128(LoadQuad(in.valid + p), _mm_set1_epi32(-1)),
                   _mm_andnot_si128(no_second, over_ratio));
  const __m256d rise = _mm256_sub_pd(_mm256_max_pd(left, right), best);
  __m256d d = _mm256_add_pd(_mm256_set1_pd(o.min_disparity),
                            _mm256_cvtepi32_pd(LoadQuad(in.k + p)));
  d = _mm256_add_pd(d,
                    _mm256_div_pd(_mm256_mul_pd(_mm256_set1_pd(0.5),
                                                _mm256_sub_pd(left, right)),
                                  _mm256_max_pd(rise, _mm256_set1_pd(1.0))));
  const __m128 value = _mm256_cvtpd_ps(d);
  _mm_storeu_ps(
      out, _mm_blendv_ps(value, _mm_set1_ps(NAN), _mm_castsi128_ps(rejected)));
}

// dst[0, count) = src[0, count), with streaming stores where dst is
// 32-byte aligned (no fence: see WtaRowAvx2).
template <class T>
SGM_AVX2 void StreamRow(const T* src, int count, T* dst) {
  constexpr int kLanes = 32 / sizeof(T);
  int x = 0;
  for (; x < count && reinterpret_cast<std::uintptr_t>(dst + x) % 32 != 0;
       ++x) {
    dst[x] = src[x];
  }
  for (; x + kLanes <= count; x += kLanes) {
    _mm256_stream_si256(
        reinterpret_cast<__m256i*>(dst + x),
        _mm256_loadu_si256(reinterpret_cast<const __m256i*>(src + x)));
  }
  for (; x < count; ++x) dst[x] = src[x];
}

// The right image's winners are kept reversed, at q = origin - xr, so that
// the lanes k of one left pixel map to consecutive q and update 16 at a
// time; a masked lane holds 0xFFFF and never updates.
//
// The pixels go in blocks of 16. A first pass takes each pixel's lanes
// vector by vector; the minima over the lanes, which a pixel at a time
// were three chains of horizontal minima and most of the time on small
// ranges, are then taken for 8 or 16 pixels at once (MinOfEach8/16).
//
// The row is decided in scratch and streamed into the map when complete:
// the map's lines are then never read for ownership. They often sit in the
// other core's cache, since the post-processing and the caller read and
// write the map in bands on both threads and the next call's map reuses
// that memory; stored one by one, on 2001 Venus (434 x 383) the winner took
// 4.0 ms of CPU a map after the post-processing instead of 2.8 ms without
// it; streamed, 2.8 ms either way (the whole matcher 8.7 -> 8.1 ms on 2
// threads).
SGM_AVX2 void WtaRowAvx2(const uint16_t* sum,
                         const WtaInput& o,
                         float* map_row,
                         uint8_t* map_confidence,
                         WtaScratch* scratch) {
  // 3 more: the last block's decision writes whole quads.
  scratch->row.resize(static_cast<std::size_t>(o.width) + 3);
  float* out = scratch->row.data();
  uint8_t* confidence = nullptr;
  if (map_confidence != nullptr) {
    scratch->row_confidence.resize(static_cast<std::size_t>(o.width));
    confidence = scratch->row_confidence.data();
  }
  constexpr int kBlock = 16;
  const int w = o.width, vectors = o.stride / 16;
  const int origin = w - 1 + std::max(0, -o.min_disparity);
  const std::size_t reversed =
      static_cast<std::size_t>(origin) +
      static_cast<std::size_t>(std::abs(o.min_disparity) + o.stride) + 16;
  scratch->best.assign(static_cast<std::size_t>(w), -1);
  scratch->right_cost.assign(reversed, 0xFFFF);
  scratch->right_lane.assign(reversed, -1);
  const __m256i ones = _mm256_set1_epi16(-1);
  const __m256i lane =
      _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  // A pixel whose right pixels all exist masks only the lanes past
  // num_disparities, in the vectors that have them.
  const __m256i last_lane =
      _mm256_set1_epi16(static_cast<int16_t>(o.num_disparities - 1));
  // Per pixel of the block and lane position, over the vectors: the
  // smallest value, the first disparity holding it (equal values: the
  // smallest disparity, as the scalar kernel takes it), and the second
  // smallest value (the smallest once one copy of the smallest is left
  // out), from which the best non-adjacent lane follows without a second
  // pass over the lanes.
  __m256i vmin[kBlock], vnext[kBlock], vbest_k[kBlock], key[2 * (kBlock / 2)];
  alignas(32) uint32_t winners[kBlock];
  alignas(32) uint16_t seconds[kBlock];
  // Lanes past the row's end hold an earlier block's values (or zeros):
  // decided into the row's padding, never streamed out.
  DecideInputs in{};
  for (int x0 = 0; x0 < w; x0 += kBlock) {
    for (int p = 0; p < kBlock; ++p) {
      const int x = x0 + p;
      const auto [k_lo, k_hi] = ValidLanes(std::min(x, w - 1), o);
      __m256i m = ones, next = ones, m_k = ones;
      if (x < w && k_lo < k_hi) {
        const uint16_t* s = sum + static_cast<std::size_t>(x) * o.stride;
        const bool all_valid = k_lo == 0 && k_hi == o.num_disparities;
        const __m256i lo = _mm256_set1_epi16(static_cast<int16_t>(k_lo));
        const __m256i hi_last =
            _mm256_set1_epi16(static_cast<int16_t>(k_hi - 1));
        // q of lane 0: origin - (x - min_disparity).
        const int q0 = origin - x + o.min_disparity;
        uint16_t* rc = scratch->right_cost.data() + q0;
        int16_t* rl = scratch->right_lane.data() + q0;
        for (std::ptrdiff_t i = 0; i < vectors; ++i) {
          const __m256i k = _mm256_add_epi16(lane, _mm256_set1_epi16(16 * i));
          __m256i v =
              _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s + 16 * i));
          if (!all_valid) {
            v = _mm256_or_si256(
                v,
                _mm256_or_si256(_mm256_cmpgt_epi16(lo, k),
                                _mm256_cmpgt_epi16(k, hi_last)));
          } else if (16 * (i + 1) > o.num_disparities) {
            v = _mm256_or_si256(v, _mm256_cmpgt_epi16(k, last_lane));
          }
          const __m256i smaller = _mm256_min_epu16(v, m);
          next = _mm256_min_epu16(next, _mm256_max_epu16(v, m));
          // Where the minimum did not change, the old disparity stays.
          m_k = _mm256_blendv_epi8(k, m_k, _mm256_cmpeq_epi16(smaller, m));
          m = smaller;
          auto* rcp = reinterpret_cast<__m256i*>(rc + 16 * i);
          auto* rlp = reinterpret_cast<__m256i*>(rl + 16 * i);
          const __m256i old = _mm256_loadu_si256(rcp);
          const __m256i least = _mm256_min_epu16(v, old);
          _mm256_storeu_si256(rcp, least);
          _mm256_storeu_si256(
              rlp,
              _mm256_blendv_epi8(
                  k, _mm256_loadu_si256(rlp), _mm256_cmpeq_epi16(least, old)));
        }
      }
      vmin[p] = m;
      vnext[p] = next;
      vbest_k[p] = m_k;
    }
    // Winner = the smallest (value, disparity) pair: value in the high 16
    // bits, disparity in the low ones. A lane position that never took a
    // value below 0xFFFF keeps disparity 0xFFFF: a pixel whose valid
    // costs are all saturated is searched for one by one below.
    for (int p = 0; p < kBlock; ++p) {
      key[p] = _mm256_min_epu32(_mm256_unpacklo_epi16(vbest_k[p], vmin[p]),
                                _mm256_unpackhi_epi16(vbest_k[p], vmin[p]));
    }
    _mm256_store_si256(reinterpret_cast<__m256i*>(winners), MinOfEach8(key));
    _mm256_store_si256(reinterpret_cast<__m256i*>(winners + 8),
                       MinOfEach8(key + 8));
    // The best non-adjacent lane: every lane position's smallest, where the
    // three positions of the lanes around the winner take the second
    // smallest instead when their own lane holds the smallest.
    __m256i around_min[kBlock];
    for (int p = 0; p < kBlock; ++p) {
      const int x = x0 + p;
      around_min[p] = ones;
      if (x >= w) continue;
      const auto [k_lo, k_hi] = ValidLanes(x, o);
      if (k_lo >= k_hi) continue;
      const uint16_t* s = sum + static_cast<std::size_t>(x) * o.stride;
      int k_best = winners[p] == 0xFFFFFFFFU
                       ? -1
                       : static_cast<int>(winners[p] & 0xFFFF);
      for (int k = k_lo; k < k_hi && k_best < 0; ++k) {
        if (s[k] == 0xFFFF) k_best = k;
      }
      winners[p] = static_cast<uint32_t>(k_best);
      // Lane position j holds k = first + ((j - first) & 15) of the three.
      const __m256i first = _mm256_set1_epi16(static_cast<int16_t>(k_best - 1));
      const __m256i offset = _mm256_and_si256(_mm256_sub_epi16(lane, first),
                                              _mm256_set1_epi16(15));
      const __m256i around = _mm256_cmpgt_epi16(_mm256_set1_epi16(3), offset);
      const __m256i k = _mm256_add_epi16(first, offset);
      const __m256i valid = _mm256_andnot_si256(
          _mm256_or_si256(
              _mm256_cmpgt_epi16(_mm256_set1_epi16(static_cast<int16_t>(k_lo)),
                                 k),
              _mm256_cmpgt_epi16(
                  k, _mm256_set1_epi16(static_cast<int16_t>(k_hi - 1)))),
          around);
      // Their costs, from one vector of lanes or two.
      const std::ptrdiff_t ia = std::max(k_best - 1, 0) / 16;
      const std::ptrdiff_t ib = std::min(k_best + 1, o.stride - 1) / 16;
      const __m256i own = _mm256_blendv_epi8(
          _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s + 16 * ia)),
          _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s + 16 * ib)),
          _mm256_cmpgt_epi16(
              k, _mm256_set1_epi16(static_cast<int16_t>(16 * ib - 1))));
      const __m256i left_out =
          _mm256_and_si256(valid, _mm256_cmpeq_epi16(own, vmin[p]));
      around_min[p] = _mm256_blendv_epi8(vmin[p], vnext[p], left_out);
    }
    _mm256_store_si256(reinterpret_cast<__m256i*>(seconds),
                       MinOfEach16(around_min));
    // Decide's inputs a pixel at a time; its arithmetic 4 pixels at a time
    // (DecideQuadAvx2).
    const int count = std::min(kBlock, w - x0);
    for (int p = 0; p < count; ++p) {
      const int x = x0 + p;
      const auto [k_lo, k_hi] = ValidLanes(x, o);
      const bool valid = k_lo < k_hi;
      const int k_best = valid ? static_cast<int>(winners[p]) : 0;
      if (valid) scratch->best[static_cast<std::size_t>(x)] = k_best;
      const uint16_t* s = sum + static_cast<std::size_t>(x) * o.stride;
      // The fit's neighbours exist (never where the pixel is not valid).
      const bool fit = o.subpixel && k_best - 1 >= k_lo && k_best + 1 < k_hi;
      in.k[p] = k_best;
      in.best[p] = s[k_best];
      in.left[p] = s[fit ? k_best - 1 : k_best];
      in.right[p] = s[fit ? k_best + 1 : k_best];
      in.second[p] = seconds[p];
      in.valid[p] = valid ? -1 : 0;
      if (confidence != nullptr) {
        confidence[x] = Confidence(in.best[p], in.second[p]);
      }
    }
    for (int p = 0; p < count; p += 4) DecideQuadAvx2(in, p, o, out + x0 + p);
  }
  LeftRightCheck(o, scratch->best, out, [&](int xr) {
    return static_cast<int>(
        scratch->right_lane[static_cast<std::size_t>(origin - xr)]);
  });
  StreamRow(out, w, map_row);
  if (confidence != nullptr) {
    ZeroConfidenceWhereNan(out, w, confidence);
    StreamRow(confidence, w, map_confidence);
  }
  _mm_sfence();  // the streamed rows before anyone reads them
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

void FastCensus(const cv::Mat& gray,
                int width,
                int height,
                bool simd,
                int threads,
                cv::Mat* census) {
  STEREOCELL_CHECK(gray.type() == CV_8UC1);
  cv::Mat padded;
  cv::copyMakeBorder(gray,
                     padded,
                     height / 2,
                     height / 2,
                     width / 2,
                     width / 2,
                     cv::BORDER_REPLICATE);
  census->create(gray.size(), CV_64F);
  cv::Mat& out = *census;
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
}

void Sweep(const SweepInput& input,
           bool forward,
           bool simd,
           const RowSink& sink,
           SweepScratch* scratch) {
  STEREOCELL_CHECK(input.stride % 16 == 0 &&
                   input.stride >= input.num_disparities);
  const std::size_t lanes =
      static_cast<std::size_t>(input.width) * input.stride;
  const int row_paths = input.diagonals ? 3 : 1;
  // assign() keeps the capacity of earlier calls: no fresh pages.
  std::vector<uint16_t>& sum = scratch->sum;
  sum.resize(lanes);
  SweepBuffers b;
  b.sum = sum.data();
  // Reversed right row j = w - 1 - xr + offset for every lane's xr, with
  // zeros where xr is outside the image and room for a 32-lane overrun.
  b.plane_offset = static_cast<std::size_t>(std::abs(input.min_disparity)) + 32;
  b.plane_size = static_cast<std::size_t>(input.width) +
                 2 * static_cast<std::size_t>(input.stride) +
                 2 * static_cast<std::size_t>(std::abs(input.min_disparity)) +
                 96;
  scratch->planes.assign(b.plane_size * 8, 0);
  b.planes = scratch->planes.data();
#ifdef STEREOCELL_SGM_X86
  b.bitalg = simd && CpuHasBitalg();
#endif
  // One path buffer: a leading guard, then W + 2 blocks (x = -1 .. W); the
  // row paths' buffers (two a path) start as zeros with guards 0xFF.., the
  // row-path pair after them stays 0xFF..; apart, the zero block and the
  // mins (W + 2 a buffer, zeros).
  auto paths = [&](auto* pb,
                   std::size_t lanes_used,
                   std::size_t guard,
                   auto* storage,
                   auto* zero,
                   auto* mins) {
    pb->block = lanes_used + guard;
    const std::size_t blocks = static_cast<std::size_t>(input.width) + 2;
    const std::size_t path_lanes = guard + pb->block * blocks;
    using Lane = typename std::decay_t<decltype(*storage)>::value_type;
    storage->assign(path_lanes * (2 * row_paths + 2), static_cast<Lane>(~0u));
    for (std::size_t k = 0; k < 2 * static_cast<std::size_t>(row_paths); ++k) {
      for (std::size_t x = 0; x < blocks; ++x) {
        Lane* at = storage->data() + path_lanes * k + guard + pb->block * x;
        std::fill(at, at + lanes_used, Lane{0});
      }
    }
    zero->assign(pb->block * 2, 0);
    mins->assign(blocks * 2 * static_cast<std::size_t>(row_paths), 0);
    auto buffer = [&](int k) {
      return storage->data() + path_lanes * k + guard + pb->block;
    };
    for (int j = 0; j < row_paths; ++j) {
      pb->prev[j] = buffer(2 * j);
      pb->cur[j] = buffer(2 * j + 1);
      pb->min_prev[j] = mins->data() + blocks * 2 * j + 1;
      pb->min_cur[j] = pb->min_prev[j] + blocks;
    }
    pb->horizontal[0] = buffer(2 * row_paths);
    pb->horizontal[1] = buffer(2 * row_paths + 1);
    pb->zero = zero->data() + guard;
  };
  [[maybe_unused]] const bool avx2 = simd && CpuHasAvx2();
#ifdef STEREOCELL_SGM_X86
  const uint16_t largest_p2 = *std::max_element(
      input.p2_by_intensity_step, input.p2_by_intensity_step + 256);
  if (avx2 && 2 * (kOutside + largest_p2) < 256) {
    PathBuffers<uint8_t> pb;
    paths(&pb,
          static_cast<std::size_t>(PathLanes8(input.num_disparities)),
          32,
          &scratch->paths8,
          &scratch->zero8,
          &scratch->mins8);
    switch (PathLanes8(input.num_disparities) / 32) {
      case 1:
        SweepRowsAvx2<uint8_t, 1>(input, forward, b, pb, sink);
        break;
      case 2:
        SweepRowsAvx2<uint8_t, 2>(input, forward, b, pb, sink);
        break;
      case 3:
        SweepRowsAvx2<uint8_t, 3>(input, forward, b, pb, sink);
        break;
      default:
        SweepRowsAvx2<uint8_t, 0>(input, forward, b, pb, sink);
    }
    return;
  }
#endif
  PathBuffers<uint16_t> pb;
  paths(&pb,
        static_cast<std::size_t>(input.stride),
        16,
        &scratch->paths,
        &scratch->zero,
        &scratch->mins);
#ifdef STEREOCELL_SGM_X86
  if (avx2) {
    SweepRowsAvx2<uint16_t, 0>(input, forward, b, pb, sink);
    return;
  }
#endif
  SweepRowsGeneric<uint16_t, 0>(input, forward, b, pb, sink);
}

void WinnerTakesAllRow(const uint16_t* sum,
                       const WtaInput& input,
                       bool simd,
                       float* out,
                       uint8_t* confidence) {
  thread_local WtaScratch scratch;
#ifdef STEREOCELL_SGM_X86
  if (simd && CpuHasAvx2() && input.stride % 16 == 0) {
    WtaRowAvx2(sum, input, out, confidence, &scratch);
    return;
  }
#endif
  WtaRowGeneric(sum, input, out, confidence, &scratch);
  if (confidence != nullptr) {
    ZeroConfidenceWhereNan(out, input.width, confidence);
  }
}

}  // namespace stereocell::stereo::sgm_internal

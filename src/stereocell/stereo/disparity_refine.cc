#include "stereocell/stereo/disparity_refine.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"
#include "stereocell/core/parallel.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace stereocell::stereo {

bool DisparityRefineOptions::Check(std::string* error) const {
  if (median_size != 0 && median_size != 3 && median_size != 5) {
    return ViolatedConstraint(error,
                              "DisparityRefineOptions",
                              "median_size",
                              median_size,
                              "median_size == 0, 3 or 5");
  }
  if (fill_max_ray_px < -1) {
    return ViolatedConstraint(error,
                              "DisparityRefineOptions",
                              "fill_max_ray_px",
                              fill_max_ray_px,
                              "fill_max_ray_px >= -1 (0 = no limit, -1 = the "
                              "number of disparities searched)");
  }
  if (threads < 0) {
    return ViolatedConstraint(error,
                              "DisparityRefineOptions",
                              "threads",
                              threads,
                              "threads >= 0 (0 = all cores)");
  }
  if (fill_method != FillMethod::kScanline &&
      fill_method != FillMethod::kEightDirections) {
    return ViolatedConstraint(error,
                              "DisparityRefineOptions",
                              "fill_method",
                              static_cast<int>(fill_method),
                              "fill_method is kScanline or kEightDirections");
  }
  return true;
}

namespace {

// Calls f(a, end, left, right) for each maximal run [a, end) of NaN in
// row[0, w), with the valid values at its ends (NaN at the row's borders).
template <class F>
void ForEachHoleRun(const float* row, int w, F f) {
  for (int x = 0; x < w;) {
    if (!std::isnan(row[x])) {
      ++x;
      continue;
    }
    const int a = x;
    while (x < w && std::isnan(row[x])) ++x;
    f(a, x, a > 0 ? row[a - 1] : NAN, x < w ? row[x] : NAN);
  }
}

}  // namespace

cv::Mat FillDisparityHoles(const cv::Mat& disparity) {
  STEREOCELL_CHECK(disparity.type() == CV_32FC1);
  cv::Mat out = disparity.clone();
  const int w = out.cols, h = out.rows;
  std::vector<char> row_filled(static_cast<std::size_t>(h), 0);
  for (int y = 0; y < h; ++y) {
    float* d = out.ptr<float>(y);
    bool any_valid = w > 0;  // until a run covers the whole row
    ForEachHoleRun(d, w, [&](int a, int end, float left, float right) {
      any_valid = a > 0 || end < w;
      float v;
      if (std::isnan(left)) {
        v = right;
      } else if (std::isnan(right)) {
        v = left;
      } else {
        v = std::min(left, right);
      }
      std::fill(d + a, d + end, v);
    });
    row_filled[static_cast<std::size_t>(y)] = any_valid ? 1 : 0;
  }
  // Rows without a valid pixel: the smaller of the nearest filled rows.
  std::vector<int> above(static_cast<std::size_t>(h), -1),
      below(static_cast<std::size_t>(h), -1);
  for (int y = 0, last = -1; y < h; ++y) {
    if (row_filled[static_cast<std::size_t>(y)]) last = y;
    above[static_cast<std::size_t>(y)] = last;
  }
  for (int y = h - 1, last = -1; y >= 0; --y) {
    if (row_filled[static_cast<std::size_t>(y)]) last = y;
    below[static_cast<std::size_t>(y)] = last;
  }
  for (int y = 0; y < h; ++y) {
    if (row_filled[static_cast<std::size_t>(y)]) continue;
    const int ya = above[static_cast<std::size_t>(y)],
              yb = below[static_cast<std::size_t>(y)];
    if (ya < 0 && yb < 0) break;  // no valid pixel anywhere
    float* d = out.ptr<float>(y);
    const float* da = ya >= 0 ? out.ptr<float>(ya) : nullptr;
    const float* db = yb >= 0 ? out.ptr<float>(yb) : nullptr;
    for (int x = 0; x < w; ++x) {
      d[x] = da == nullptr   ? db[x]
             : db == nullptr ? da[x]
                             : std::min(da[x], db[x]);
    }
  }
  return out;
}

namespace {

// The two smallest of the candidates offered so far, with multiplicity.
struct TwoLowest {
  float lowest = NAN, second = NAN;
  void Offer(float v) {
    if (std::isnan(v)) return;
    if (std::isnan(lowest) || v < lowest) {
      second = lowest;
      lowest = v;
    } else if (std::isnan(second) || v < second) {
      second = v;
    }
  }
  float SecondOrOnly() const { return std::isnan(second) ? lowest : second; }
};

// The rays of one row that start at (x, y) and go back towards the
// previous row at offset dx: where src is valid the ray ends here (age 0),
// else it carries the previous row's ray at x + dx one step older (a ray
// leaving the image offers nothing). Branch-free over the inner columns, so
// that the compiler vectorises it: the whole fill took 16 ms on a 718 x 496
// map with 15 % holes, 4x the median's time, with a branch per pixel.
void AdvanceRay(const float* __restrict src,
                const float* __restrict prev,
                const int* __restrict prev_age,
                int dx,
                int w,
                int limit,
                float* __restrict ray,
                int* __restrict age) {
  const int x0 = std::max(0, -dx), x1 = std::min(w, w - dx);
  for (int x : {0, w - 1}) {  // the columns whose ray leaves the image
    if (x >= x0 && x < x1) continue;
    ray[x] = src[x];  // NaN: no valid pixel on this ray
    age[x] = 0;
  }
  // NaN tested on the bits: a float comparison would keep the branch.
  for (int x = x0; x < x1; ++x) {
    const auto v = std::bit_cast<uint32_t>(src[x]);
    const auto pv = std::bit_cast<uint32_t>(prev[x + dx]);
    const int a = std::min(prev_age[x + dx], limit) + 1;
    const uint32_t valid =
        0u - static_cast<uint32_t>((v & 0x7FFFFFFFu) <= 0x7F800000u);
    ray[x] = std::bit_cast<float>((v & valid) | (pv & ~valid));
    age[x] = static_cast<int>(static_cast<uint32_t>(a) & ~valid);
  }
}

// One vertical pass over the rows (down when dy = 1, up when dy = -1):
// ray[j][x] is the first valid pixel at (x, y) - t * (dx_j, dy), t >= 0,
// for dx_j = 0, 1, -1, kept for the previous row only, with t in age[j][x];
// every hole offers the three rays, plus the two along its row when
// `with_rows`, that end within max_ray steps (0: any), to its entry of
// `best`: the holes in row-major order, row y's from first_hole[y].
void OfferRays(const cv::Mat& d,
               int dy,
               bool with_rows,
               int max_ray,
               const std::vector<std::size_t>& first_hole,
               TwoLowest* best) {
  const int w = d.cols, h = d.rows;
  const auto wz = static_cast<std::size_t>(w);
  const int limit = max_ray > 0 ? max_ray : std::numeric_limits<int>::max();
  std::vector<float> prev(3 * wz, NAN), cur(3 * wz);
  std::vector<int> prev_age(3 * wz, 0), cur_age(3 * wz);
  for (int i = 0; i < h; ++i) {
    const int y = dy > 0 ? i : h - 1 - i;
    const float* src = d.ptr<float>(y);
    TwoLowest* hole = best + first_hole[static_cast<std::size_t>(y)];
    for (int j = 0; j < 3; ++j) {
      const int dx = j == 0 ? 0 : j == 1 ? -1 : 1;  // previous-row offset
      AdvanceRay(src,
                 prev.data() + j * wz,
                 prev_age.data() + j * wz,
                 dx,
                 w,
                 limit,
                 cur.data() + j * wz,
                 cur_age.data() + j * wz);
    }
    std::swap(prev, cur);
    std::swap(prev_age, cur_age);
    // prev now holds this row's rays; those along the row end at each run
    // of holes' ends.
    ForEachHoleRun(src, w, [&](int a, int end, float left, float right) {
      for (int k = a; k < end; ++k) {
        TwoLowest& t = *hole++ = TwoLowest{};
        for (int j = 0; j < 3; ++j) {
          if (prev_age[j * wz + k] <= limit) t.Offer(prev[j * wz + k]);
        }
        if (with_rows) {
          if (k - a + 1 <= limit) t.Offer(left);
          if (end - k <= limit) t.Offer(right);
        }
      }
    });
  }
}

}  // namespace

cv::Mat FillDisparityHolesEightDirections(const cv::Mat& disparity,
                                          int max_ray_px,
                                          int threads) {
  STEREOCELL_CHECK(max_ray_px >= 0);
  STEREOCELL_CHECK(disparity.type() == CV_32FC1);
  const int w = disparity.cols, h = disparity.rows;
  if (cv::checkRange(disparity)) return disparity.clone();  // no hole
  // Two passes with one row of rays each (down: rays from above and along
  // the row; up: rays from below), each hole keeping the two smallest
  // candidates. On a 718 x 496 map with 12 % holes this takes about a
  // third of the time of eight full-image ray maps.
  // The two passes run in parallel, each keeping its own two smallest, in
  // one entry a hole (row-major): entries a pixel had made the final
  // combination wait on the cache (Venus, 6 % holes: the fill 1.1 -> 0.7
  // ms, BENCHMARKS.md).
  std::vector<std::size_t> first_hole(static_cast<std::size_t>(h) + 1, 0);
  for (int y = 0; y < h; ++y) {
    const float* d = disparity.ptr<float>(y);
    std::size_t holes = 0;
    for (int x = 0; x < w; ++x) holes += std::isnan(d[x]) ? 1 : 0;
    first_hole[static_cast<std::size_t>(y) + 1] =
        first_hole[static_cast<std::size_t>(y)] + holes;
  }
  const std::size_t holes = first_hole.back();
  const auto down = std::make_unique_for_overwrite<TwoLowest[]>(holes);
  const auto up = std::make_unique_for_overwrite<TwoLowest[]>(holes);
  ParallelFor(
      2,
      [&](std::size_t i) {
        if (i == 0) {
          OfferRays(disparity, 1, true, max_ray_px, first_hole, down.get());
        } else {
          OfferRays(disparity, -1, false, max_ray_px, first_hole, up.get());
        }
      },
      threads);
  cv::Mat out = disparity.clone();
  for (int y = 0; y < h; ++y) {
    float* dst = out.ptr<float>(y);
    std::size_t hole = first_hole[static_cast<std::size_t>(y)];
    ForEachHoleRun(dst, w, [&](int a, int end, float, float) {
      for (int x = a; x < end; ++x, ++hole) {
        TwoLowest t = down[hole];
        t.Offer(up[hole].lowest);
        t.Offer(up[hole].second);
        dst[x] = t.SecondOrOnly();
      }
    });
  }
  return max_ray_px > 0 ? out : FillDisparityHoles(out);
}

namespace {

// The median of the k values v[0, k) (none NaN, 1 <= k <= 25; v holds 28
// floats, those past k +inf): the value of rank k / 2, or the mean of the
// values of ranks k / 2 - 1 and k / 2 when k is even, as a sort gives them.
// A value's rank is how many are smaller, or equal and earlier, which
// makes the ranks 0 .. k - 1 whatever the ties; they are counted four
// values to an instruction, with no branch on the values.
// It serves every window that is not whole: clipped at the border, or
// holding NaN. Against std::nth_element per window, which branches on
// every comparison:
// the 5 x 5 median of a filled 2001 Venus map (434 x 383, 3,300 clipped
// border windows) 1.70 -> 1.30 ms on one thread, 0.88 -> 0.70 on two
// (OpenCV's medianBlur of the whole map alone: 0.76 ms).
float MedianOfWindow(const float* v, int k) {
  const int mid = k / 2;
  float upper = 0, lower = 0;
  for (int i = 0; i < k; ++i) {
    int rank = 0;
#if defined(__SSE2__)
    const __m128 vi = _mm_set1_ps(v[i]);
    __m128i count = _mm_setzero_si128();
    for (int j = 0; j < 28; j += 4) {
      const __m128 vj = _mm_loadu_ps(v + j);
      // Lanes j .. j + 3 that come before i.
      const __m128i earlier = _mm_cmplt_epi32(
          _mm_setr_epi32(j, j + 1, j + 2, j + 3), _mm_set1_epi32(i));
      const __m128i before = _mm_or_si128(
          _mm_castps_si128(_mm_cmplt_ps(vj, vi)),
          _mm_and_si128(_mm_castps_si128(_mm_cmpeq_ps(vj, vi)), earlier));
      count = _mm_sub_epi32(count, before);  // a true lane is -1
    }
    count = _mm_add_epi32(count, _mm_shuffle_epi32(count, 0x4E));
    count = _mm_add_epi32(count, _mm_shuffle_epi32(count, 0xB1));
    rank = _mm_cvtsi128_si32(count);
#else
    for (int j = 0; j < k; ++j) {
      rank += static_cast<int>(v[j] < v[i] || (v[j] == v[i] && j < i));
    }
#endif
    upper = rank == mid ? v[i] : upper;
    lower = rank == mid - 1 ? v[i] : lower;
  }
  return k % 2 == 1 ? upper : 0.5f * (lower + upper);
}

// The median of MedianFilterDisparity over image rows [y0, y1) into out.
void MedianRows(
    const cv::Mat& disparity, int size, int y0, int y1, cv::Mat* out) {
  const int w = disparity.cols, h = disparity.rows, r = size / 2;
  // Where the whole window is inside the image and valid, the median of
  // all size^2 values is OpenCV's medianBlur (a vectorised sorting
  // network: on a filled 718 x 496 map about 40x faster than the per-pixel
  // selection below, which handles the rest), run on the band's rows and r
  // more on either side, a copy of its own, so that no window reaches past
  // it.
  const int a = std::max(0, y0 - r), b = std::min(h, y1 + r);
  cv::Mat full_window;  // empty: every window is whole (no NaN)
  cv::Mat fast;
  if (w > 2 * r && b - a > 2 * r) {
    cv::Mat band = disparity.rowRange(a, b).clone();
    if (cv::checkRange(band)) {
      cv::medianBlur(band, fast, size);
    } else {
      const cv::Mat valid = band == band;  // false at NaN
      cv::erode(valid,
                full_window,
                cv::Mat(),
                cv::Point(-1, -1),
                r,
                cv::BORDER_CONSTANT,
                cv::Scalar(0));
      band.setTo(0, ~valid);  // medianBlur's network must not see NaN
      cv::medianBlur(band, fast, size);
    }
  }
  // The whole windows at once (a masked copy); then the rest one by one.
  const int inner0 = std::max(y0, r), inner1 = std::min(y1, h - r);
  if (!fast.empty() && inner1 > inner0) {
    const cv::Rect inner(r, inner0, w - 2 * r, inner1 - inner0);
    const cv::Rect in_band = inner - cv::Point(0, a);
    if (full_window.empty()) {
      fast(in_band).copyTo((*out)(inner));
    } else {
      fast(in_band).copyTo((*out)(inner), full_window(in_band));
    }
  }
  float window[28];
  for (int y = y0; y < y1; ++y) {
    const float* src = disparity.ptr<float>(y);
    const uchar* whole = full_window.empty() ? nullptr : full_window.ptr(y - a);
    const bool inner_row = !fast.empty() && y >= r && y < h - r;
    float* dst = out->ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      if (inner_row && x >= r && x < w - r &&
          (whole == nullptr || whole[x] != 0)) {
        if (whole == nullptr) x = w - r - 1;  // the inner part is done
        continue;
      }
      if (std::isnan(src[x])) continue;
      int k = 0;
      for (int yy = std::max(0, y - r); yy <= std::min(h - 1, y + r); ++yy) {
        const float* s = disparity.ptr<float>(yy);
        for (int xx = std::max(0, x - r); xx <= std::min(w - 1, x + r); ++xx) {
          window[k] = s[xx];
          k += static_cast<int>(!std::isnan(s[xx]));
        }
      }
      std::fill(
          window + k, window + 28, std::numeric_limits<float>::infinity());
      dst[x] = MedianOfWindow(window, k);
    }
  }
}

}  // namespace

cv::Mat MedianFilterDisparity(const cv::Mat& disparity, int size, int threads) {
  STEREOCELL_CHECK(disparity.type() == CV_32FC1);
  STEREOCELL_CHECK(size == 3 || size == 5);
  const int h = disparity.rows;
  cv::Mat out(disparity.size(), CV_32F, cv::Scalar(NAN));
  // In horizontal bands, one a thread (OpenCV's medianBlur runs on one):
  // on a 718 x 496 map, 1.7 ms on 2 threads for 3.1 on one.
  const int bands =
      std::clamp(h / 64, 1, threads > 0 ? threads : DefaultThreadCount());
  ParallelFor(
      static_cast<std::size_t>(bands),
      [&](std::size_t i) {
        const auto band = static_cast<int>(i);
        MedianRows(disparity,
                   size,
                   static_cast<int>(int64_t{h} * band / bands),
                   static_cast<int>(int64_t{h} * (band + 1) / bands),
                   &out);
      },
      threads);
  return out;
}

cv::Mat RefineDisparity(const cv::Mat& disparity,
                        const DisparityRefineOptions& options) {
  CheckOptionsOrThrow(options);
  STEREOCELL_CHECK(disparity.type() == CV_32FC1);
  cv::Mat out = disparity;
  if (options.fill_holes) {
    out = options.fill_method == FillMethod::kScanline
              ? FillDisparityHoles(out)
              : FillDisparityHolesEightDirections(
                    out, std::max(0, options.fill_max_ray_px), options.threads);
  }
  if (options.median_size > 0) {
    out = MedianFilterDisparity(out, options.median_size, options.threads);
  }
  return out.data == disparity.data ? out.clone() : out;
}

}  // namespace stereocell::stereo

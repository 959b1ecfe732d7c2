#include "stereocell/stereo/sgm.h"

#include "stereocell/core/error.h"
#include "stereocell/core/process_memory.h"
#include "stereocell/stereo/sgm_kernels.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <bit>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

namespace stereocell::stereo {
namespace {

cv::Mat RandomGray(int w, int h, uint64_t seed) {
  cv::Mat m(h, w, CV_8U);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

// Census written directly from its definition, with a different loop
// structure: collect the window, then compare.
uint64_t NaiveCensus(const cv::Mat& g, int x, int y, int w, int h) {
  std::vector<int> window;
  for (int dy = -h / 2; dy <= h / 2; ++dy)
    for (int dx = -w / 2; dx <= w / 2; ++dx) {
      if (dx == 0 && dy == 0) continue;
      const int yy = std::min(std::max(y + dy, 0), g.rows - 1);
      const int xx = std::min(std::max(x + dx, 0), g.cols - 1);
      window.push_back(g.at<uchar>(yy, xx));
    }
  uint64_t bits = 0;
  for (int v : window) bits = bits * 2 + (v < g.at<uchar>(y, x) ? 1 : 0);
  return bits;
}

TEST(Sgm, CensusEqualsItsDefinitionOnOddSizes) {
  const cv::Mat g = RandomGray(37, 23, 1);
  const cv::Mat c = CensusTransform(g, 9, 7);
  for (int y = 0; y < g.rows; ++y)
    for (int x = 0; x < g.cols; ++x)
      ASSERT_EQ(c.ptr<uint64_t>(y)[x], NaiveCensus(g, x, y, 9, 7))
          << x << "," << y;
}

// The SGM recursion over one whole path direction, from its definition:
// L(p, d) = C(p, d) + min(L(q, d), L(q, d +- 1) + P1, min_k L(q, k) + P2')
//           - min_k L(q, k), with q = p - r, and L = C where q is outside.
std::vector<int> NaiveAggregate(const std::vector<int>& cost,
                                const cv::Mat& g,
                                int n,
                                const SgmOptions& o) {
  const int w = g.cols, h = g.rows;
  auto at = [&](int x, int y, int d) {
    return (static_cast<std::size_t>(y) * w + x) * n + d;
  };
  std::vector<int> sum(cost.size(), 0);
  const int dirs[8][2] = {
      {1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {-1, 1}, {1, -1}, {-1, -1}};
  for (int p = 0; p < o.paths; ++p) {
    const int dx = dirs[p][0], dy = dirs[p][1];
    std::vector<int> l(cost.size(), -1);
    // Visit in an order where q is always done before p: repeat sweeps
    // until every value is set (simple, order-independent).
    bool changed = true;
    while (changed) {
      changed = false;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          if (l[at(x, y, 0)] >= 0) continue;
          const int qx = x - dx, qy = y - dy;
          const bool inside = qx >= 0 && qx < w && qy >= 0 && qy < h;
          if (inside && l[at(qx, qy, 0)] < 0) continue;  // not ready
          for (int d = 0; d < n; ++d) {
            if (!inside) {
              l[at(x, y, d)] = cost[at(x, y, d)];
              continue;
            }
            int m = 1 << 30;
            for (int k = 0; k < n; ++k) m = std::min(m, l[at(qx, qy, k)]);
            int p2 = o.p2;
            if (o.p2_intensity_scale > 0) {
              const int di = std::abs(g.at<uchar>(y, x) - g.at<uchar>(qy, qx));
              p2 = std::max(
                  o.p1 + 1,
                  o.p2 * o.p2_intensity_scale / (o.p2_intensity_scale + di));
            }
            int best = l[at(qx, qy, d)];
            if (d > 0) best = std::min(best, l[at(qx, qy, d - 1)] + o.p1);
            if (d + 1 < n) best = std::min(best, l[at(qx, qy, d + 1)] + o.p1);
            best = std::min(best, m + p2);
            l[at(x, y, d)] = cost[at(x, y, d)] + best - m;
          }
          changed = true;
        }
    }
    for (std::size_t i = 0; i < sum.size(); ++i) sum[i] += l[i];
  }
  return sum;
}

TEST(Sgm, AggregationEqualsTheRecursionOnOddSizes) {
  for (int paths : {4, 8}) {
    const cv::Mat left = RandomGray(31, 17, 2), right = RandomGray(31, 17, 3);
    SgmOptions o;
    o.paths = paths;
    o.range = {0, 12};
    const cv::Mat cost = CostVolume(
        CensusTransform(left, 9, 7), CensusTransform(right, 9, 7), o.range);
    std::vector<int> cost_int(cost.total());
    for (int i = 0; i < cost.rows; ++i)
      for (int k = 0; k < cost.cols; ++k)
        cost_int[static_cast<std::size_t>(i) * cost.cols + k] =
            cost.at<uchar>(i, k);
    const std::vector<int> naive = NaiveAggregate(cost_int, left, 12, o);
    const cv::Mat sum = AggregateCosts(cost, left, o);
    for (int i = 0; i < sum.rows; ++i)
      for (int k = 0; k < sum.cols; ++k)
        ASSERT_EQ(sum.at<uint16_t>(i, k),
                  naive[static_cast<std::size_t>(i) * sum.cols + k])
            << "paths " << paths << " pixel " << i << " d " << k;
  }
}

// A right image that is the left shifted by a smooth, varying disparity,
// with noise: a pair that gives the matcher real structure to find.
std::pair<cv::Mat, cv::Mat> ShiftedPair(int w, int h, uint64_t seed) {
  cv::Mat base = RandomGray(w + 40, h, seed);
  cv::GaussianBlur(base, base, cv::Size(3, 3), 0.8);
  cv::Mat left = base(cv::Rect(20, 0, w, h)).clone(), right(h, w, CV_8U);
  cv::RNG rng(seed + 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int d = 4 + (x * 7 / w) + (y * 5 / h);
      const int v = base.at<uchar>(y, 20 + x + d) + rng.uniform(-3, 4);
      right.at<uchar>(y, x) = cv::saturate_cast<uchar>(v);
    }
  return {left, right};
}

TEST(SgmFast, CensusEqualsTheReferenceOnOddSizes) {
  const cv::Mat g = RandomGray(631, 479, 11);
  for (bool simd : {false, true}) {
    for (auto [cw, ch] : {std::pair{9, 7}, std::pair{5, 5}, std::pair{7, 9}}) {
      cv::Mat fast;
      sgm_internal::FastCensus(g, cw, ch, simd, 2, &fast);
      const cv::Mat reference = CensusTransform(g, cw, ch);
      ASSERT_EQ(cv::norm(fast != reference, cv::NORM_L1), 0)
          << "simd " << simd << " window " << cw << "x" << ch;
    }
  }
}

// P2 60: the AVX2 sweep keeps its path values in 8 bits (64 + P2 < 128);
// P2 100: in 16 bits. The 8-bit sweep has a kernel for paths of 1, 2 and 3
// vectors of 32 lanes, and one for any count (n 100: 4).
TEST(SgmFast, AggregationEqualsTheReferenceOnOddSizes) {
  const auto [left, right] = ShiftedPair(131, 67, 12);
  for (int p2 : {60, 100})
    for (int paths : {4, 8})
      for (int n : {13, 32, 37, 70, 100})
        for (int min_d : {0, 3})
          for (bool simd : {false, true})
            for (int threads : {1, 2}) {
              SgmOptions o;
              o.p2 = p2;
              o.paths = paths;
              o.range = {min_d, n};
              o.use_simd = simd;
              o.threads = threads;
              const cv::Mat cl = CensusTransform(left, 9, 7);
              const cv::Mat cr = CensusTransform(right, 9, 7);
              const cv::Mat reference =
                  AggregateCosts(CostVolume(cl, cr, o.range), left, o);
              const cv::Mat fast = AggregateCensusFast(cl, cr, left, o);
              ASSERT_EQ(cv::norm(fast != reference, cv::NORM_L1), 0)
                  << "p2 " << p2 << " paths " << paths << " n " << n << " min "
                  << min_d << " simd " << simd << " threads " << threads;
            }
  // The P2 adaptation's scale sets how many of its 16 groups of 16
  // intensity steps the AVX2 lookup needs: 0 none (constant P2), 16 (the
  // default, above) five, 200 all of them.
  for (int scale : {0, 200})
    for (bool simd : {false, true}) {
      SgmOptions o;
      o.p2_intensity_scale = scale;
      o.range = {0, 37};
      o.use_simd = simd;
      const cv::Mat cl = CensusTransform(left, 9, 7);
      const cv::Mat cr = CensusTransform(right, 9, 7);
      const cv::Mat reference =
          AggregateCosts(CostVolume(cl, cr, o.range), left, o);
      ASSERT_EQ(cv::norm(AggregateCensusFast(cl, cr, left, o) != reference,
                         cv::NORM_L1),
                0)
          << "scale " << scale << " simd " << simd;
    }
}

// Bitwise equal maps, NaN in the same places.
void ExpectSameDisparity(const cv::Mat& a, const cv::Mat& b) {
  ASSERT_EQ(a.size(), b.size());
  int differ = 0;
  for (int y = 0; y < a.rows; ++y)
    for (int x = 0; x < a.cols; ++x) {
      const float u = a.at<float>(y, x), v = b.at<float>(y, x);
      if (!(std::isnan(u) && std::isnan(v)) && u != v) ++differ;
    }
  EXPECT_EQ(differ, 0);
}

// The AVX2 winner against the portable one on random rows of sums: small
// values (many ties), values up to the 16-bit limit (saturated lanes), odd
// widths and ranges with and without a minimum disparity; winners,
// uniqueness, sub-pixel values (or whole ones: top 400, uniqueness 0.9),
// left-right check and confidence alike.
TEST(SgmFast, WinnerTakesAllEqualsThePortableOneOnRandomSums) {
  if (!sgm_internal::CpuHasAvx2()) GTEST_SKIP() << "no AVX2 on this CPU";
  cv::RNG rng(7);
  int rows = 0;
  for (int n : {1, 5, 16, 37, 64, 100})
    for (int min_d : {0, 4, -3})
      for (int top : {8, 400, 0xFFFF})
        for (double uniqueness : {1.0, 0.9}) {
          const bool subpixel = top != 400 || uniqueness == 1.0;
          sgm_internal::WtaInput in;
          in.subpixel = subpixel;
          in.width = 53 + n;
          in.min_disparity = min_d;
          in.num_disparities = n;
          in.stride = sgm_internal::PaddedStride(n);
          in.uniqueness = uniqueness;
          in.lr_max_diff = n % 2 == 0 ? 1 : -1;
          std::vector<uint16_t> sum(static_cast<std::size_t>(in.width) *
                                    in.stride);
          for (auto& v : sum) {
            v = static_cast<uint16_t>(rng.uniform(0, top + 1));
            if (top == 0xFFFF && rng.uniform(0, 4) == 0) v = 0xFFFF;
          }
          std::vector<float> fast(in.width), portable(in.width);
          std::vector<uint8_t> fast_c(in.width), portable_c(in.width);
          sgm_internal::WinnerTakesAllRow(
              sum.data(), in, true, fast.data(), fast_c.data());
          sgm_internal::WinnerTakesAllRow(
              sum.data(), in, false, portable.data(), portable_c.data());
          for (int x = 0; x < in.width; ++x) {
            const float a = fast[x], b = portable[x];
            ASSERT_TRUE((std::isnan(a) && std::isnan(b)) || a == b)
                << "n " << n << " min " << min_d << " top " << top << " x " << x
                << ": " << a << " against " << b;
            ASSERT_EQ(fast_c[x], portable_c[x]) << "n " << n << " x " << x;
          }
          ++rows;
        }
  EXPECT_EQ(rows, 6 * 3 * 3 * 2);
}

TEST(SgmFast, DisparityEqualsTheReferenceOn631x479) {
  const auto [left, right] = ShiftedPair(631, 479, 13);
  for (const DisparityRange range : {DisparityRange{0, 48}, {3, 45}}) {
    SgmOptions o;
    o.range = range;
    const cv::Mat reference = ComputeSgmReference(o, left, right);
    for (bool simd : {false, true})
      for (int threads : {1, 2}) {
        o.use_simd = simd;
        o.threads = threads;
        SCOPED_TRACE(testing::Message()
                     << "range " << range.min_disparity << "+"
                     << range.num_disparities << " simd " << simd << " threads "
                     << threads);
        ExpectSameDisparity(ComputeSgm(o, left, right), reference);
      }
  }
}

TEST(SgmFast, RecoversTheShiftOfASyntheticPair) {
  const auto [left, right] = ShiftedPair(631, 479, 14);
  SgmOptions o;
  o.range = {0, 32};
  const cv::Mat d = ComputeSgm(o, left, right);
  int good = 0, total = 0;
  for (int y = 10; y < left.rows - 10; ++y)
    for (int x = 40; x < left.cols - 10; ++x) {
      const int truth = 4 + (x * 7 / left.cols) + (y * 5 / left.rows);
      ++total;
      good += std::abs(d.at<float>(y, x) - truth) <= 1.0f;
    }
  EXPECT_GT(good, 0.95 * total);
}

// 1280 x 960 with 256 disparities: one 16-bit sum volume (630 MB) and row
// buffers, not a volume per path.
TEST(SgmFast, PeakMemoryAt1280x960x256StaysUnder1500Mb) {
  const auto [left, right] = ShiftedPair(1280, 960, 15);
  SgmOptions o;
  o.range = {0, 256};
  ResetPeakResident();
  const double before = ResidentMb();
  if (before < 0) GTEST_SKIP() << "no /proc/self/status here";
  const cv::Mat d = ComputeSgm(o, left, right);
  const double peak = PeakResidentMb();
  RecordProperty("peak_mb", std::to_string(peak));
  EXPECT_LT(peak, 1500.0);
  EXPECT_GT(peak - before, 900.0) << "the volumes should have been touched";
  EXPECT_EQ(d.size(), left.size());
}

TEST(Sgm, CostOutsideTheRightImageIsMarked) {
  const cv::Mat g = RandomGray(20, 5, 4);
  const cv::Mat census = CensusTransform(g, 3, 3);
  const cv::Mat cost = CostVolume(census, census, {0, 8});
  // Pixel x = 3 has no right pixel for d >= 4.
  for (int d = 0; d < 8; ++d) {
    const uchar c = cost.at<uchar>(2 * 20 + 3, d);
    if (d <= 3) {
      EXPECT_LT(c, kOutsideCost);
    } else {
      EXPECT_EQ(c, kOutsideCost);
    }
  }
  EXPECT_EQ(cost.at<uchar>(2 * 20 + 7, 0), 0);  // same image: zero at d = 0
}

// A textured background at disparity 3 with a square at disparity 11: the
// background just left of the square is hidden from the right camera, and
// the left-right check must invalidate most of it while keeping the rest.
TEST(Sgm, LeftRightCheckInvalidatesASyntheticOcclusion) {
  const int w = 161, h = 97;
  const cv::Mat background = RandomGray(w + 32, h, 5);
  const cv::Mat square = RandomGray(40, 40, 6);
  cv::Mat left(h, w, CV_8U), right(h, w, CV_8U);
  auto compose = [&](cv::Mat& img, int shift_bg, int shift_sq) {
    background(cv::Rect(16 + shift_bg, 0, w, h)).copyTo(img);
    square.copyTo(img(cv::Rect(70 - shift_sq, 30, 40, 40)));
  };
  compose(left, 0, 0);
  compose(right, 3, 11);  // right(x) = left(x + d)
  SgmOptions o;
  o.range = {0, 16};
  o.refine.fill_holes = false;  // keep what the check rejects NaN
  o.refine.median_size = 0;
  const cv::Mat d = ComputeSgm(o, left, right);
  int occluded = 0, occluded_invalid = 0, good = 0, visible = 0;
  for (int y = 34; y < 66; ++y) {
    for (int x = 30; x < 150; ++x) {
      const bool in_square = x >= 70 && x < 110;
      const bool hidden = x >= 62 && x < 70;  // 11 - 3 = 8 px band
      const float v = d.at<float>(y, x);
      if (hidden) {
        ++occluded;
        occluded_invalid += std::isnan(v);
      } else {
        ++visible;
        good += std::abs(v - (in_square ? 11.0f : 3.0f)) <= 1.0f;
      }
    }
  }
  EXPECT_GT(occluded_invalid, 0.7 * occluded);
  EXPECT_GT(good, 0.95 * visible);
}

TEST(Sgm, RejectsBadOptionsAndInput) {
  SgmOptions o;
  o.paths = 6;
  const cv::Mat a = RandomGray(100, 50, 7);
  EXPECT_THROW(ComputeSgm(o, a, a), InvalidConfiguration);
  o = SgmOptions();
  o.range = {0, 128};
  EXPECT_THROW(ComputeSgm(o, a, a), InvalidConfiguration);  // wider than image
}

}  // namespace
}  // namespace stereocell::stereo

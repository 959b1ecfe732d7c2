#include "stereocell/stereo/sgm.h"

#include "stereocell/core/options.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <vector>

namespace stereocell::stereo {

bool SgmOptions::Check(std::string* error) const {
  if (census_width < 3 || census_width % 2 == 0 || census_height < 3 ||
      census_height % 2 == 0 || census_width * census_height - 1 > 64) {
    return ViolatedConstraint(error,
                              "SgmOptions",
                              "census_width",
                              census_width,
                              "odd census window of at most 64 bits");
  }
  if (p1 < 0 || p2 <= p1) {
    return ViolatedConstraint(error, "SgmOptions", "p2", p2, "0 <= p1 < p2");
  }
  if (paths != 4 && paths != 8) {
    return ViolatedConstraint(
        error, "SgmOptions", "paths", paths, "paths == 4 or paths == 8");
  }
  if (!(uniqueness > 0 && uniqueness <= 1)) {
    return ViolatedConstraint(
        error, "SgmOptions", "uniqueness", uniqueness, "0 < uniqueness <= 1");
  }
  if (range.num_disparities < 1 || range.num_disparities > 1024) {
    return ViolatedConstraint(error,
                              "SgmOptions",
                              "range.num_disparities",
                              range.num_disparities,
                              "1 <= num_disparities <= 1024");
  }
  return true;
}

cv::Mat CensusTransform(const cv::Mat& gray, int width, int height) {
  STEREOCELL_CHECK(gray.type() == CV_8UC1);
  cv::Mat out(gray.size(), CV_64F);  // bit pattern stored in 64 bits
  const int hw = width / 2, hh = height / 2;
  for (int y = 0; y < gray.rows; ++y) {
    for (int x = 0; x < gray.cols; ++x) {
      const uchar centre = gray.at<uchar>(y, x);
      uint64_t bits = 0;
      for (int dy = -hh; dy <= hh; ++dy) {
        const int yy = std::clamp(y + dy, 0, gray.rows - 1);
        for (int dx = -hw; dx <= hw; ++dx) {
          if (dx == 0 && dy == 0) continue;
          const int xx = std::clamp(x + dx, 0, gray.cols - 1);
          bits = (bits << 1) | (gray.at<uchar>(yy, xx) < centre ? 1u : 0u);
        }
      }
      out.at<uint64_t>(y, x) = bits;
    }
  }
  return out;
}

cv::Mat CostVolume(const cv::Mat& census_left,
                   const cv::Mat& census_right,
                   const DisparityRange& range) {
  const int w = census_left.cols, h = census_left.rows,
            n = range.num_disparities;
  cv::Mat cost(w * h, n, CV_8U);
  for (int y = 0; y < h; ++y) {
    const auto* l = census_left.ptr<uint64_t>(y);
    const auto* r = census_right.ptr<uint64_t>(y);
    for (int x = 0; x < w; ++x) {
      uchar* c = cost.ptr<uchar>(y * w + x);
      for (int k = 0; k < n; ++k) {
        const int xr = x - (range.min_disparity + k);
        c[k] = xr < 0 || xr >= w
                   ? kOutsideCost
                   : static_cast<uchar>(std::popcount(l[x] ^ r[xr]));
      }
    }
  }
  return cost;
}

cv::Mat AggregateCosts(const cv::Mat& cost,
                       const cv::Mat& gray,
                       const SgmOptions& options) {
  const int w = gray.cols, h = gray.rows, n = options.range.num_disparities;
  cv::Mat sum(w * h, n, CV_16U, cv::Scalar(0));
  static const int kDirections[8][2] = {
      {1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {-1, 1}, {1, -1}, {-1, -1}};
  std::vector<uint16_t> previous(static_cast<std::size_t>(w) * n),
      current(static_cast<std::size_t>(w) * n);
  for (int path = 0; path < options.paths; ++path) {
    const int dx = kDirections[path][0], dy = kDirections[path][1];
    const int y0 = dy >= 0 ? 0 : h - 1, y_step = dy >= 0 ? 1 : -1;
    const int x0 = dx >= 0 ? 0 : w - 1, x_step = dx >= 0 ? 1 : -1;
    for (int yi = 0; yi < h; ++yi) {
      const int y = y0 + yi * y_step;
      for (int xi = 0; xi < w; ++xi) {
        const int x = x0 + xi * x_step;
        const uchar* c = cost.ptr<uchar>(y * w + x);
        uint16_t* l = &current[static_cast<std::size_t>(x) * n];
        const int px = x - dx, py = y - dy;
        const bool has_previous =
            px >= 0 && px < w && py >= 0 && py < h && (dy != 0 ? yi > 0 : true);
        if (!has_previous) {
          for (int k = 0; k < n; ++k) l[k] = c[k];
        } else {
          const uint16_t* lp =
              dy == 0 ? &current[static_cast<std::size_t>(px) * n]
                      : &previous[static_cast<std::size_t>(px) * n];
          int min_prev = std::numeric_limits<int>::max();
          for (int k = 0; k < n; ++k) min_prev = std::min<int>(min_prev, lp[k]);
          int p2 = options.p2;
          if (options.p2_intensity_scale > 0) {
            const int di =
                std::abs(gray.at<uchar>(y, x) - gray.at<uchar>(py, px));
            p2 = std::max(options.p1 + 1,
                          options.p2 * options.p2_intensity_scale /
                              (options.p2_intensity_scale + di));
          }
          for (int k = 0; k < n; ++k) {
            int best = lp[k];
            if (k > 0) best = std::min(best, lp[k - 1] + options.p1);
            if (k + 1 < n) best = std::min(best, lp[k + 1] + options.p1);
            best = std::min(best, min_prev + p2);
            l[k] = static_cast<uint16_t>(c[k] + best - min_prev);
          }
        }
        uint16_t* s = sum.ptr<uint16_t>(y * w + x);
        for (int k = 0; k < n; ++k) s[k] = static_cast<uint16_t>(s[k] + l[k]);
      }
      std::swap(previous, current);
    }
  }
  return sum;
}

cv::Mat ComputeSgm(const SgmOptions& options,
                   const cv::Mat& left,
                   const cv::Mat& right) {
  CheckOptionsOrThrow(options);
  CheckStereoInput(left, right, options.range);
  cv::Mat gl = left, gr = right;
  if (left.channels() == 3) {
    cv::cvtColor(left, gl, cv::COLOR_BGR2GRAY);
    cv::cvtColor(right, gr, cv::COLOR_BGR2GRAY);
  }
  const int w = gl.cols, h = gl.rows, n = options.range.num_disparities;
  const cv::Mat cost = CostVolume(
      CensusTransform(gl, options.census_width, options.census_height),
      CensusTransform(gr, options.census_width, options.census_height),
      options.range);
  const cv::Mat sum = AggregateCosts(cost, gl, options);
  // Winner-takes-all on the left, and on the right from the same volume:
  // right pixel xr at disparity k is left pixel xr + d.
  cv::Mat best(h, w, CV_32S), right_best(h, w, CV_32S, cv::Scalar(-1));
  cv::Mat out(h, w, CV_32F, cv::Scalar(NAN));
  for (int y = 0; y < h; ++y) {
    std::vector<int> right_cost(static_cast<std::size_t>(w),
                                std::numeric_limits<int>::max());
    for (int x = 0; x < w; ++x) {
      const uint16_t* s = sum.ptr<uint16_t>(y * w + x);
      const uchar* c = cost.ptr<uchar>(y * w + x);
      int k_best = -1, v_best = std::numeric_limits<int>::max();
      for (int k = 0; k < n; ++k) {
        if (c[k] == kOutsideCost) continue;  // only the range that exists
        if (s[k] < v_best) {
          v_best = s[k];
          k_best = k;
        }
        const int xr = x - (options.range.min_disparity + k);
        if (xr >= 0 && xr < w &&
            s[k] < right_cost[static_cast<std::size_t>(xr)]) {
          right_cost[static_cast<std::size_t>(xr)] = s[k];
          right_best.at<int>(y, xr) = k;
        }
      }
      best.at<int>(y, x) = k_best;
      if (k_best < 0) continue;
      // Uniqueness against the best non-adjacent disparity.
      int second = std::numeric_limits<int>::max();
      for (int k = 0; k < n; ++k) {
        if (std::abs(k - k_best) > 1 && c[k] != kOutsideCost) {
          second = std::min<int>(second, s[k]);
        }
      }
      if (second != std::numeric_limits<int>::max() &&
          v_best > options.uniqueness * second) {
        continue;
      }
      double d = options.range.min_disparity + k_best;
      if (options.subpixel && k_best > 0 && k_best + 1 < n &&
          c[k_best - 1] != kOutsideCost && c[k_best + 1] != kOutsideCost) {
        const double a = s[k_best - 1], b = s[k_best], e = s[k_best + 1];
        const double den = a - 2 * b + e;
        if (den > 0) d += 0.5 * (a - e) / den;
      }
      out.at<float>(y, x) = static_cast<float>(d);
    }
  }
  if (options.lr_max_diff >= 0) {
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const int k = best.at<int>(y, x);
        if (k < 0 || std::isnan(out.at<float>(y, x))) continue;
        const int xr = x - (options.range.min_disparity + k);
        const int kr = xr >= 0 && xr < w ? right_best.at<int>(y, xr) : -1;
        if (kr < 0 || std::abs(kr - k) > options.lr_max_diff) {
          out.at<float>(y, x) = NAN;
        }
      }
    }
  }
  if (options.speckle_window > 0) {
    cv::Mat fixed(h, w, CV_16S);
    const short invalid = std::numeric_limits<short>::min();
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const float v = out.at<float>(y, x);
        fixed.at<short>(y, x) =
            std::isnan(v) ? invalid : static_cast<short>(std::lround(v * 16));
      }
    cv::filterSpeckles(
        fixed, invalid, options.speckle_window, options.speckle_range * 16);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        if (fixed.at<short>(y, x) == invalid) out.at<float>(y, x) = NAN;
      }
  }
  return out;
}

}  // namespace stereocell::stereo

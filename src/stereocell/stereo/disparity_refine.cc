#include "stereocell/stereo/disparity_refine.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"
#include "stereocell/core/parallel.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace stereocell::stereo {

bool DisparityRefineOptions::Check(std::string* error) const {
  if (median_size != 0 && median_size != 3 && median_size != 5) {
    return ViolatedConstraint(error,
                              "DisparityRefineOptions",
                              "median_size",
                              median_size,
                              "median_size == 0, 3 or 5");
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

cv::Mat FillDisparityHoles(const cv::Mat& disparity) {
  STEREOCELL_CHECK(disparity.type() == CV_32FC1);
  cv::Mat out = disparity.clone();
  const int w = out.cols, h = out.rows;
  std::vector<char> row_filled(static_cast<std::size_t>(h), 0);
  for (int y = 0; y < h; ++y) {
    float* d = out.ptr<float>(y);
    int x = 0;
    bool any_valid = false;
    while (x < w) {
      if (!std::isnan(d[x])) {
        any_valid = true;
        ++x;
        continue;
      }
      const int a = x;
      while (x < w && std::isnan(d[x])) ++x;
      // NaN run [a, x).
      const float left = a > 0 ? d[a - 1] : NAN;
      const float right = x < w ? d[x] : NAN;
      float v;
      if (std::isnan(left)) {
        v = right;
      } else if (std::isnan(right)) {
        v = left;
      } else {
        v = std::min(left, right);
      }
      std::fill(d + a, d + x, v);
    }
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

cv::Mat FillDisparityHolesEightDirections(const cv::Mat& disparity) {
  STEREOCELL_CHECK(disparity.type() == CV_32FC1);
  const int w = disparity.cols, h = disparity.rows;
  static const int kDirections[8][2] = {
      {1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {-1, 1}, {1, -1}, {-1, -1}};
  if (cv::checkRange(disparity)) return disparity.clone();  // no hole
  // nearest[r](p): the first valid pixel at p - t * r, t >= 0, by a sweep
  // in direction r; the eight sweeps and the rows of the combination run in
  // parallel (on a 718 x 496 map with 12 % holes, 2 threads: 4x faster
  // than one thread writing NaN-initialised maps).
  std::vector<cv::Mat> nearest(8);
  ParallelFor(8, [&](std::size_t r) {
    const int dx = kDirections[r][0], dy = kDirections[r][1];
    cv::Mat m(h, w, CV_32F);  // every pixel written below
    const int y0 = dy >= 0 ? 0 : h - 1, y_step = dy >= 0 ? 1 : -1;
    const int x0 = dx >= 0 ? 0 : w - 1, x_step = dx >= 0 ? 1 : -1;
    for (int yi = 0; yi < h; ++yi) {
      const int y = y0 + yi * y_step;
      const float* src = disparity.ptr<float>(y);
      float* dst = m.ptr<float>(y);
      const int py = y - dy;
      const float* prev = py >= 0 && py < h ? m.ptr<float>(py) : nullptr;
      for (int xi = 0; xi < w; ++xi) {
        const int x = x0 + xi * x_step;
        const int px = x - dx;
        dst[x] = !std::isnan(src[x])                    ? src[x]
                 : prev != nullptr && px >= 0 && px < w ? prev[px]
                                                        : NAN;
      }
    }
    nearest[r] = m;
  });
  cv::Mat out = disparity.clone();
  const int blocks = std::min(h, 16);
  ParallelFor(static_cast<std::size_t>(blocks), [&](std::size_t b) {
    for (int y = static_cast<int>(b) * h / blocks;
         y < static_cast<int>(b + 1) * h / blocks;
         ++y) {
      const float* src = disparity.ptr<float>(y);
      float* dst = out.ptr<float>(y);
      const float* rays[8];
      for (int r = 0; r < 8; ++r)
        rays[r] = nearest[static_cast<std::size_t>(r)].ptr<float>(y);
      for (int x = 0; x < w; ++x) {
        if (!std::isnan(src[x])) continue;
        // The two smallest candidates, ties kept (two equal rays give it).
        float lowest = NAN, second = NAN;
        for (const float* ray : rays) {
          const float v = ray[x];
          if (std::isnan(v)) continue;
          if (std::isnan(lowest) || v < lowest) {
            second = lowest;
            lowest = v;
          } else if (std::isnan(second) || v < second) {
            second = v;
          }
        }
        dst[x] = std::isnan(second) ? lowest : second;
      }
    }
  });
  return FillDisparityHoles(out);
}

cv::Mat MedianFilterDisparity(const cv::Mat& disparity, int size) {
  STEREOCELL_CHECK(disparity.type() == CV_32FC1);
  STEREOCELL_CHECK(size == 3 || size == 5);
  const int w = disparity.cols, h = disparity.rows, r = size / 2;
  // Where the whole window is inside the image and valid, the median of
  // all size^2 values is OpenCV's medianBlur (a vectorised sorting
  // network: on a filled 718 x 496 map about 40x faster than the per-pixel
  // selection below, which handles the rest).
  cv::Mat full_window;
  cv::Mat fast;
  const cv::Mat valid = disparity == disparity;  // false at NaN
  if (w > 2 * r && h > 2 * r) {
    cv::erode(valid,
              full_window,
              cv::Mat(),
              cv::Point(-1, -1),
              r,
              cv::BORDER_CONSTANT,
              cv::Scalar(0));
    cv::Mat finite = disparity.clone();
    finite.setTo(0, ~valid);  // medianBlur's network must not see NaN
    cv::medianBlur(finite, fast, size);
  }
  cv::Mat out(disparity.size(), CV_32F, cv::Scalar(NAN));
  std::vector<float> window;
  window.reserve(static_cast<std::size_t>(size) * size);
  for (int y = 0; y < h; ++y) {
    const float* src = disparity.ptr<float>(y);
    const uchar* whole = full_window.empty() ? nullptr : full_window.ptr(y);
    float* dst = out.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      if (std::isnan(src[x])) continue;
      if (whole != nullptr && whole[x] != 0 && x >= r && x < w - r && y >= r &&
          y < h - r) {
        dst[x] = fast.at<float>(y, x);
        continue;
      }
      window.clear();
      for (int yy = std::max(0, y - r); yy <= std::min(h - 1, y + r); ++yy) {
        const float* s = disparity.ptr<float>(yy);
        for (int xx = std::max(0, x - r); xx <= std::min(w - 1, x + r); ++xx) {
          if (!std::isnan(s[xx])) window.push_back(s[xx]);
        }
      }
      const std::size_t k = window.size(), mid = k / 2;
      std::nth_element(window.begin(), window.begin() + mid, window.end());
      float m = window[mid];
      if (k % 2 == 0) {
        const float lower =
            *std::max_element(window.begin(), window.begin() + mid);
        m = 0.5f * (lower + m);
      }
      dst[x] = m;
    }
  }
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
              : FillDisparityHolesEightDirections(out);
  }
  if (options.median_size > 0) {
    out = MedianFilterDisparity(out, options.median_size);
  }
  return out.data == disparity.data ? out.clone() : out;
}

}  // namespace stereocell::stereo

#include "stereocell/stereo/speckle.h"

#include "stereocell/core/error.h"
#include "stereocell/core/parallel.h"

#include <opencv2/calib3d.hpp>

#include <cstdlib>
#include <vector>

namespace stereocell::stereo {
namespace {

// Breadth-first search of the region holding `start` in `map`, within rows
// [y0, y1), up to `limit` pixels; their indices into *found. Returns the
// count (at most limit). `mark` (one byte a pixel, all 0 on entry and on
// return) keeps the pixels seen.
int Region(const cv::Mat& map,
           short invalid,
           int max_diff,
           int y0,
           int y1,
           int start,
           int limit,
           std::vector<uint8_t>* mark,
           std::vector<int>* found) {
  const int w = map.cols;
  auto value = [&](int i) { return map.ptr<short>(i / w)[i % w]; };
  found->clear();
  found->push_back(start);
  (*mark)[static_cast<std::size_t>(start)] = 1;
  for (std::size_t k = 0;
       k < found->size() && found->size() < static_cast<std::size_t>(limit);
       ++k) {
    const int i = (*found)[k], y = i / w, x = i % w;
    const short v = value(i);
    const int next[4] = {x > 0 ? i - 1 : -1,
                         x + 1 < w ? i + 1 : -1,
                         y > y0 ? i - w : -1,
                         y + 1 < y1 ? i + w : -1};
    for (int j : next) {
      if (j < 0 || (*mark)[static_cast<std::size_t>(j)]) continue;
      const short u = value(j);
      if (u == invalid || std::abs(u - v) > max_diff) continue;
      (*mark)[static_cast<std::size_t>(j)] = 1;
      found->push_back(j);
      if (found->size() >= static_cast<std::size_t>(limit)) break;
    }
  }
  for (int i : *found) (*mark)[static_cast<std::size_t>(i)] = 0;
  return static_cast<int>(found->size());
}

}  // namespace

void FilterSpeckles(cv::Mat* disparity,
                    short invalid,
                    int max_size,
                    int max_diff,
                    int threads) {
  STEREOCELL_CHECK(disparity != nullptr && disparity->type() == CV_16SC1);
  cv::Mat& d = *disparity;
  const int w = d.cols, h = d.rows, m = h / 2;
  const int workers = threads > 0 ? threads : DefaultThreadCount();
  if (workers < 2 || h < 64 || max_size <= 0) {
    cv::filterSpeckles(d, invalid, max_size, max_diff);
    return;
  }
  const cv::Mat original = d.clone();
  ParallelFor(
      2,
      [&](std::size_t half) {
        cv::Mat rows = half == 0 ? d.rowRange(0, m) : d.rowRange(m, h);
        cv::filterSpeckles(rows, invalid, max_size, max_diff);
      },
      2);
  // A region crossing the seam that a half removed: each of its pieces in
  // that half touches the seam and has at most max_size pixels. Such a
  // piece goes back when the whole region is larger.
  std::vector<uint8_t> mark(static_cast<std::size_t>(w) * h, 0);
  std::vector<uint8_t> done(static_cast<std::size_t>(w) * 2, 0);
  std::vector<int> piece, region;
  for (int side = 0; side < 2; ++side) {
    const int y = side == 0 ? m - 1 : m, across = side == 0 ? m : m - 1;
    const int y0 = side == 0 ? 0 : m, y1 = side == 0 ? m : h;
    const short* was = original.ptr<short>(y);
    const short* other = original.ptr<short>(across);
    const short* now = d.ptr<short>(y);
    for (int x = 0; x < w; ++x) {
      if (was[x] == invalid || now[x] != invalid || done[side * w + x]) {
        continue;
      }
      if (other[x] == invalid || std::abs(other[x] - was[x]) > max_diff) {
        continue;  // not linked across here (another seam pixel may be)
      }
      const int start = y * w + x;
      Region(original,
             invalid,
             max_diff,
             y0,
             y1,
             start,
             max_size + 1,
             &mark,
             &piece);
      for (int i : piece) {
        if (i / w == y) done[side * w + i % w] = 1;
      }
      if (Region(original,
                 invalid,
                 max_diff,
                 0,
                 h,
                 start,
                 max_size + 1,
                 &mark,
                 &region) > max_size) {
        for (int i : piece)
          d.ptr<short>(i / w)[i % w] = original.ptr<short>(i / w)[i % w];
      }
    }
  }
}

}  // namespace stereocell::stereo

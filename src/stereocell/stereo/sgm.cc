#include "stereocell/stereo/sgm.h"

#include "stereocell/core/options.h"
#include "stereocell/core/parallel.h"
#include "stereocell/stereo/sgm_kernels.h"
#include "stereocell/stereo/speckle.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <sys/mman.h>
#include <vector>

namespace stereocell::stereo {

bool SgmOptions::Check(std::string* error) const {
  if (census_width < 3 || census_width % 2 == 0 || census_height < 3 ||
      census_height % 2 == 0 || census_width * census_height - 1 > 63) {
    return ViolatedConstraint(error,
                              "SgmOptions",
                              "census_width",
                              census_width,
                              "odd census window of at most 63 bits");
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
  if (!refine.Check(error)) return false;
  if (threads < 0) {
    return ViolatedConstraint(
        error, "SgmOptions", "threads", threads, "threads >= 0 (0 = all)");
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
      out.ptr<uint64_t>(y)[x] = bits;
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

namespace {

cv::Mat ToGray(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  return gray;
}

sgm_internal::WtaInput WtaFor(const SgmOptions& o, int width, int stride) {
  sgm_internal::WtaInput in;
  in.width = width;
  in.min_disparity = o.range.min_disparity;
  in.num_disparities = o.range.num_disparities;
  in.stride = stride;
  in.uniqueness = o.uniqueness;
  in.subpixel = o.subpixel;
  in.lr_max_diff = o.lr_max_diff;
  return in;
}

// Speckle removal, then the refinement (fill, median) on the whole map;
// `confidence` (may be null) drops to 0 where speckle removal rejects.
void PostProcess(const SgmOptions& options,
                 cv::Mat* disparity,
                 cv::Mat* confidence = nullptr) {
  cv::Mat& out = *disparity;
  if (options.speckle_window > 0) {
    // Speckles are found on 16-bit fixed point (1/16 px), as
    // cv::filterSpeckles does.
    cv::Mat fixed(out.size(), CV_16S);
    const short invalid = std::numeric_limits<short>::min();
    // Both conversions in bands, one a thread: the whole matcher on
    // Middlebury 2001 Venus (434 x 383) 9.6 -> 9.4 ms on 2 threads.
    const int threads =
        options.threads > 0 ? options.threads : DefaultThreadCount();
    const int bands = std::clamp(out.rows / 64, 1, threads);
    auto in_bands = [&](auto convert) {
      ParallelFor(
          static_cast<std::size_t>(bands),
          [&](std::size_t i) {
            const auto band = static_cast<int64_t>(i);
            for (auto y = static_cast<int>(out.rows * band / bands);
                 y < static_cast<int>(out.rows * (band + 1) / bands);
                 ++y) {
              convert(y);
            }
          },
          threads);
    };
    in_bands([&](int y) {
      const float* d = out.ptr<float>(y);
      short* f = fixed.ptr<short>(y);
      for (int x = 0; x < out.cols; ++x) {
        // std::lround(d * 16), inline: the call was 1 ms a Middlebury
        // scene. In double, v + 0.5 is exact for every float v.
        const double v = static_cast<double>(d[x] * 16);
        const double away = v >= 0 ? v + 0.5 : v - 0.5;
        f[x] = std::isnan(d[x]) ? invalid
                                : static_cast<short>(static_cast<int>(away));
      }
    });
    FilterSpeckles(&fixed,
                   invalid,
                   options.speckle_window,
                   cvRound(options.speckle_range * 16),
                   options.threads);
    in_bands([&](int y) {
      float* d = out.ptr<float>(y);
      const short* f = fixed.ptr<short>(y);
      uchar* c = confidence != nullptr ? confidence->ptr(y) : nullptr;
      for (int x = 0; x < out.cols; ++x) {
        if (f[x] == invalid) {
          d[x] = NAN;
          if (c != nullptr) c[x] = 0;
        }
      }
    });
  }
  if (options.refine.fill_holes || options.refine.median_size > 0) {
    DisparityRefineOptions refine = options.refine;
    if (refine.fill_max_ray_px < 0) {
      refine.fill_max_ray_px = options.range.num_disparities;
    }
    refine.threads = options.threads;
    out = RefineDisparity(out, refine);
  }
}

// P2' for every intensity step |I(p) - I(p - r)|.
std::vector<uint16_t> P2Table(const SgmOptions& o) {
  std::vector<uint16_t> table(256);
  for (int di = 0; di < 256; ++di) {
    int p2 = o.p2;
    if (o.p2_intensity_scale > 0) {
      p2 = std::max(o.p1 + 1,
                    o.p2 * o.p2_intensity_scale / (o.p2_intensity_scale + di));
    }
    table[static_cast<std::size_t>(di)] = static_cast<uint16_t>(p2);
  }
  return table;
}

// A block of 16-bit lanes that grows on demand and is kept between calls;
// large blocks are 2 MB aligned and advised as huge pages, which makes
// their first touch several times cheaper. A matcher's blocks go back to a
// pool of the process when it is destroyed, and the next matcher takes
// them: a caller that makes a matcher a pair (the objects stage, the
// bench's scenes) then touches no fresh memory either (its first touch,
// the kernel zeroing each page, was a tenth of the matcher's time on the
// Middlebury scenes). The pool keeps one block of each use, the largest.
class LaneBuffer {
 public:
  explicit LaneBuffer(int use) : use_(use) {}
  ~LaneBuffer() { Give(use_, std::move(data_), capacity_); }
  LaneBuffer(const LaneBuffer&) = delete;
  LaneBuffer& operator=(const LaneBuffer&) = delete;

  uint16_t* Reserve(std::size_t lanes) {
    if (lanes > capacity_) Take(use_, lanes, &data_, &capacity_);
    if (lanes > capacity_) {
      constexpr std::size_t kHuge = std::size_t{2} << 20;
      const std::size_t bytes =
          (lanes * sizeof(uint16_t) + kHuge - 1) / kHuge * kHuge;
      data_.reset();  // before the new one: not both at once
      capacity_ = 0;
      void* p = std::aligned_alloc(kHuge, bytes);
      if (p == nullptr) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
      madvise(p, bytes, MADV_HUGEPAGE);
#endif
      data_.reset(static_cast<uint16_t*>(p));
      capacity_ = bytes / sizeof(uint16_t);
    }
    return data_.get();
  }

 private:
  struct Free {
    void operator()(uint16_t* p) const { std::free(p); }
  };
  using Block = std::unique_ptr<uint16_t, Free>;
  struct Pool {
    std::mutex mutex;
    Block block[2];
    std::size_t capacity[2] = {0, 0};
  };
  // Never destroyed: a matcher may outlive static destruction.
  static Pool& ThePool() {
    static Pool* pool = new Pool;
    return *pool;
  }
  // The pooled block of `use` into *data when it holds `lanes` (and is
  // larger than *data's).
  static void Take(int use,
                   std::size_t lanes,
                   Block* data,
                   std::size_t* capacity) {
    Pool& pool = ThePool();
    std::lock_guard<std::mutex> lock(pool.mutex);
    if (pool.capacity[use] >= lanes) {
      std::swap(*data, pool.block[use]);
      std::swap(*capacity, pool.capacity[use]);
    }
  }
  static void Give(int use, Block data, std::size_t capacity) {
    Pool& pool = ThePool();
    std::lock_guard<std::mutex> lock(pool.mutex);
    if (capacity > pool.capacity[use]) {
      pool.block[use] = std::move(data);
      pool.capacity[use] = capacity;
    }
  }
  int use_;
  Block data_;
  std::size_t capacity_ = 0;
};

// Where the two sweeps meet. The first sweep to reach a row computes its
// costs into the cost volume and writes its sums straight into the sum
// volume; the second waits for those sums (only where the sweeps cross:
// elsewhere they are long done), adds them to its own as it goes (one pass
// less over the row than adding afterwards), and hands the complete row
// on. Sharing the costs saves the second sweep a quarter of its work.
class SweepMerger {
 public:
  using Complete = std::function<void(int y, const uint16_t* row)>;
  SweepMerger(int w,
              int h,
              int stride,
              LaneBuffer* sums,
              LaneBuffer* costs,
              Complete complete)
      : lanes_(static_cast<std::size_t>(w) * stride),
        cost_pitch_(lanes_ + 32),  // the AVX2 cost kernel overruns by 16
        // Not zeroed: every row is written before it is read.
        sums_(sums->Reserve(static_cast<std::size_t>(h) * lanes_)),
        costs_(reinterpret_cast<uint8_t*>(costs->Reserve(
            (static_cast<std::size_t>(h) * cost_pitch_ + 1) / 2))),
        state_(static_cast<std::size_t>(h), kFree),
        complete_(std::move(complete)) {}

  sgm_internal::RowSink Sink() {
    sgm_internal::RowSink sink;
    sink.begin = [](void* self, int y, uint16_t* own) {
      return static_cast<SweepMerger*>(self)->Begin(y, own);
    };
    sink.end = [](void* self, int y, uint16_t* row) {
      static_cast<SweepMerger*>(self)->End(y, row);
    };
    sink.context = this;
    return sink;
  }

 private:
  // A row's costs are ready when its sums are parked: the second sweep
  // waits for both at once.
  enum State : uint8_t { kFree, kClaimed, kParked };

  uint16_t* SumRow(int y) const {
    return sums_ + static_cast<std::size_t>(y) * lanes_;
  }
  uint8_t* CostRow(int y) const {
    return costs_ + static_cast<std::size_t>(y) * cost_pitch_;
  }
  State& StateOf(int y) { return state_[static_cast<std::size_t>(y)]; }

  sgm_internal::RowBuffers Begin(int y, uint16_t* own) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (StateOf(y) == kFree) {
      StateOf(y) = kClaimed;
      return {SumRow(y), CostRow(y), true, nullptr, true};
    }
    changed_.wait(lock, [&] { return StateOf(y) == kParked; });
    return {own, CostRow(y), false, SumRow(y)};
  }

  void Advance(int y, State state) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      StateOf(y) = state;
    }
    changed_.notify_all();
  }

  void End(int y, uint16_t* row) {
    if (row == SumRow(y)) {
      Advance(y, kParked);
    } else {
      complete_(y, row);
    }
  }

  std::size_t lanes_, cost_pitch_;
  uint16_t* sums_;
  uint8_t* costs_;
  std::vector<State> state_;
  std::mutex mutex_;
  std::condition_variable changed_;
  Complete complete_;
};

// What a matcher keeps between calls.
struct Workspace {
  LaneBuffer sums{0}, costs{1};
  sgm_internal::SweepScratch sweeps[2];
  cv::Mat census[2];
};

// Runs both sweeps (concurrently when allowed) and calls `complete` with
// every row's total sums.
void AggregateFast(const cv::Mat& census_left,
                   const cv::Mat& census_right,
                   const cv::Mat& gray,
                   const SgmOptions& o,
                   Workspace* workspace,
                   const SweepMerger::Complete& complete) {
  const int stride = sgm_internal::PaddedStride(o.range.num_disparities);
  const std::vector<uint16_t> p2 = P2Table(o);
  sgm_internal::SweepInput in;
  in.width = gray.cols;
  in.height = gray.rows;
  in.min_disparity = o.range.min_disparity;
  in.num_disparities = o.range.num_disparities;
  in.stride = stride;
  in.p1 = o.p1;
  in.p2_by_intensity_step = p2.data();
  in.diagonals = o.paths == 8;
  in.gray = &gray;
  in.census_left = &census_left;
  in.census_right = &census_right;
  SweepMerger merger(gray.cols,
                     gray.rows,
                     stride,
                     &workspace->sums,
                     &workspace->costs,
                     complete);
  const sgm_internal::RowSink sink = merger.Sink();
  const int threads = o.threads > 0 ? o.threads : DefaultThreadCount();
  ParallelFor(
      2,
      [&](std::size_t i) {
        sgm_internal::Sweep(
            in, i == 0, o.use_simd, sink, &workspace->sweeps[i]);
      },
      std::min(threads, 2));
}

}  // namespace

cv::Mat ComputeSgmReference(const SgmOptions& options,
                            const cv::Mat& left,
                            const cv::Mat& right) {
  CheckOptionsOrThrow(options);
  CheckStereoInput(left, right, options.range);
  const cv::Mat gl = ToGray(left), gr = ToGray(right);
  const int w = gl.cols, h = gl.rows, n = options.range.num_disparities;
  const cv::Mat sum = AggregateCosts(
      CostVolume(
          CensusTransform(gl, options.census_width, options.census_height),
          CensusTransform(gr, options.census_width, options.census_height),
          options.range),
      gl,
      options);
  cv::Mat out(h, w, CV_32F);
  const sgm_internal::WtaInput wta = WtaFor(options, w, n);
  for (int y = 0; y < h; ++y) {
    sgm_internal::WinnerTakesAllRow(
        sum.ptr<uint16_t>(y * w), wta, /*simd=*/false, out.ptr<float>(y));
  }
  PostProcess(options, &out);
  return out;
}

struct SgmMatcher::Workspace : stereo::Workspace {};

SgmMatcher::SgmMatcher(const SgmOptions& options)
    : options_(options), workspace_(std::make_unique<Workspace>()) {
  CheckOptionsOrThrow(options_);
}

SgmMatcher::~SgmMatcher() = default;

cv::Mat SgmMatcher::Compute(const cv::Mat& left,
                            const cv::Mat& right,
                            cv::Mat* confidence) {
  const SgmOptions& options = options_;
  CheckStereoInput(left, right, options.range);
  const cv::Mat gl = ToGray(left), gr = ToGray(right);
  const int stride = sgm_internal::PaddedStride(options.range.num_disparities);
  cv::Mat& census_left = workspace_->census[0];
  cv::Mat& census_right = workspace_->census[1];
  sgm_internal::FastCensus(gl,
                           options.census_width,
                           options.census_height,
                           options.use_simd,
                           options.threads,
                           &census_left);
  sgm_internal::FastCensus(gr,
                           options.census_width,
                           options.census_height,
                           options.use_simd,
                           options.threads,
                           &census_right);
  cv::Mat out(gl.size(), CV_32F);
  if (confidence != nullptr) confidence->create(gl.size(), CV_8U);
  const sgm_internal::WtaInput wta = WtaFor(options, gl.cols, stride);
  AggregateFast(census_left,
                census_right,
                gl,
                options,
                workspace_.get(),
                [&](int y, const uint16_t* row) {
                  sgm_internal::WinnerTakesAllRow(
                      row,
                      wta,
                      options.use_simd,
                      out.ptr<float>(y),
                      confidence != nullptr ? confidence->ptr(y) : nullptr);
                });
  PostProcess(options, &out, confidence);
  return out;
}

cv::Mat ComputeSgm(const SgmOptions& options,
                   const cv::Mat& left,
                   const cv::Mat& right) {
  return SgmMatcher(options).Compute(left, right);
}

cv::Mat AggregateCensusFast(const cv::Mat& census_left,
                            const cv::Mat& census_right,
                            const cv::Mat& gray_left,
                            const SgmOptions& options) {
  CheckOptionsOrThrow(options);
  const int w = gray_left.cols, n = options.range.num_disparities;
  const int stride = sgm_internal::PaddedStride(n);
  cv::Mat sum(w * gray_left.rows, n, CV_16U);
  Workspace workspace;
  AggregateFast(census_left,
                census_right,
                gray_left,
                options,
                &workspace,
                [&](int y, const uint16_t* row) {
                  for (int x = 0; x < w; ++x) {
                    std::copy(row + static_cast<std::size_t>(x) * stride,
                              row + static_cast<std::size_t>(x) * stride + n,
                              sum.ptr<uint16_t>(y * w + x));
                  }
                });
  return sum;
}

}  // namespace stereocell::stereo

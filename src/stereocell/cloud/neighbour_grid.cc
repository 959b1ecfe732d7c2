#include "stereocell/cloud/neighbour_grid.h"

#include "stereocell/cloud/cell_table.h"
#include "stereocell/core/parallel.h"

#include <open3d/geometry/KDTreeFlann.h>
#include <open3d/geometry/PointCloud.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>

namespace stereocell::cloud {
namespace {

struct Bounds {
  double lo[3], hi[3];
};

Bounds BoundsOf(const std::vector<cv::Point3f>& points) {
  Bounds b{{points[0].x, points[0].y, points[0].z},
           {points[0].x, points[0].y, points[0].z}};
  for (const auto& p : points) {
    const double v[3] = {p.x, p.y, p.z};
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = std::min(b.lo[a], v[a]);
      b.hi[a] = std::max(b.hi[a], v[a]);
    }
  }
  return b;
}

bool FitsGrid(const Bounds& b, double cell) {
  for (int a = 0; a < 3; ++a) {
    if (!((b.hi[a] - b.lo[a]) / cell < static_cast<double>(kCellLimit - 2))) {
      return false;
    }
  }
  return true;
}

// The points bucketed by cell: cell c holds sorted[start[c] .. start[c+1]),
// which are the input points order[start[c] ..].
struct Grid {
  double cell = 0;
  double lo[3] = {0, 0, 0};
  CellTable table{0};
  std::vector<uint32_t> start;
  std::vector<std::array<int32_t, 3>> coords;  // per cell
  std::vector<uint32_t> order;
  std::vector<cv::Point3d> sorted;

  std::array<int64_t, 3> CellOf(const cv::Point3f& p) const {
    return {static_cast<int64_t>(std::floor((p.x - lo[0]) / cell)),
            static_cast<int64_t>(std::floor((p.y - lo[1]) / cell)),
            static_cast<int64_t>(std::floor((p.z - lo[2]) / cell))};
  }
  int64_t Find(int64_t x, int64_t y, int64_t z) const {
    if (x < 0 || y < 0 || z < 0 || x >= kCellLimit || y >= kCellLimit ||
        z >= kCellLimit) {
      return -1;
    }
    return table.Find(CellKey(x, y, z));
  }
};

Grid BuildGrid(const std::vector<cv::Point3f>& points,
               const Bounds& b,
               double cell) {
  Grid g;
  g.cell = cell;
  for (int a = 0; a < 3; ++a) g.lo[a] = b.lo[a];
  g.table = CellTable(points.size() / 4 + 1);
  std::vector<uint32_t> cell_of(points.size());
  std::vector<uint32_t> count;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto c = g.CellOf(points[i]);
    const uint32_t id = g.table.Insert(CellKey(c[0], c[1], c[2]));
    if (id == count.size()) {
      count.push_back(0);
      g.coords.push_back({static_cast<int32_t>(c[0]),
                          static_cast<int32_t>(c[1]),
                          static_cast<int32_t>(c[2])});
    }
    ++count[id];
    cell_of[i] = id;
  }
  g.start.assign(count.size() + 1, 0);
  for (std::size_t c = 0; c < count.size(); ++c) {
    g.start[c + 1] = g.start[c] + count[c];
  }
  std::vector<uint32_t> next(g.start.begin(), g.start.end() - 1);
  g.order.resize(points.size());
  g.sorted.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const uint32_t slot = next[cell_of[i]]++;
    g.order[slot] = static_cast<uint32_t>(i);
    g.sorted[slot] = cv::Point3d(points[i].x, points[i].y, points[i].z);
  }
  return g;
}

// Occupied cells of `points` at this cell size.
std::size_t OccupiedCells(const std::vector<cv::Point3f>& points,
                          const Bounds& b,
                          double cell) {
  CellTable t(points.size() / 4 + 1);
  for (const auto& p : points) {
    t.Insert(CellKey(static_cast<int64_t>(std::floor((p.x - b.lo[0]) / cell)),
                     static_cast<int64_t>(std::floor((p.y - b.lo[1]) / cell)),
                     static_cast<int64_t>(std::floor((p.z - b.lo[2]) / cell))));
  }
  return t.size();
}

// A cell size at which the occupied cells hold about `target` points each
// (0 when the cloud spans too many cells for the grid). It starts from the
// spacing of points spread over the bounding box's two largest sides (a
// table seen from above) and corrects by the measured occupancy, as for a
// surface.
double CellSizeFor(const std::vector<cv::Point3f>& points,
                   const Bounds& b,
                   double target) {
  double ext[3];
  for (int a = 0; a < 3; ++a) ext[a] = b.hi[a] - b.lo[a];
  std::sort(ext, ext + 3);
  double area = ext[2] * std::max(ext[1], ext[2] * 1e-3);
  if (!(area > 0)) area = 1;
  double cell = std::sqrt(area / static_cast<double>(points.size()) * target);
  for (int iteration = 0; iteration < 8; ++iteration) {
    if (!(cell > 0) || !FitsGrid(b, cell)) return 0;
    const double m = static_cast<double>(points.size()) /
                     static_cast<double>(OccupiedCells(points, b, cell));
    if (m > 0.5 * target && m < 2 * target) break;
    cell *= std::sqrt(target / m);
  }
  return FitsGrid(b, cell) ? cell : 0;
}

// Open3D's k-d tree over the same points, for the queries the grid leaves.
class TreeFallback {
 public:
  explicit TreeFallback(const std::vector<cv::Point3f>& points)
      : points_(points) {}
  const open3d::geometry::KDTreeFlann& Tree() {
    std::call_once(once_, [&] {
      cloud_.points_.reserve(points_.size());
      for (const auto& p : points_) cloud_.points_.emplace_back(p.x, p.y, p.z);
      tree_ = std::make_unique<open3d::geometry::KDTreeFlann>(cloud_);
    });
    return *tree_;
  }

 private:
  const std::vector<cv::Point3f>& points_;
  std::once_flag once_;
  open3d::geometry::PointCloud cloud_;
  std::unique_ptr<open3d::geometry::KDTreeFlann> tree_;
};

double MeanOfRoots(const double* d2, int n) {
  double sum = 0;
  for (int i = 0; i < n; ++i) sum += std::sqrt(d2[i]);
  return sum / n;
}

// A run of points of one cell of a block, and the cell's offset from the
// block's centre.
struct Range {
  uint32_t begin, end;
  std::array<int, 3> offset;
};

// Squared distance from a point to the box of a cell of its block, from
// the point's distances to its own cell's faces.
double Gap2(const Range& r, const double below[3], const double above[3]) {
  double gap2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double gap =
        r.offset[a] < 0 ? below[a] : (r.offset[a] > 0 ? above[a] : 0);
    gap2 += gap * gap;
  }
  return gap2;
}

// Runs fn(first_cell, end_cell) over chunks of cells on `threads` threads.
template <typename Fn>
void ForCellChunks(std::size_t cells, int threads, Fn&& fn) {
  constexpr std::size_t kChunk = 512;
  const std::size_t chunks = (cells + kChunk - 1) / kChunk;
  ParallelFor(
      chunks,
      [&](std::size_t c) { fn(c * kChunk, std::min(cells, (c + 1) * kChunk)); },
      threads);
}

}  // namespace

std::vector<double> MeanNeighbourDistances(
    const std::vector<cv::Point3f>& points, int k, int threads) {
  std::vector<double> mean(points.size(), 0.0);
  if (points.empty() || k < 1) return mean;
  const int kk = static_cast<int>(
      std::min<std::size_t>(static_cast<std::size_t>(k), points.size()));
  TreeFallback fallback(points);
  auto by_tree = [&](std::size_t i) {
    std::vector<int> index;
    std::vector<double> d2;
    fallback.Tree().SearchKNN(
        Eigen::Vector3d(points[i].x, points[i].y, points[i].z), kk, index, d2);
    return MeanOfRoots(d2.data(), static_cast<int>(d2.size()));
  };
  std::vector<uint32_t> pending;
  std::mutex pending_mutex;
  const Bounds b = BoundsOf(points);
  // About k points per cell: the 27-cell block then holds the k nearest of
  // nearly every point. On a 126 k point surface, k = 20, one thread:
  // k/2, 0.7k and k points per cell all took 111-113 ms; 2k is slower
  // (more candidates per point).
  const double cell = CellSizeFor(points, b, std::max(2.0, 1.0 * kk));
  if (cell == 0) {
    ParallelFor(
        points.size(), [&](std::size_t i) { mean[i] = by_tree(i); }, threads);
    return mean;
  }
  const Grid g = BuildGrid(points, b, cell);
  // The 27 cells of a block, nearest kinds first: the cell itself, its 6
  // faces, 12 edges, 8 corners. A neighbour cell is scanned only when its
  // box is nearer than the k-th distance found so far, so most points
  // read about a third of the block.
  std::array<std::array<int, 3>, 27> offsets;
  {
    int n = 0;
    for (int kind = 0; kind <= 3; ++kind) {
      for (int dz = -1; dz <= 1; ++dz) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            if (std::abs(dx) + std::abs(dy) + std::abs(dz) == kind) {
              offsets[n++] = {dx, dy, dz};
            }
          }
        }
      }
    }
  }
  ForCellChunks(g.coords.size(), threads, [&](std::size_t c0, std::size_t c1) {
    std::vector<double> best(static_cast<std::size_t>(kk)), near;
    std::vector<Range> block, wide;
    for (std::size_t c = c0; c < c1; ++c) {
      const auto& cc = g.coords[c];
      block.clear();
      for (const auto& o : offsets) {
        const int64_t id = g.Find(cc[0] + o[0], cc[1] + o[1], cc[2] + o[2]);
        if (id >= 0) block.push_back({g.start[id], g.start[id + 1], o});
      }
      std::size_t block_points = 0;
      for (const Range& r : block) block_points += r.end - r.begin;
      bool have_wide = false;
      bool have_prev = false;
      cv::Point3d prev;
      double prev_kth = 0;  // the previous point's k-th distance
      for (uint32_t s = g.start[c]; s < g.start[c + 1]; ++s) {
        const cv::Point3d& p = g.sorted[s];
        const double v[3] = {p.x, p.y, p.z};
        double below[3], above[3];  // to the cell's faces
        for (int a = 0; a < 3; ++a) {
          below[a] = v[a] - (g.lo[a] + cc[a] * g.cell);
          above[a] = g.lo[a] + (cc[a] + 1) * g.cell - v[a];
        }
        int n = 0;
        // The previous point's k nearest all lie within its k-th distance
        // plus the step from it to p, so p's k nearest are no farther
        // (with a margin for rounding). The candidates within that limit
        // are collected without order and the k nearest selected once:
        // half the time of keeping a sorted list from the start, which
        // inserted one candidate in 2.5 (bench/cloud, k = 20).
        if (have_prev) {
          // The candidates closer than `radius`, unordered, in near[0..m).
          auto collect = [&](double radius) {
            const double limit = radius * radius * (1 + 1e-9) + 1e-12;
            near.resize(block_points);
            std::size_t m = 0;
            for (const Range& range : block) {
              if (Gap2(range, below, above) > limit) continue;
              for (uint32_t t = range.begin; t < range.end; ++t) {
                const cv::Point3d& q = g.sorted[t];
                const double dx = p.x - q.x, dy = p.y - q.y, dz = p.z - q.z;
                near[m] = dx * dx + dy * dy + dz * dz;
                m += near[m] <= limit;
              }
            }
            return m;
          };
          // The k-th distance rarely moves by the whole step: a guess
          // first (fewer candidates to select from), then the bound. On
          // the same surface: guess + 0.1 step 110 ms, + 0.25 step 118 ms,
          // + 0.5 step 127 ms, the bound alone 138 ms.
          const double step = cv::norm(p - prev);
          std::size_t m = collect(prev_kth + 0.1 * step);
          if (m < static_cast<std::size_t>(kk)) m = collect(prev_kth + step);
          if (m >= static_cast<std::size_t>(kk)) {
            // The k nearest, in no particular order: summing them sorted,
            // as Open3D does, would give the same mean to the last bit
            // but took 1.7x as long on bench/cloud's frame (the means
            // agree to 1e-12, test NeighbourGrid.*).
            std::nth_element(
                near.begin(), near.begin() + (kk - 1), near.begin() + m);
            std::copy(near.begin(), near.begin() + kk, best.begin());
            n = kk;
          }
        }
        auto scan = [&](uint32_t r0, uint32_t r1) {
          for (uint32_t t = r0; t < r1; ++t) {
            const cv::Point3d& q = g.sorted[t];
            const double dx = p.x - q.x, dy = p.y - q.y, dz = p.z - q.z;
            const double d2 = dx * dx + dy * dy + dz * dz;
            if (n == kk && d2 >= best[kk - 1]) continue;
            int j = n < kk ? n++ : kk - 1;
            while (j > 0 && best[j - 1] > d2) {
              best[j] = best[j - 1];
              --j;
            }
            best[j] = d2;
          }
        };
        if (n < kk) {
          for (const Range& r : block) {
            if (n == kk && Gap2(r, below, above) >= best[kk - 1]) continue;
            scan(r.begin, r.end);
          }
        }
        // The block holds every point closer than `reach`.
        double reach = 1e300;
        for (int a = 0; a < 3; ++a) {
          reach = std::min(reach, g.cell + std::min(below[a], above[a]));
        }
        if (!(n == kk && best[kk - 1] <= reach * reach)) {
          // Rare (sparse points, borders): the whole 5x5x5 block, then
          // the k-d tree.
          if (!have_wide) {
            wide.clear();
            for (int dz = -2; dz <= 2; ++dz) {
              for (int dy = -2; dy <= 2; ++dy) {
                for (int dx = -2; dx <= 2; ++dx) {
                  const int64_t id = g.Find(cc[0] + dx, cc[1] + dy, cc[2] + dz);
                  if (id >= 0) {
                    wide.push_back(
                        {g.start[id], g.start[id + 1], {dx, dy, dz}});
                  }
                }
              }
            }
            have_wide = true;
          }
          n = 0;
          for (const Range& r : wide) scan(r.begin, r.end);
          reach += g.cell;
        }
        if (n == kk && best[kk - 1] <= reach * reach) {
          mean[g.order[s]] = MeanOfRoots(best.data(), kk);
          prev_kth = std::sqrt(best[kk - 1]);
          prev = p;
          have_prev = true;
        } else {
          const std::lock_guard<std::mutex> lock(pending_mutex);
          pending.push_back(g.order[s]);
          have_prev = false;
        }
      }
    }
  });
  // The points two rings of cells could not answer (far outliers: 39 of
  // the demo's 183 k): a scan of the whole cloud each when they are few
  // (a k-d tree's build alone cost more), else the tree.
  if (pending.size() * points.size() <= 200'000'000) {
    ParallelFor(
        pending.size(),
        [&](std::size_t j) {
          const std::size_t i = pending[j];
          std::vector<double> best;
          best.reserve(static_cast<std::size_t>(kk));
          const cv::Point3d p(points[i].x, points[i].y, points[i].z);
          for (const cv::Point3f& qf : points) {
            const double dx = p.x - qf.x, dy = p.y - qf.y, dz = p.z - qf.z;
            const double d2 = dx * dx + dy * dy + dz * dz;
            if (best.size() == static_cast<std::size_t>(kk) &&
                d2 >= best.back()) {
              continue;
            }
            if (best.size() < static_cast<std::size_t>(kk)) best.push_back(d2);
            std::size_t m = best.size() - 1;
            while (m > 0 && best[m - 1] > d2) {
              best[m] = best[m - 1];
              --m;
            }
            best[m] = d2;
          }
          mean[i] = MeanOfRoots(best.data(), kk);
        },
        threads);
  } else {
    ParallelFor(
        pending.size(),
        [&](std::size_t j) { mean[pending[j]] = by_tree(pending[j]); },
        threads);
  }
  return mean;
}

std::vector<char> HasNeighboursWithin(const std::vector<cv::Point3f>& points,
                                      double radius_mm,
                                      int min_points,
                                      int threads) {
  std::vector<char> has(points.size(), 0);
  if (points.empty() || !(radius_mm > 0)) return has;
  const Bounds b = BoundsOf(points);
  const double r2 = radius_mm * radius_mm;
  const std::size_t need = static_cast<std::size_t>(min_points) + 1;
  if (!FitsGrid(b, radius_mm)) {
    TreeFallback fallback(points);
    ParallelFor(
        points.size(),
        [&](std::size_t i) {
          std::vector<int> index;
          std::vector<double> d2;
          has[i] = fallback.Tree().SearchRadius(
                       Eigen::Vector3d(points[i].x, points[i].y, points[i].z),
                       radius_mm,
                       index,
                       d2) >= static_cast<int>(need);
        },
        threads);
    return has;
  }
  // Cells as wide as the radius: the 27-cell block holds the whole sphere.
  const Grid g = BuildGrid(points, b, radius_mm);
  ForCellChunks(g.coords.size(), threads, [&](std::size_t c0, std::size_t c1) {
    std::vector<std::pair<uint32_t, uint32_t>> ranges;
    for (std::size_t c = c0; c < c1; ++c) {
      const auto& cc = g.coords[c];
      ranges.clear();
      ranges.emplace_back(g.start[c], g.start[c + 1]);  // own cell first
      for (int dz = -1; dz <= 1; ++dz) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            if (dx == 0 && dy == 0 && dz == 0) continue;
            const int64_t id = g.Find(cc[0] + dx, cc[1] + dy, cc[2] + dz);
            if (id >= 0) ranges.emplace_back(g.start[id], g.start[id + 1]);
          }
        }
      }
      for (uint32_t s = g.start[c]; s < g.start[c + 1]; ++s) {
        const cv::Point3d& p = g.sorted[s];
        std::size_t n = 0;
        for (const auto& [r0, r1] : ranges) {
          for (uint32_t t = r0; t < r1 && n < need; ++t) {
            const cv::Point3d& q = g.sorted[t];
            const double dx = p.x - q.x, dy = p.y - q.y, dz = p.z - q.z;
            n += dx * dx + dy * dy + dz * dz < r2;
          }
          if (n >= need) break;
        }
        has[g.order[s]] = n >= need;
      }
    }
  });
  return has;
}

}  // namespace stereocell::cloud

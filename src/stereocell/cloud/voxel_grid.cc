#include "stereocell/cloud/voxel_grid.h"

#include "stereocell/cloud/cell_table.h"
#include "stereocell/core/error.h"
#include "stereocell/core/parallel.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace stereocell::cloud {
namespace {

// 40 bytes: colour sums are exact in 32 bits (up to 16 M points a cell).
// Memory matters more than it seems: first-touch page faults cost 11 us a
// page on the development VM, and the cold voxel step was 4x its warm time
// with 56-byte sums grown by doubling.
struct Sum {
  double x = 0, y = 0, z = 0;
  uint32_t r = 0, g = 0, b = 0, n = 0;
  void Add(const Sum& o) {
    x += o.x;
    y += o.y;
    z += o.z;
    r += o.r;
    g += o.g;
    b += o.b;
    n += o.n;
  }
};

// The cell sums of a run of points, cells in order of their first point.
struct Partial {
  CellTable table;
  std::vector<uint64_t> keys;
  std::vector<Sum> sums;

  Sum& At(uint64_t key) {
    const uint32_t id = table.Insert(key);
    if (id == sums.size()) {
      sums.emplace_back();
      keys.push_back(key);
    }
    return sums[id];
  }
};

}  // namespace

PointSet VoxelDownsample(const PointSet& cloud, double voxel_mm) {
  if (!(voxel_mm > 0)) {
    throw InvalidConfiguration("voxel size must be positive, got " +
                               std::to_string(voxel_mm));
  }
  PointSet out;
  out.frame = cloud.frame;
  if (cloud.size() == 0) return out;
  double lo[3] = {cloud.points[0].x, cloud.points[0].y, cloud.points[0].z};
  double hi[3] = {lo[0], lo[1], lo[2]};
  for (const auto& p : cloud.points) {
    const double v[3] = {p.x, p.y, p.z};
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], v[k]);
      hi[k] = std::max(hi[k], v[k]);
    }
  }
  for (int k = 0; k < 3; ++k) {
    lo[k] -= 0.5 * voxel_mm;  // Open3D's voxel_min_bound
    if ((hi[k] - lo[k]) / voxel_mm >= static_cast<double>(kCellLimit - 1)) {
      throw InvalidInput("the cloud spans more than 2^21 voxels of " +
                         std::to_string(voxel_mm) + " mm along an axis");
    }
  }
  const bool colour = cloud.has_colours();
  // Two runs of points summed on two threads, then merged: 1.6x faster
  // than one pass on bench/cloud's frame. Neighbours in a scan often share
  // a cell, hence the last-cell shortcut.
  const std::size_t runs = cloud.size() >= 200000 ? 2 : 1;
  std::vector<Partial> partial(runs);
  ParallelFor(
      runs,
      [&](std::size_t r) {
        const std::size_t i0 = cloud.size() * r / runs;
        const std::size_t i1 = cloud.size() * (r + 1) / runs;
        Partial& part = partial[r];
        part.table = CellTable((i1 - i0) / 8);
        part.sums.reserve((i1 - i0) / 8);
        part.keys.reserve((i1 - i0) / 8);
        uint64_t last_key = ~uint64_t{0};
        Sum* s = nullptr;
        for (std::size_t i = i0; i < i1; ++i) {
          const cv::Point3f& p = cloud.points[i];
          // v >= lo: truncation is the floor (and 2x faster).
          const auto cell = [&](double v, int k) {
            return static_cast<int64_t>((v - lo[k]) / voxel_mm);
          };
          const uint64_t key =
              CellKey(cell(p.x, 0), cell(p.y, 1), cell(p.z, 2));
          if (key != last_key) {
            s = &part.At(key);
            last_key = key;
          }
          s->x += p.x;
          s->y += p.y;
          s->z += p.z;
          if (colour) {
            s->r += cloud.colours[i][0];
            s->g += cloud.colours[i][1];
            s->b += cloud.colours[i][2];
          }
          ++s->n;
        }
      },
      static_cast<int>(runs));
  Partial& all = partial[0];
  for (std::size_t r = 1; r < runs; ++r) {
    for (std::size_t c = 0; c < partial[r].sums.size(); ++c) {
      all.At(partial[r].keys[c]).Add(partial[r].sums[c]);
    }
  }
  out.points.reserve(all.sums.size());
  if (colour) out.colours.reserve(all.sums.size());
  for (const Sum& s : all.sums) {
    const double n = s.n;
    out.points.emplace_back(static_cast<float>(s.x / n),
                            static_cast<float>(s.y / n),
                            static_cast<float>(s.z / n));
    if (colour) {
      out.colours.emplace_back(cv::saturate_cast<uchar>(s.r / n),
                               cv::saturate_cast<uchar>(s.g / n),
                               cv::saturate_cast<uchar>(s.b / n));
    }
  }
  return out;
}

}  // namespace stereocell::cloud

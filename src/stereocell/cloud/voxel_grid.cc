#include "stereocell/cloud/voxel_grid.h"

#include "stereocell/core/error.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace stereocell::cloud {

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
  constexpr double kCells = 1 << 21;
  for (int k = 0; k < 3; ++k) {
    lo[k] -= 0.5 * voxel_mm;  // Open3D's voxel_min_bound
    if ((hi[k] - lo[k]) / voxel_mm >= kCells - 1) {
      throw InvalidInput("the cloud spans more than 2^21 voxels of " +
                         std::to_string(voxel_mm) + " mm along an axis");
    }
  }
  // Open addressing on 63-bit cell keys, grown to stay at most half full
  // (sized for the cells, not the points: a table sized for the points
  // missed the cache on every lookup and took 2x Open3D's time).
  constexpr uint64_t kEmpty = ~uint64_t{0};
  std::size_t capacity = 1024;
  std::vector<uint64_t> keys(capacity, kEmpty);
  std::vector<uint32_t> slots(capacity);
  auto hash = [](uint64_t m) {
    // splitmix64's finaliser: every key bit reaches the low bits (cells of
    // a table differ in few bits; a plain multiply, whose low bits see only
    // the key's low bits, clustered them: 3.3 s instead of 0.03 s).
    m = (m ^ (m >> 30)) * 0xBF58476D1CE4E5B9ULL;
    m = (m ^ (m >> 27)) * 0x94D049BB133111EBULL;
    return m ^ (m >> 31);
  };
  auto grow = [&] {
    std::vector<uint64_t> old_keys(capacity * 2, kEmpty);
    std::vector<uint32_t> old_slots(capacity * 2);
    old_keys.swap(keys);
    old_slots.swap(slots);
    capacity *= 2;
    for (std::size_t i = 0; i < old_keys.size(); ++i) {
      if (old_keys[i] == kEmpty) continue;
      std::size_t h = hash(old_keys[i]) & (capacity - 1);
      while (keys[h] != kEmpty) h = (h + 1) & (capacity - 1);
      keys[h] = old_keys[i];
      slots[h] = old_slots[i];
    }
  };
  struct Sum {
    double x = 0, y = 0, z = 0, r = 0, g = 0, b = 0;
    uint32_t n = 0;
  };
  std::vector<Sum> sums;
  const bool colour = cloud.has_colours();
  uint64_t last_key = kEmpty;
  uint32_t last_slot = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const cv::Point3f& p = cloud.points[i];
    const auto cell = [&](double v, int k) {
      return static_cast<uint64_t>(std::floor((v - lo[k]) / voxel_mm));
    };
    const uint64_t key =
        (cell(p.x, 0) << 42) | (cell(p.y, 1) << 21) | cell(p.z, 2);
    if (key != last_key) {  // neighbours in a scan often share a cell
      std::size_t h = hash(key) & (capacity - 1);
      while (keys[h] != kEmpty && keys[h] != key) h = (h + 1) & (capacity - 1);
      if (keys[h] == kEmpty) {
        keys[h] = key;
        slots[h] = static_cast<uint32_t>(sums.size());
        sums.emplace_back();
        last_slot = slots[h];
        if (2 * sums.size() > capacity) grow();
      } else {
        last_slot = slots[h];
      }
      last_key = key;
    }
    Sum& s = sums[last_slot];
    s.x += p.x;
    s.y += p.y;
    s.z += p.z;
    if (colour) {
      s.r += cloud.colours[i][0];
      s.g += cloud.colours[i][1];
      s.b += cloud.colours[i][2];
    }
    ++s.n;
  }
  out.points.reserve(sums.size());
  if (colour) out.colours.reserve(sums.size());
  for (const Sum& s : sums) {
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

// A hash table from 63-bit cell keys (three 21-bit cell coordinates) to
// dense ids 0, 1, 2, ... in order of insertion: open addressing with
// linear probing, kept at most half full. The voxel grid and the
// neighbour grid bucket points with it; it is several times faster than
// the std::unordered_map Open3D's voxel step uses (voxel_grid.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace stereocell::cloud {

inline constexpr int kCellBits = 21;
inline constexpr int64_t kCellLimit = int64_t{1} << kCellBits;

// The key of cell (x, y, z), each in [0, kCellLimit).
inline uint64_t CellKey(int64_t x, int64_t y, int64_t z) {
  return (static_cast<uint64_t>(x) << (2 * kCellBits)) |
         (static_cast<uint64_t>(y) << kCellBits) | static_cast<uint64_t>(z);
}

class CellTable {
 public:
  explicit CellTable(std::size_t expected = 0) {
    std::size_t capacity = 1024;
    while (capacity < 2 * expected) capacity *= 2;
    keys_.assign(capacity, kEmpty);
    ids_.resize(capacity);
  }

  // The id of `key`; a new key gets id size() (before the call).
  uint32_t Insert(uint64_t key) {
    std::size_t h = Slot(keys_, key);
    if (keys_[h] == key) return ids_[h];
    keys_[h] = key;
    const auto id = static_cast<uint32_t>(size_++);
    ids_[h] = id;
    if (2 * size_ > keys_.size()) Grow();
    return id;
  }

  // The id of `key`, or -1.
  int64_t Find(uint64_t key) const {
    const std::size_t h = Slot(keys_, key);
    return keys_[h] == key ? static_cast<int64_t>(ids_[h]) : -1;
  }

  std::size_t size() const { return size_; }

 private:
  static constexpr uint64_t kEmpty = ~uint64_t{0};

  static uint64_t Mix(uint64_t m) {
    // splitmix64's finaliser: every key bit reaches the low bits (cells
    // differ in few bits; a plain multiply, whose low bits see only the
    // key's low bits, clustered them: 3.3 s instead of 0.03 s).
    m = (m ^ (m >> 30)) * 0xBF58476D1CE4E5B9ULL;
    m = (m ^ (m >> 27)) * 0x94D049BB133111EBULL;
    return m ^ (m >> 31);
  }
  // Where `key` is, or the empty slot where it would go.
  static std::size_t Slot(const std::vector<uint64_t>& keys, uint64_t key) {
    const std::size_t mask = keys.size() - 1;
    std::size_t h = Mix(key) & mask;
    while (keys[h] != kEmpty && keys[h] != key) h = (h + 1) & mask;
    return h;
  }
  void Grow() {
    std::vector<uint64_t> keys(keys_.size() * 2, kEmpty);
    std::vector<uint32_t> ids(keys.size());
    for (std::size_t i = 0; i < keys_.size(); ++i) {
      if (keys_[i] == kEmpty) continue;
      const std::size_t h = Slot(keys, keys_[i]);
      keys[h] = keys_[i];
      ids[h] = ids_[i];
    }
    keys_.swap(keys);
    ids_.swap(ids);
  }

  std::vector<uint64_t> keys_;
  std::vector<uint32_t> ids_;
  std::size_t size_ = 0;
};

}  // namespace stereocell::cloud

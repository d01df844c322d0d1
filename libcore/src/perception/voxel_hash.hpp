// SPDX-License-Identifier: Apache-2.0
// A flat open-addressing hash from packed voxel coordinates to a dense index. The local
// map and the plane segmenter insert millions of keys per second; std::unordered_map's
// node allocations dominate there, this table does not allocate per key.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

namespace bimproj {

/// Packs integer voxel coordinates (each within +-2^20 voxels) into one key.
inline uint64_t voxel_key(int64_t x, int64_t y, int64_t z) {
  constexpr int64_t kBias = int64_t(1) << 20;
  constexpr uint64_t kMask = (uint64_t(1) << 21) - 1;
  return (uint64_t(x + kBias) & kMask) | ((uint64_t(y + kBias) & kMask) << 21) | ((uint64_t(z + kBias) & kMask) << 42);
}

/// Integer voxel coordinate of a metric value; coordinates must fit the +-2^20 range.
inline int64_t voxel_coord(double v, double inv_size) { return static_cast<int64_t>(std::floor(v * inv_size)); }

/// Largest |coordinate| [voxels] voxel_key can hold without wrapping.
constexpr int64_t kMaxVoxelCoord = (int64_t(1) << 20) - 1;

class VoxelHash {
 public:
  static constexpr uint32_t kNone = 0xFFFFFFFFu;

  void clear() {
    keys_.assign(keys_.size(), kEmpty);
    size_ = 0;
  }
  void reserve(size_t n) {
    size_t cap = 16;
    while (cap < 2 * n) cap <<= 1;
    if (cap > keys_.size()) rehash(cap);
  }
  size_t size() const { return size_; }

  /// Index stored for `key`, or kNone.
  uint32_t find(uint64_t key) const {
    if (keys_.empty()) return kNone;
    const size_t mask = keys_.size() - 1;
    for (size_t i = mix(key) & mask;; i = (i + 1) & mask) {
      if (keys_[i] == key) return vals_[i];
      if (keys_[i] == kEmpty) return kNone;
    }
  }

  /// Inserts key -> value if absent; returns the stored value (existing or new).
  uint32_t insert(uint64_t key, uint32_t value) {
    if (2 * (size_ + 1) > keys_.size()) rehash(keys_.empty() ? 64 : 2 * keys_.size());
    const size_t mask = keys_.size() - 1;
    for (size_t i = mix(key) & mask;; i = (i + 1) & mask) {
      if (keys_[i] == key) return vals_[i];
      if (keys_[i] == kEmpty) {
        keys_[i] = key;
        vals_[i] = value;
        ++size_;
        return value;
      }
    }
  }

 private:
  static constexpr uint64_t kEmpty = ~uint64_t(0);  // never produced by voxel_key (top bit unused)
  static size_t mix(uint64_t k) {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    return static_cast<size_t>(k);
  }
  void rehash(size_t cap) {
    std::vector<uint64_t> ok;
    std::vector<uint32_t> ov;
    ok.swap(keys_);
    ov.swap(vals_);
    keys_.assign(cap, kEmpty);
    vals_.assign(cap, 0);
    size_ = 0;
    for (size_t i = 0; i < ok.size(); ++i)
      if (ok[i] != kEmpty) insert(ok[i], ov[i]);
  }
  std::vector<uint64_t> keys_;
  std::vector<uint32_t> vals_;
  size_t size_ = 0;
};

}  // namespace bimproj

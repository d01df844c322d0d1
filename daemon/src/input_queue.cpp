// SPDX-License-Identifier: Apache-2.0
#include "input_queue.hpp"

#include <bimproj/lidar_scan_t.hpp>
#include <cstring>

namespace bimprojd {

bool InputQueue::push(Input kind, const void* data, size_t size, Item* shed) {
  bool shed_one = false;
  if (kind == Input::kScan && scans_ >= max_scans_) {
    for (auto it = q_.begin(); it != q_.end(); ++it) {
      if (it->kind != Input::kScan) continue;
      *shed = std::move(*it);
      q_.erase(it);
      --scans_;
      shed_one = true;
      break;
    }
  }
  Item item;
  item.kind = kind;
  const auto* b = static_cast<const uint8_t*>(data);
  item.bytes.assign(b, b + size);
  q_.push_back(std::move(item));
  if (kind == Input::kScan) ++scans_;
  return shed_one;
}

bool InputQueue::pop(Item* out) {
  if (q_.empty()) return false;
  *out = std::move(q_.front());
  q_.pop_front();
  if (out->kind == Input::kScan) --scans_;
  return true;
}

bool peek_scan_seq(const void* data, size_t size, int64_t* seq) {
  // lidar_scan_t on the wire: 8-byte fingerprint, int64 utime, int64 seq (big-endian), ...
  if (size < 24) return false;
  const auto* b = static_cast<const uint8_t*>(data);
  uint64_t fp = 0, s = 0;
  for (int i = 0; i < 8; ++i) fp = (fp << 8) | b[i];
  if (fp != static_cast<uint64_t>(bimproj::lidar_scan_t::getHash())) return false;
  for (int i = 16; i < 24; ++i) s = (s << 8) | b[i];
  *seq = static_cast<int64_t>(s);
  return true;
}

}  // namespace bimprojd

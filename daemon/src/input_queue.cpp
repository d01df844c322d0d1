// SPDX-License-Identifier: Apache-2.0
#include "input_queue.hpp"

#include <bimproj/lidar_scan_t.hpp>
#include <bimproj/odometry_t.hpp>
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
  if (kind == Input::kOdometry) item.has_odom_utime = peek_odometry_utime(data, size, &item.odom_utime);
  if (kind == Input::kScan) item.has_scan_utime = peek_scan_utime(data, size, &item.scan_utime);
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

bool InputQueue::newest_waiting_odometry(int64_t* utime) const {
  bool any = false;
  for (const Item& it : q_) {
    if (it.kind != Input::kOdometry || !it.has_odom_utime) continue;
    if (!any || it.odom_utime > *utime) *utime = it.odom_utime;
    any = true;
  }
  return any;
}

bool InputQueue::newest_waiting_scan(int64_t* utime) const {
  bool any = false;
  for (const Item& it : q_) {
    if (it.kind != Input::kScan || !it.has_scan_utime) continue;
    if (!any || it.scan_utime > *utime) *utime = it.scan_utime;
    any = true;
  }
  return any;
}

namespace {

// Big-endian int64 at `off` of an LCM message whose 8-byte fingerprint is `hash`.
bool peek_i64(const void* data, size_t size, int64_t hash, size_t off, int64_t* out) {
  if (size < off + 8) return false;
  const auto* b = static_cast<const uint8_t*>(data);
  uint64_t fp = 0, v = 0;
  for (int i = 0; i < 8; ++i) fp = (fp << 8) | b[i];
  if (fp != static_cast<uint64_t>(hash)) return false;
  for (size_t i = off; i < off + 8; ++i) v = (v << 8) | b[i];
  *out = static_cast<int64_t>(v);
  return true;
}

}  // namespace

bool peek_odometry_utime(const void* data, size_t size, int64_t* utime) {
  // odometry_t on the wire: 8-byte fingerprint, int64 utime (big-endian), ...
  return peek_i64(data, size, bimproj::odometry_t::getHash(), 8, utime);
}

bool peek_scan_utime(const void* data, size_t size, int64_t* utime) {
  // lidar_scan_t on the wire: 8-byte fingerprint, int64 utime (big-endian), ...
  return peek_i64(data, size, bimproj::lidar_scan_t::getHash(), 8, utime);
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

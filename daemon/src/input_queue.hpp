// SPDX-License-Identifier: Apache-2.0
// The poll loop's inbox and its load-shedding rule (DESIGN.md §5, daemon/README.md "Load").
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

namespace bimprojd {

/// What a queued message is; the loop hands each kind to its handler.
enum class Input : uint8_t { kScan, kOdometry, kSiteMap, kPlan, kCommand };

/// Every message of the daemon's own subscriptions is copied here by an LCM handler that does
/// nothing else, and the loop handles them from here in arrival order. So LCM's per-channel
/// queues - which, when full, drop the *newest* message of their channel, a command as readily as
/// a sweep - are emptied on every loop iteration however long one sweep takes to map. Only
/// LIDAR_SCAN is ever shed: when a sweep arrives while `max_scans` already wait, the oldest
/// waiting sweep goes (the newest says most about where the robot is now). Odometry, commands,
/// site maps and plans are never shed: they are small or rare, and the loop handles every one of
/// them before the next sweep.
class InputQueue {
 public:
  struct Item {
    Input kind = Input::kScan;
    std::vector<uint8_t> bytes;
    int64_t odom_utime = 0;  ///< kOdometry: the utime read from the bytes (peek_odometry_utime), else 0
    bool has_odom_utime = false;
    int64_t scan_utime = 0;  ///< kScan: the utime read from the bytes (peek_scan_utime), else 0
    bool has_scan_utime = false;
  };

  explicit InputQueue(size_t max_scans) : max_scans_(max_scans < 1 ? 1 : max_scans) {}

  /// Queues a copy of `size` bytes. True when that shed the oldest waiting sweep, which is
  /// then moved into *shed.
  bool push(Input kind, const void* data, size_t size, Item* shed);
  /// The oldest item, in arrival order; false when empty.
  bool pop(Item* out);

  bool empty() const { return q_.empty(); }
  size_t size() const { return q_.size(); }
  size_t scans() const { return scans_; }
  size_t max_scans() const { return max_scans_; }
  /// The newest utime among the odometry messages still waiting (read from their bytes, not yet
  /// decoded or checked); false when none waits. The gate holds the pose it lights with against
  /// this: a pose older than what the robot has already said is stale even before the loop has
  /// worked through its backlog (issue 13: lit with a pose 1.1 s behind the waiting odometry).
  /// Only messages still queued count, so a bad one stops counting once handled.
  bool newest_waiting_odometry(int64_t* utime) const;
  /// The same for the sweeps still waiting (their utime: the sweep's first point). "Now" is the
  /// newest sweep or odometry utime handled; a sweep waiting behind the backlog, during an
  /// odometry gap above all, says time has moved on as much as a handled one would.
  bool newest_waiting_scan(int64_t* utime) const;

 private:
  std::deque<Item> q_;
  size_t scans_ = 0;
  size_t max_scans_;
};

/// The `seq` of an encoded lidar_scan_t without decoding it (the fingerprint is checked);
/// false when the bytes are too short or of another type.
bool peek_scan_seq(const void* data, size_t size, int64_t* seq);

/// The `utime` of an encoded lidar_scan_t without decoding it (the fingerprint is checked).
bool peek_scan_utime(const void* data, size_t size, int64_t* utime);

/// The `utime` of an encoded odometry_t without decoding it (the fingerprint is checked);
/// false when the bytes are too short or of another type.
bool peek_odometry_utime(const void* data, size_t size, int64_t* utime);

}  // namespace bimprojd

// SPDX-License-Identifier: Apache-2.0
// LIDAR_SCAN sequence accounting (STATUS.msgs_dropped): sweeps missing from the sensor's `seq`
// were lost before the daemon, except those the daemon itself shed unread by a load rule
// (input_queue.hpp), which were counted as shed when it shed them and must not count twice.
#pragma once

#include <cstddef>
#include <cstdint>
#include <set>

namespace bimprojd {

class ScanSequence {
 public:
  enum class Step {
    kFirst,      ///< the first sweep seen
    kNext,       ///< after the one before; *lost says how many went missing in between
    kDuplicate,  ///< the same seq again: not taken
    kRestart,    ///< a backward or huge jump (more than kMaxGap): a sensor restart, not drops
  };
  /// A larger forward gap is taken as a restart: a billion "lost" sweeps would say nothing.
  static constexpr int64_t kMaxGap = 100000;

  /// A sweep shed unread: its seq is no gap. At most kMaxShed seqs are remembered (the oldest go)
  /// whatever the seqs say.
  static constexpr size_t kMaxShed = 4096;
  void shed(int64_t seq);

  /// Takes a decoded sweep's seq (unless kDuplicate); `*lost` = sweeps missing before it that were
  /// not shed here (0 unless kNext).
  Step take(int64_t seq, int64_t* lost);

  bool has_last() const { return have_last_; }
  int64_t last() const { return last_; }

 private:
  bool have_last_ = false;
  int64_t last_ = 0;
  std::set<int64_t> shed_;
};

}  // namespace bimprojd

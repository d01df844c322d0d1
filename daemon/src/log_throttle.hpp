// SPDX-License-Identifier: Apache-2.0
// Rate limits for the journal: a kind of event that can repeat at bus rate (a rejected message,
// a shed sweep, a failed render, a wait on coverage) writes at most one line per period and
// counts the ones it did not write, so a flood cannot fill the journal and the line that is
// written says how many were left out.
#pragma once

#include <cstdint>

namespace bimprojd {

class LogThrottle {
 public:
  explicit LogThrottle(int64_t period_us) : period_us_(period_us) {}

  /// An event at now_us (any one clock, used consistently): true when its line is to be written
  /// (the first event, or period_us after the last line written); then *suppressed, if given, is
  /// the number of events not written since that line. False counts the event as suppressed.
  bool due(int64_t now_us, int64_t* suppressed = nullptr) {
    if (written_ && now_us - last_us_ < period_us_) {
      ++suppressed_;
      return false;
    }
    if (suppressed) *suppressed = suppressed_;
    written_ = true;
    last_us_ = now_us;
    suppressed_ = 0;
    return true;
  }

 private:
  int64_t period_us_;
  bool written_ = false;
  int64_t last_us_ = 0;
  int64_t suppressed_ = 0;
};

}  // namespace bimprojd

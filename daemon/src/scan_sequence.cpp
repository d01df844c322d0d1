// SPDX-License-Identifier: Apache-2.0
#include "scan_sequence.hpp"

#include <iterator>

namespace bimprojd {

void ScanSequence::shed(int64_t seq) {
  shed_.insert(seq);
  if (shed_.size() > kMaxShed) shed_.erase(shed_.begin());
}

ScanSequence::Step ScanSequence::take(int64_t seq, int64_t* lost) {
  *lost = 0;
  Step step = Step::kFirst;
  if (have_last_) {
    if (seq == last_) return Step::kDuplicate;
    const int64_t gap = seq > last_ ? seq - last_ - 1 : -1;
    if (gap >= 0 && gap <= kMaxGap) {
      // The sweeps in the gap that a load rule shed were counted when it shed them.
      const auto own = std::distance(shed_.upper_bound(last_), shed_.lower_bound(seq));
      *lost = gap - static_cast<int64_t>(own);
      step = Step::kNext;
    } else {
      shed_.clear();
      step = Step::kRestart;
    }
  }
  shed_.erase(shed_.begin(), shed_.upper_bound(seq));
  have_last_ = true;
  last_ = seq;
  return step;
}

}  // namespace bimprojd

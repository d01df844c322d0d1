// SPDX-License-Identifier: Apache-2.0
// Applying the camera check's pose refinement (check.refine_apply, docs/camera-check.md "In the
// daemon"): once per goal, a check whose outlines failed may turn its refined T_bim_projector
// into a projector correction C (in the projector frame, so the head may sway and odometry move
// on); the goal's next frames are rendered at T_bim_base * T_base_projector * C, and the next
// check of such a frame decides what stays lit. Pure bookkeeping and the decision rule: the
// loop owns rendering, blanking and publishing.
#pragma once

#include <cstdint>
#include <set>
#include <string>

#include <bimproj/layout_check_t.hpp>

namespace bimprojd {

class ProjectorCorrection {
 public:
  enum class Phase { kNone, kApplied, kDone };

  /// Forget the correction (the goal's items were loaded again: another goal or plan). What
  /// one stand's items constrain need not hold at another's, so nothing carries over.
  void reset();
  Phase phase() const { return phase_; }
  /// C (row-major 4x4): identity when none.
  const double* C() const { return C_; }
  /// Bumped whenever C changes: a lit frame remembers the epoch it was rendered with.
  int64_t epoch() const { return epoch_; }

  struct Decision {
    bool apply = false;
    std::string note;           // why not, or what is applied
    std::set<uint32_t> reshow;  // failed items the refined pose is predicted to put right
  };
  /// Whether the refinement of check `m` (of a frame rendered with no correction, T_frame) is
  /// to be applied: it must exist (libcore: enough samples, something constrained, within
  /// max_correction), explain what was measured (its worst sample residual at the refined pose
  /// at most half of `max_error_mm`) and put at least one failed item within half the limit.
  static Decision decide(const bimproj::layout_check_t& m, double max_error_mm);
  /// C = T_frame^-1 * T_refined; phase kApplied.
  void apply(const double T_frame[16], const double T_refined[16]);
  /// The check of a corrected frame came back: no further refinement at this goal.
  void verified() { phase_ = Phase::kDone; }

 private:
  Phase phase_ = Phase::kNone;
  double C_[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  int64_t epoch_ = 0;
};

}  // namespace bimprojd

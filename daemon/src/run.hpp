// SPDX-License-Identifier: Apache-2.0
// The book of one autonomous run (the `run` command, daemon/README.md "Runs"): the order the plan's
// goals are taken in (plan order, then each failed goal once more), what happened at each, and the
// summary published at the end. Pure bookkeeping: the Daemon drives the robot and tells it events.
// The book is kept on disk (serialize / parse, DESIGN.md §5) so that a run cut by a crash or a
// restart goes on where it was once the daemon is back and has the same plan again.
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include <bimproj/plan_t.hpp>
#include <bimproj/run_summary_t.hpp>

namespace bimprojd {

struct RunGoal {
  std::string id;
  int8_t outcome = bimproj::run_goal_t::OUTCOME_NOT_RUN;
  std::string reason;
  int attempts = 0;
  // Message time of each step of the current attempt [us]; 0 = not reached.
  int64_t goto_us = 0, arrival_us = 0, relocalized_us = 0, lit_us = 0, done_us = 0;
  double compute_s = 0;     ///< re-localisation calls + first lit render since arrival [s, monotonic]
  double relocalize_s = 0;  ///< the accepted re-localisation call [s, monotonic]
  double render_s = 0;      ///< the first lit frame's render [s, monotonic]
  double reloc_rms = 0, reloc_inlier_ratio = 0, reloc_distance_mean = 0, reloc_distance_max = 0;
  int32_t reloc_planes_matched = 0, reloc_planes_detected = 0;
};

class RunBook {
 public:
  /// A new run over the plan's goals, in plan order.
  void start(int64_t run_id, const bimproj::plan_t& plan, int64_t now_us);
  bool active() const { return active_; }
  int64_t run_id() const { return run_id_; }
  const std::string& plan_id() const { return plan_id_; }
  int64_t start_us() const { return start_us_; }
  /// A run commanded before any message time existed starts its clock at the first one.
  void set_start(int64_t now_us) { start_us_ = now_us; }
  void set_aligned(int64_t now_us) {
    if (aligned_us_ == 0) aligned_us_ = now_us;
  }
  bool aligned() const { return aligned_us_ != 0; }

  /// Takes the next goal to attempt (first pass in plan order, then every goal that failed on
  /// its first attempt, once) and starts its attempt; nullptr when there is none left.
  RunGoal* begin_next(int64_t now_us);
  /// The goal being attempted, or nullptr.
  RunGoal* current() { return current_ < 0 ? nullptr : &goals_[static_cast<size_t>(current_)]; }
  const RunGoal* current() const { return current_ < 0 ? nullptr : &goals_[static_cast<size_t>(current_)]; }
  /// Ends the current attempt with `outcome` (run_goal_t.OUTCOME_*).
  void end_current(int8_t outcome, const std::string& reason, int64_t now_us);

  /// Ends the run: the goals not reached keep OUTCOME_NOT_RUN. `outcome` < 0 = COMPLETE or
  /// PARTIAL from the goals. Returns the summary to publish.
  bimproj::run_summary_t finish(int outcome, const std::string& reason, const std::string& site_id, int64_t now_us);

  /// The book as text (one line per field, strings length-prefixed), for the state file.
  std::string serialize() const;
  /// Reads what serialize wrote; false with a message when the text is not a run book (the
  /// book is left unchanged).
  static bool parse(const std::string& text, RunBook* out, std::string* error);
  /// After a restart: the attempt that was cut short does not count (its goal goes back to the
  /// front of the queue with its earlier attempts); the run is active again.
  void resume();
  /// Restarts this run has been resumed across.
  int restarts() const { return restarts_; }
  /// The goal the interrupted attempt was on ("" = none), as resume() will take it again.
  std::string interrupted_goal() const;
  size_t num_goals() const { return goals_.size(); }
  const RunGoal& goal(size_t i) const { return goals_[i]; }

 private:
  bool active_ = false;
  bool retry_pass_ = false;
  int64_t run_id_ = 0, start_us_ = 0, aligned_us_ = 0;
  std::string plan_id_;
  std::vector<RunGoal> goals_;
  std::deque<int> queue_;
  int current_ = -1;
  int restarts_ = 0;
};

const char* run_goal_outcome_name(int8_t outcome);
const char* run_outcome_name(int8_t outcome);

}  // namespace bimprojd

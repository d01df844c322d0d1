// SPDX-License-Identifier: Apache-2.0
// The autonomous run (run.hpp): started by `run`, stepped on every loop iteration in message
// time, each goal ended by its light, its timeout or `next`; its book is kept on disk.
#include "daemon.hpp"

#include <systemd/sd-daemon.h>

#include <bimproj/run_summary_t.hpp>

#include "log.hpp"

namespace bimprojd {

void Daemon::resolve_pending_run(const std::string& why_not) {
  if (!have_pending_run_) return;
  have_pending_run_ = false;
  run_ = std::move(pending_run_);
  pending_run_ = RunBook{};
  run_.resume();  // the cut attempt is not counted in the summary either
  end_run(bimproj::run_summary_t::OUTCOME_ABORTED, "not resumed after a restart: " + why_not);
}

void Daemon::save_run() {
  std::string e;
  const bool ok = run_.active() ? store_.save_run(run_.serialize(), &e) : store_.remove_run(&e);
  if (!ok) logf(SD_WARNING, "run book: %s (a restart would not resume this run)", e.c_str());
}

// Ends the current goal: the robot is stopped there (a failed stand also leaves FAULT: the run's
// reason says why) and the next goal is taken on the next step.
void Daemon::end_goal(int8_t outcome, const std::string& reason) {
  RunGoal* g = run_.current();
  if (!g) return;
  const std::string id = g->id;
  run_.end_current(outcome, reason, now_us_);
  logf(outcome == bimproj::run_goal_t::OUTCOME_PROJECTED ? SD_INFO : SD_NOTICE, "run %lld: goal %s %s%s%s",
       (long long)run_.run_id(), id.c_str(), run_goal_outcome_name(outcome), reason.empty() ? "" : ": ",
       reason.c_str());
  if (state_ == State::kNavigating) publish_nav_goal(true);
  goal_id_.clear();
  reloc_ok_ = false;
  set_state(resting_state(), "run: goal " + id + " " + run_goal_outcome_name(outcome));
  run_phase_ = RunPhase::kNextGoal;
  save_run();
}

void Daemon::end_run(int outcome, const std::string& reason) {
  if (!run_.active()) return;
  RunGoal* g = run_.current();
  if (g) {
    // The goal in hand when the run is cut short: lit = it was projected; otherwise not run.
    if (g->lit_us) run_.end_current(bimproj::run_goal_t::OUTCOME_PROJECTED, "", now_us_);
    else run_.end_current(bimproj::run_goal_t::OUTCOME_NOT_RUN, "run ended: " + reason, now_us_);
  }
  const bimproj::run_summary_t s = run_.finish(outcome, reason, site_id_, now_us_);
  for (const auto& x : s.goals)
    logf(SD_INFO, "run %lld: goal %s: %s%s%s (attempts %d, arrival to light %.3f s, computation %.3f s, lit %.1f s)",
         (long long)s.run_id, x.goal_id.c_str(), run_goal_outcome_name(x.outcome), x.reason.empty() ? "" : ": ",
         x.reason.c_str(), x.attempts, x.arrival_to_light_s, x.compute_s, x.lit_s);
  const std::string resumed = s.restarts ? "; resumed across " + std::to_string(s.restarts) + " restart(s)" : "";
  logf(SD_NOTICE, "run %lld %s: %d of %d goals projected%s%s%s", (long long)s.run_id, run_outcome_name(s.outcome),
       s.goals_projected, s.num_goals, s.reason.empty() ? "" : "; ", s.reason.c_str(), resumed.c_str());
  out_->run_summary(s);
  save_run();  // the run has ended: nothing to resume
  // The run's goal ends with it, whatever ended the run: no goal of a finished run is left
  // navigating or lit.
  if (state_ == State::kNavigating) publish_nav_goal(true);
  goal_id_.clear();
  reloc_ok_ = false;
  set_state(resting_state(), "run " + std::to_string(s.run_id) + " " + run_outcome_name(s.outcome));
  status_dirty_ = true;
}

void Daemon::step_run() {
  if (!run_.active()) return;
  using G = bimproj::run_goal_t;
  // Every run time is message time: until the robot's first message there is no clock to time
  // goals or the alignment against, so the run waits.
  if (now_us_ == 0) return;
  if (run_.start_us() == 0) run_.set_start(now_us_);
  if (run_phase_ == RunPhase::kAligning) {
    if (!aligned_) {
      if (static_cast<double>(now_us_ - run_.start_us()) > cfg_.run_align_timeout_s * 1e6)
        end_run(bimproj::run_summary_t::OUTCOME_ABORTED,
                "not aligned within run.align_timeout_s" +
                    (last_error_.empty() ? "" : " (last error: " + last_error_ + ")"));
      return;
    }
    if (plan_.site_id != site_id_) {
      end_run(bimproj::run_summary_t::OUTCOME_ABORTED,
              "plan is for site " + plan_.site_id + ", aligned to " + site_id_);
      return;
    }
    run_.set_aligned(now_us_);
    run_phase_ = RunPhase::kNextGoal;
  }
  // Goals whose goto is refused outright end at once; the loop takes the next one.
  while (run_phase_ == RunPhase::kNextGoal) {
    RunGoal* g = run_.begin_next(now_us_);
    if (!g) {
      end_run(-1, "");
      return;
    }
    std::string why;
    if (cmd_goto(g->id, &why)) {
      logf(SD_INFO, "run %lld: goal %s (attempt %d)", (long long)run_.run_id(), g->id.c_str(), g->attempts);
      run_phase_ = RunPhase::kAtGoal;
      save_run();
    } else {
      end_goal(G::OUTCOME_FAILED, "goto refused: " + why);
    }
  }
  RunGoal* g = run_.current();
  if (!g) return;
  if (state_ == State::kFault) {
    end_goal(G::OUTCOME_FAILED, last_error_.empty() ? "fault at the stand" : last_error_);
    return;
  }
  if (!g->lit_us && static_cast<double>(now_us_ - g->goto_us) > cfg_.run_goal_timeout_s * 1e6) {
    end_goal(G::OUTCOME_FAILED, std::string("not lit within run.goal_timeout_s (state ") + state_name(state_) + ")" +
                                    (last_error_.empty() ? "" : ": " + last_error_));
    return;
  }
  // run.hold_s counts from the first light at this stand; 0 = until `next`.
  if (g->lit_us && cfg_.run_hold_s > 0 && static_cast<double>(now_us_ - g->lit_us) >= cfg_.run_hold_s * 1e6)
    end_goal(G::OUTCOME_PROJECTED, "");
}

}  // namespace bimprojd

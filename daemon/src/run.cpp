// SPDX-License-Identifier: Apache-2.0
#include "run.hpp"

namespace bimprojd {

using G = bimproj::run_goal_t;
using S = bimproj::run_summary_t;

const char* run_goal_outcome_name(int8_t o) {
  switch (o) {
    case G::OUTCOME_PROJECTED: return "projected";
    case G::OUTCOME_FAILED: return "failed";
    case G::OUTCOME_SKIPPED: return "skipped";
    case G::OUTCOME_NOT_RUN: return "not run";
  }
  return "?";
}

const char* run_outcome_name(int8_t o) {
  switch (o) {
    case S::OUTCOME_COMPLETE: return "complete";
    case S::OUTCOME_PARTIAL: return "partial";
    case S::OUTCOME_STOPPED: return "stopped";
    case S::OUTCOME_ABORTED: return "aborted";
  }
  return "?";
}

void RunBook::start(int64_t run_id, const bimproj::plan_t& plan, int64_t now_us) {
  *this = RunBook{};
  active_ = true;
  run_id_ = run_id;
  start_us_ = now_us;
  plan_id_ = plan.plan_id;
  for (size_t i = 0; i < plan.goals.size(); ++i) {
    RunGoal g;
    g.id = plan.goals[i].id;
    goals_.push_back(g);
    queue_.push_back(static_cast<int>(i));
  }
}

RunGoal* RunBook::begin_next(int64_t now_us) {
  current_ = -1;
  if (queue_.empty() && !retry_pass_) {
    // The retry pass: each goal that failed once gets one more attempt, in plan order. A goal
    // skipped with `next` was the operator's choice and is not retried.
    retry_pass_ = true;
    for (size_t i = 0; i < goals_.size(); ++i)
      if (goals_[i].outcome == G::OUTCOME_FAILED && goals_[i].attempts == 1) queue_.push_back(static_cast<int>(i));
  }
  if (queue_.empty()) return nullptr;
  current_ = queue_.front();
  queue_.pop_front();
  RunGoal& g = goals_[static_cast<size_t>(current_)];
  const int attempts = g.attempts + 1;
  const std::string id = g.id;
  g = RunGoal{};  // a retry's times and figures are its own
  g.id = id;
  g.attempts = attempts;
  g.goto_us = now_us;
  return &g;
}

void RunBook::end_current(int8_t outcome, const std::string& reason, int64_t now_us) {
  RunGoal* g = current();
  if (!g) return;
  g->outcome = outcome;
  g->reason = reason;
  g->done_us = now_us;
  current_ = -1;
}

bimproj::run_summary_t RunBook::finish(int outcome, const std::string& reason, const std::string& site_id, int64_t now_us) {
  S s{};
  s.utime = now_us;
  s.run_id = run_id_;
  s.plan_id = plan_id_;
  s.site_id = site_id;
  s.reason = reason.substr(0, 1000);
  s.start_utime = start_us_;
  s.aligned_utime = aligned_us_;
  int projected = 0;
  for (const RunGoal& g : goals_) {
    G m{};
    m.goal_id = g.id;
    m.outcome = g.outcome;
    m.reason = g.reason.substr(0, 1000);
    m.attempts = g.attempts;
    m.goto_utime = g.goto_us;
    m.arrival_utime = g.arrival_us;
    m.relocalized_utime = g.relocalized_us;
    m.lit_utime = g.lit_us;
    m.done_utime = g.done_us;
    m.arrival_to_light_s = g.lit_us && g.arrival_us ? double(g.lit_us - g.arrival_us) * 1e-6 : 0.0;
    m.compute_s = g.lit_us ? g.compute_s : 0.0;
    m.relocalize_s = g.relocalize_s;
    m.render_s = g.render_s;
    m.lit_s = g.lit_us && g.done_us > g.lit_us ? double(g.done_us - g.lit_us) * 1e-6 : 0.0;
    m.reloc_rms = g.reloc_rms;
    m.reloc_inlier_ratio = g.reloc_inlier_ratio;
    m.reloc_planes_matched = g.reloc_planes_matched;
    m.reloc_planes_detected = g.reloc_planes_detected;
    m.reloc_distance_mean = g.reloc_distance_mean;
    m.reloc_distance_max = g.reloc_distance_max;
    if (g.outcome == G::OUTCOME_PROJECTED) ++projected;
    s.goals.push_back(std::move(m));
  }
  s.num_goals = static_cast<int32_t>(s.goals.size());
  s.goals_projected = projected;
  s.outcome = outcome >= 0 ? static_cast<int8_t>(outcome)
                           : (projected == s.num_goals ? S::OUTCOME_COMPLETE : S::OUTCOME_PARTIAL);
  active_ = false;
  current_ = -1;
  queue_.clear();
  return s;
}

}  // namespace bimprojd

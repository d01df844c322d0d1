// SPDX-License-Identifier: Apache-2.0
// Commands: a signed COMMAND the rules of commands.hpp let through is carried out here.
#include "daemon.hpp"

#include <systemd/sd-daemon.h>

#include <bimproj/alignment_t.hpp>
#include <bimproj/command_ack_t.hpp>
#include <bimproj/run_summary_t.hpp>

#include "log.hpp"
#include "pose_math.hpp"
#include "zone.hpp"

namespace bimprojd {

void Daemon::handle_command(const bimproj::command_t& c) {
  const Verb verb = parse_verb(c.verb);
  const std::string goal = command_goal(c);
  std::string why = admission_refusal(verb, command_facts());
  const bool ok = why.empty() && run_verb(verb, c, goal, &why);
  if (ok && verb == Verb::kAlign && job_ == Job::kAlign) {
    // Answered when the alignment ends (finish_alignment), with its outcome.
    job_cmd_ = c;
    job_cmd_pending_ = true;
    status_dirty_ = true;
    return;
  }
  if (!ok) {
    set_error("command '" + c.verb.substr(0, 32) + (goal.empty() ? "" : " " + goal) + "' refused: " + why);
    logf(SD_WARNING, "%s", last_error_.c_str());
  } else {
    logf(SD_INFO, "command '%s%s%s' (key %s) accepted; state %s", c.verb.c_str(), goal.empty() ? "" : " ", goal.c_str(),
         c.key_id.c_str(), state_name(state_));
  }
  publish_ack(c, ok ? bimproj::command_ack_t::RESULT_ACCEPTED : bimproj::command_ack_t::RESULT_REFUSED, why,
              ok && verb == Verb::kRun ? run_.run_id() : 0);
  status_dirty_ = true;
}

bool Daemon::run_verb(Verb verb, const bimproj::command_t& c, const std::string& goal, std::string* why) {
  switch (verb) {
    case Verb::kAlign: return cmd_align(c.args, why);
    case Verb::kGoto: return cmd_goto(goal, why);
    case Verb::kProject: return cmd_project(why);
    case Verb::kRelocalize: return cmd_relocalize(why);
    case Verb::kRun: return cmd_run(c.nonce, why);
    case Verb::kNext: return cmd_next(why);
    case Verb::kReset: cmd_reset(); return true;
    case Verb::kStop:
      resolve_pending_run("stop command");
      if (run_.active()) end_run(bimproj::run_summary_t::OUTCOME_STOPPED, "stop command");
      cmd_stop();
      return true;
    case Verb::kBlank:
      if (run_.active()) end_run(bimproj::run_summary_t::OUTCOME_STOPPED, "blank command");
      if (at_stand(state_)) set_state(resting_state(), "blank command");
      return true;
    case Verb::kResend:
      if (state_ == State::kNavigating) publish_nav_goal(false);
      status_dirty_ = true;
      return true;
    case Verb::kUnknown: break;
  }
  *why = precondition_refusal(verb, goal, command_facts());
  return false;
}

CommandFacts Daemon::command_facts() const {
  CommandFacts f;
  f.state = state_;
  f.aligned = aligned_;
  f.have_site_map = site_map_ != nullptr;
  f.site_id = site_id_;
  f.have_plan = have_plan_;
  f.plan_id = plan_.plan_id;
  f.plan_site_id = plan_.site_id;
  f.plan_goals = plan_.goals.size();
  f.aligning = job_ == Job::kAlign;
  f.worker_busy = worker_.busy();
  f.checking = job_ == Job::kCheck;
  f.goal_id = goal_id_;
  f.run_active = run_.active();
  f.run_id = run_.run_id();
  f.run_at_goal = run_phase_ == RunPhase::kAtGoal && run_.current();
  f.last_error = last_error_;
  return f;
}

bool Daemon::cmd_align(const std::vector<std::string>& args, std::string* why) {
  AlignHint hint;
  if (!parse_align_hint(args, &hint, why)) return false;
  explorer_.rearm();  // an operator asking to align may let the robot explore again
  disamb_.rearm();
  *why = precondition_refusal(Verb::kAlign, "", command_facts());
  if (!why->empty()) return false;
  // The hint replaces any earlier one (an `align` without near= drops it) and stays for the
  // automatic attempts that follow, until an alignment is accepted.
  const AlignHint before = hint_;
  hint_ = hint;
  if (!start_alignment(bimproj::alignment_t::TRIGGER_COMMAND, why)) {
    hint_ = before;
    return false;
  }
  return true;
}

bool Daemon::cmd_goto(const std::string& goal_id, std::string* why) {
  *why = precondition_refusal(Verb::kGoto, goal_id, command_facts());
  if (!why->empty()) return false;
  const bimproj::goal_t* g = nullptr;
  for (const auto& x : plan_.goals)
    if (x.id == goal_id) g = &x;
  if (!g) {
    *why = "plan " + plan_.plan_id + " has no goal '" + goal_id + "'";
    return false;
  }
  // The plan's goal is in bim; the robot navigates in map: T_map_goal = T_map_bim * T_bim_goal.
  double T_bim_goal[16], T_map_bim[16], T_map_goal[16];
  const double xyz[3] = {g->x, g->y, 0}, rpy[3] = {0, 0, g->yaw};
  if (bimproj_transform_from_xyz_rpy(xyz, rpy, T_bim_goal) != BIMPROJ_OK ||
      bimproj_transform_inverse(T_bim_map_, T_map_bim) != BIMPROJ_OK ||
      bimproj_transform_compose(T_map_bim, T_bim_goal, T_map_goal) != BIMPROJ_OK) {
    *why = "goal transform failed";
    return false;
  }
  goal_id_ = goal_id;
  goal_map_x_ = T_map_goal[3];
  goal_map_y_ = T_map_goal[7];
  goal_map_yaw_ = yaw_of(T_map_goal);
  // The body pitch is against gravity: map and bim are both z up, so the plan's pitch holds in map.
  goal_pitch_ = g->pitch;
  // x, y, yaw and pitch bind the nav stack; keep the body height the robot has.
  goal_map_z_ = odom_.have() ? odom_.T_map_base()[11] : T_map_goal[11];
  arrival_since_us_ = -1;
  reloc_ok_ = false;
  set_state(State::kNavigating, "goto " + goal_id);
  publish_nav_goal(false);
  return true;
}

bool Daemon::cmd_project(std::string* why) {
  *why = precondition_refusal(Verb::kProject, "", command_facts());
  if (!why->empty()) return false;
  if (at_stand(state_)) return true;  // already there
  static_scan_ = StaticScan{};
  static_sweeps_ = 0;
  arrival_since_us_ = odom_.utime();
  set_state(State::kRelocalizing, "project command");
  return true;
}

void Daemon::cmd_stop() {
  if (state_ == State::kNavigating) publish_nav_goal(true);
  end_disambiguate("stop command", ExploreEnd::kOperatorStop);
  disamb_.stop();  // until an `align` or `reset` command
  if (explorer_.active() || cfg_.explore.enable) {
    end_explore("stop command", ExploreEnd::kOperatorStop);
    explorer_.stop();  // until an `align` or `reset` command
  }
  goal_id_.clear();
  reloc_ok_ = false;
  set_state(resting_state(), "stop command");
}

// A fresh static scan and registration at the stand the robot is at (after an as-built change
// or a bump), without navigating again.
bool Daemon::cmd_relocalize(std::string* why) {
  *why = precondition_refusal(Verb::kRelocalize, "", command_facts());
  if (!why->empty()) return false;
  static_scan_ = StaticScan{};
  static_sweeps_ = 0;
  arrival_since_us_ = odom_.utime();
  if (state_ == State::kProjecting) set_state(State::kRelocalizing, "relocalize command");
  stand_attempts_ = 0;
  ++reloc_epoch_;
  return true;
}

// Leaves FAULT (and any run or goal) for the resting state and clears the last error: what an
// operator does once the cause of a fault is dealt with.
void Daemon::cmd_reset() {
  explorer_.rearm();
  disamb_.rearm();
  resolve_pending_run("reset command");
  if (run_.active()) end_run(bimproj::run_summary_t::OUTCOME_STOPPED, "reset command");
  if (state_ == State::kNavigating) publish_nav_goal(true);
  goal_id_.clear();
  reloc_ok_ = false;
  set_state(resting_state(), "reset command");
  last_error_.clear();
  status_dirty_ = true;
}

bool Daemon::cmd_run(int64_t run_id, std::string* why) {
  *why = precondition_refusal(Verb::kRun, "", command_facts());
  if (!why->empty()) return false;
  run_.start(run_id, plan_, now_us_);
  save_run();
  run_phase_ = RunPhase::kAligning;
  // A fresh automatic attempt now rather than after align.auto_retry_s.
  auto_tried_ = false;
  logf(SD_INFO, "run %lld: plan %s, %zu goals, hold %.1f s%s", (long long)run_id, plan_.plan_id.c_str(),
       plan_.goals.size(), cfg_.run_hold_s, aligned_ ? "" : ", aligning first");
  return true;
}

bool Daemon::cmd_next(std::string* why) {
  *why = precondition_refusal(Verb::kNext, "", command_facts());
  if (!why->empty()) return false;
  const RunGoal* g = run_.current();
  if (g->lit_us) end_goal(bimproj::run_goal_t::OUTCOME_PROJECTED, "");
  else end_goal(bimproj::run_goal_t::OUTCOME_SKIPPED, "next command before the layout was lit");
  return true;
}

}  // namespace bimprojd

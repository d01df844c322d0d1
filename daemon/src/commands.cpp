// SPDX-License-Identifier: Apache-2.0
#include "commands.hpp"

namespace bimprojd {

Verb parse_verb(const std::string& v) {
  if (v == "align") return Verb::kAlign;
  if (v == "goto") return Verb::kGoto;
  if (v == "project") return Verb::kProject;
  if (v == "relocalize") return Verb::kRelocalize;
  if (v == "run") return Verb::kRun;
  if (v == "next") return Verb::kNext;
  if (v == "stop") return Verb::kStop;
  if (v == "blank") return Verb::kBlank;
  if (v == "reset") return Verb::kReset;
  if (v == "resend") return Verb::kResend;
  return Verb::kUnknown;
}

bool is_manual(Verb v) {
  return v == Verb::kAlign || v == Verb::kGoto || v == Verb::kProject || v == Verb::kRelocalize;
}

std::string command_goal(const bimproj::command_t& c) {
  if (!c.goal_id.empty() || c.args.empty() || c.args[0].find('=') != std::string::npos) return c.goal_id;
  return c.args[0];
}

std::string admission_refusal(Verb v, const CommandFacts& f) {
  if (f.aligning && (is_manual(v) || v == Verb::kRun)) return "an alignment is running; try again when it has ended";
  if (f.run_active && is_manual(v)) return "run " + std::to_string(f.run_id) + " is in progress; send stop first";
  return "";
}

namespace {

std::string busy(State s) { return std::string("busy in ") + state_name(s) + "; send stop first"; }
std::string other_site(const CommandFacts& f) {
  return "plan is for site " + f.plan_site_id + ", aligned to " + f.site_id;
}

std::string align_refusal(const CommandFacts& f) {
  if (!f.have_site_map) return "no site map received yet";
  if (busy_at_goal(f.state)) return busy(f.state);
  if (f.worker_busy) return f.checking ? "a camera check is running" : "a re-localisation is running";
  return "";
}

std::string goto_refusal(const std::string& goal, const CommandFacts& f) {
  if (goal.empty()) return "no goal given";
  if (!f.aligned)
    return std::string("not aligned to the BIM yet (state ") + state_name(f.state) + "); send align first";
  if (!f.have_plan) return "no plan received yet";
  if (f.plan_site_id != f.site_id) return other_site(f);
  return "";
}

std::string project_refusal(const CommandFacts& f) {
  if (at_stand(f.state)) return "";  // already at it: accepted, nothing to do
  if (!f.aligned) return "not aligned to the BIM yet";
  if (f.state == State::kNavigating) return "still navigating to " + f.goal_id;
  if (f.goal_id.empty()) return "no goal reached yet; send goto first";
  return "";
}

std::string relocalize_refusal(const CommandFacts& f) {
  if (!f.aligned) return "not aligned to the BIM yet";
  if (!at_stand(f.state)) return std::string("not at a stand (state ") + state_name(f.state) + "); send goto first";
  return "";
}

std::string run_refusal(const CommandFacts& f) {
  if (f.run_active) return "run " + std::to_string(f.run_id) + " is already in progress";
  if (!f.have_plan) return "no plan received yet";
  if (f.plan_goals == 0) return "plan " + f.plan_id + " has no goals";
  if (!f.have_site_map && !f.aligned) return "no site map received yet";
  if (f.state == State::kFault) return "in FAULT (" + f.last_error + "); send reset first";
  if (busy_at_goal(f.state)) return busy(f.state);
  if (f.aligned && f.plan_site_id != f.site_id) return other_site(f);
  return "";
}

std::string next_refusal(const CommandFacts& f) {
  if (!f.run_active) return "no run in progress";
  if (!f.run_at_goal) return "the run is not at a goal yet";
  return "";
}

}  // namespace

std::string precondition_refusal(Verb v, const std::string& goal, const CommandFacts& f) {
  switch (v) {
    case Verb::kAlign: return align_refusal(f);
    case Verb::kGoto: return goto_refusal(goal, f);
    case Verb::kProject: return project_refusal(f);
    case Verb::kRelocalize: return relocalize_refusal(f);
    case Verb::kRun: return run_refusal(f);
    case Verb::kNext: return next_refusal(f);
    case Verb::kStop:
    case Verb::kBlank:
    case Verb::kReset:
    case Verb::kResend: return "";
    case Verb::kUnknown: return "unknown verb";
  }
  return "unknown verb";
}

}  // namespace bimprojd

// SPDX-License-Identifier: Apache-2.0
// COMMAND's verbs (daemon/README.md "Commands") and the rules that decide whether one may run:
// pure functions of the verb and a snapshot of the daemon (CommandFacts), tested alone. The
// daemon (daemon_commands.cpp) takes a signed command, asks these, and carries out what passes.
#pragma once

#include <cstdint>
#include <string>

#include <bimproj/command_t.hpp>

#include "state.hpp"

namespace bimprojd {

enum class Verb { kAlign, kGoto, kProject, kRelocalize, kRun, kNext, kStop, kBlank, kReset, kResend, kUnknown };
Verb parse_verb(const std::string& verb);

/// align, goto, project, relocalize: the operator's own steps, which an autonomous run would fight.
bool is_manual(Verb v);

/// The goal a command names: its goal_id, else a first argument that is not key=value.
std::string command_goal(const bimproj::command_t& c);

/// What the rules look at, copied from the daemon when a command arrives.
struct CommandFacts {
  State state = State::kIdle;
  bool aligned = false;
  bool have_site_map = false;
  std::string site_id;  ///< of the site map, or of the saved alignment
  bool have_plan = false;
  std::string plan_id, plan_site_id;
  size_t plan_goals = 0;
  bool aligning = false;     ///< an alignment runs on the worker
  bool worker_busy = false;  ///< any job runs on the worker (alignment, re-localisation, camera check)
  bool checking = false;     ///< ... and it is a camera check
  std::string goal_id;       ///< the goal being served ("" = none)
  bool run_active = false;
  int64_t run_id = 0;
  bool run_at_goal = false;  ///< the run has a goal in hand (`next` may end it)
  std::string last_error;
};

/// Why `v` is refused before its own rules are asked ("" = it is not): while an alignment runs,
/// the manual steps and `run` wait for its end; during a run the manual steps would fight it
/// (stop, blank and reset end the run; next, resend keep it going).
std::string admission_refusal(Verb v, const CommandFacts& f);

/// Why `v` with the goal `goal` (command_goal) is refused in this situation ("" = it may run).
/// The same rules hold for the run's own steps (a goal's goto). Only what the facts show:
/// `goto`'s goal must also be in the plan, `align`'s hint must parse (zone.hpp).
std::string precondition_refusal(Verb v, const std::string& goal, const CommandFacts& f);

}  // namespace bimprojd

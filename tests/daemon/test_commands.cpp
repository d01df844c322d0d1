// SPDX-License-Identifier: Apache-2.0
// The command rules (daemon/src/commands.*): for a verb in a given situation, whether it may run
// and, if not, the reason COMMAND_ACK carries.
#include "commands.hpp"

#include <gtest/gtest.h>

using namespace bimprojd;

namespace {

// Aligned to site "lab" with its plan of two goals, nothing running.
CommandFacts aligned_at_lab() {
  CommandFacts f;
  f.state = State::kAligned;
  f.aligned = true;
  f.have_site_map = true;
  f.site_id = "lab";
  f.have_plan = true;
  f.plan_id = "p1";
  f.plan_site_id = "lab";
  f.plan_goals = 2;
  return f;
}

}  // namespace

TEST(Commands, VerbsAndTheGoalTheyName) {
  EXPECT_EQ(parse_verb("align"), Verb::kAlign);
  EXPECT_EQ(parse_verb("relocalize"), Verb::kRelocalize);
  EXPECT_EQ(parse_verb("resend"), Verb::kResend);
  EXPECT_EQ(parse_verb("Align"), Verb::kUnknown);  // verbs are exact
  EXPECT_EQ(parse_verb(""), Verb::kUnknown);
  EXPECT_TRUE(is_manual(Verb::kGoto));
  EXPECT_FALSE(is_manual(Verb::kStop));
  EXPECT_FALSE(is_manual(Verb::kRun));
  bimproj::command_t c{};
  c.args = {"g2"};
  EXPECT_EQ(command_goal(c), "g2");
  c.args = {"near=room-1"};
  EXPECT_EQ(command_goal(c), "");  // an argument, not a goal
  c.goal_id = "g1";
  EXPECT_EQ(command_goal(c), "g1");
}

TEST(Commands, AnAlignmentOrARunHoldsTheManualSteps) {
  CommandFacts f = aligned_at_lab();
  f.aligning = true;
  for (Verb v : {Verb::kAlign, Verb::kGoto, Verb::kProject, Verb::kRelocalize, Verb::kRun})
    EXPECT_EQ(admission_refusal(v, f), "an alignment is running; try again when it has ended");
  for (Verb v : {Verb::kStop, Verb::kBlank, Verb::kReset, Verb::kNext, Verb::kResend})
    EXPECT_EQ(admission_refusal(v, f), "");
  f.aligning = false;
  f.run_active = true;
  f.run_id = 17;
  EXPECT_EQ(admission_refusal(Verb::kGoto, f), "run 17 is in progress; send stop first");
  EXPECT_EQ(admission_refusal(Verb::kRun, f), "");  // refused by its own rule, with its own reason
  EXPECT_EQ(precondition_refusal(Verb::kRun, "", f), "run 17 is already in progress");
  EXPECT_EQ(admission_refusal(Verb::kStop, f), "");
}

TEST(Commands, GotoNeedsAnAlignmentAndThePlanOfThatSite) {
  CommandFacts f = aligned_at_lab();
  EXPECT_EQ(precondition_refusal(Verb::kGoto, "g1", f), "");
  EXPECT_EQ(precondition_refusal(Verb::kGoto, "", f), "no goal given");
  f.plan_site_id = "house";
  EXPECT_EQ(precondition_refusal(Verb::kGoto, "g1", f), "plan is for site house, aligned to lab");
  f = aligned_at_lab();
  f.aligned = false;
  f.state = State::kMapping;
  EXPECT_EQ(precondition_refusal(Verb::kGoto, "g1", f), "not aligned to the BIM yet (state MAPPING); send align first");
}

TEST(Commands, AlignOnlyAwayFromAStandAndWithTheWorkerFree) {
  CommandFacts f = aligned_at_lab();
  EXPECT_EQ(precondition_refusal(Verb::kAlign, "", f), "");
  for (State s : {State::kNavigating, State::kRelocalizing, State::kProjecting}) {
    f.state = s;
    EXPECT_EQ(precondition_refusal(Verb::kAlign, "", f), std::string("busy in ") + state_name(s) + "; send stop first");
  }
  f.state = State::kFault;  // from FAULT an operator may align again
  EXPECT_EQ(precondition_refusal(Verb::kAlign, "", f), "");
  f.worker_busy = true;
  f.checking = true;
  EXPECT_EQ(precondition_refusal(Verb::kAlign, "", f), "a camera check is running");
  f.checking = false;
  EXPECT_EQ(precondition_refusal(Verb::kAlign, "", f), "a re-localisation is running");
  f = CommandFacts{};
  EXPECT_EQ(precondition_refusal(Verb::kAlign, "", f), "no site map received yet");
}

TEST(Commands, ProjectAndRelocalizeAtAStand) {
  CommandFacts f = aligned_at_lab();
  EXPECT_EQ(precondition_refusal(Verb::kProject, "", f), "no goal reached yet; send goto first");
  EXPECT_EQ(precondition_refusal(Verb::kRelocalize, "", f), "not at a stand (state ALIGNED); send goto first");
  f.goal_id = "g1";
  EXPECT_EQ(precondition_refusal(Verb::kProject, "", f), "");  // after a blank at the goal
  f.state = State::kNavigating;
  EXPECT_EQ(precondition_refusal(Verb::kProject, "", f), "still navigating to g1");
  f.state = State::kProjecting;
  EXPECT_EQ(precondition_refusal(Verb::kProject, "", f), "");
  EXPECT_EQ(precondition_refusal(Verb::kRelocalize, "", f), "");
  f.aligned = false;  // at a stand the rule for project is "already there"; relocalize needs the alignment
  EXPECT_EQ(precondition_refusal(Verb::kProject, "", f), "");
  EXPECT_EQ(precondition_refusal(Verb::kRelocalize, "", f), "not aligned to the BIM yet");
}

TEST(Commands, RunAndNext) {
  CommandFacts f = aligned_at_lab();
  EXPECT_EQ(precondition_refusal(Verb::kRun, "", f), "");
  f.state = State::kFault;
  f.last_error = "re-localisation degenerate";
  EXPECT_EQ(precondition_refusal(Verb::kRun, "", f), "in FAULT (re-localisation degenerate); send reset first");
  f = aligned_at_lab();
  f.plan_goals = 0;
  EXPECT_EQ(precondition_refusal(Verb::kRun, "", f), "plan p1 has no goals");
  // Not aligned yet: a run aligns first, given a site map; the plan's site is checked once aligned.
  f = aligned_at_lab();
  f.aligned = false;
  f.state = State::kMapping;
  f.plan_site_id = "house";
  EXPECT_EQ(precondition_refusal(Verb::kRun, "", f), "");
  f.have_site_map = false;
  EXPECT_EQ(precondition_refusal(Verb::kRun, "", f), "no site map received yet");
  f = aligned_at_lab();
  EXPECT_EQ(precondition_refusal(Verb::kNext, "", f), "no run in progress");
  f.run_active = true;
  EXPECT_EQ(precondition_refusal(Verb::kNext, "", f), "the run is not at a goal yet");
  f.run_at_goal = true;
  EXPECT_EQ(precondition_refusal(Verb::kNext, "", f), "");
  EXPECT_EQ(precondition_refusal(Verb::kUnknown, "", f), "unknown verb");
  for (Verb v : {Verb::kStop, Verb::kBlank, Verb::kReset, Verb::kResend})
    EXPECT_EQ(precondition_refusal(v, "", CommandFacts{}), "");
}

TEST(State, RestingStateAndStands) {
  EXPECT_EQ(resting_state(true, true), State::kAligned);
  EXPECT_EQ(resting_state(true, false), State::kAligned);  // a saved alignment before any site map
  EXPECT_EQ(resting_state(false, true), State::kMapping);
  EXPECT_EQ(resting_state(false, false), State::kIdle);
  EXPECT_TRUE(at_stand(State::kRelocalizing));
  EXPECT_FALSE(at_stand(State::kNavigating));
  EXPECT_TRUE(busy_at_goal(State::kNavigating));
  EXPECT_FALSE(busy_at_goal(State::kFault));
}

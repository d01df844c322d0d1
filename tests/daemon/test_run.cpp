// SPDX-License-Identifier: Apache-2.0
// RunBook: the order a run takes the goals in, and what its summary says.
#include "run.hpp"

#include <gtest/gtest.h>

namespace {

using G = bimproj::run_goal_t;
using S = bimproj::run_summary_t;

bimproj::plan_t plan_of(std::initializer_list<const char*> ids) {
  bimproj::plan_t p{};
  p.plan_id = "p1";
  for (const char* id : ids) {
    bimproj::goal_t g{};
    g.id = id;
    p.goals.push_back(g);
  }
  p.num_goals = static_cast<int32_t>(p.goals.size());
  return p;
}

TEST(RunBook, PlanOrderThenEachFailedGoalOnceAndSkippedNotRetried) {
  bimprojd::RunBook b;
  b.start(7, plan_of({"g1", "g2", "g3", "g4"}), 100);
  std::vector<std::string> order;
  const int8_t first[] = {G::OUTCOME_FAILED, G::OUTCOME_PROJECTED, G::OUTCOME_SKIPPED, G::OUTCOME_FAILED};
  for (int8_t o : first) {
    bimprojd::RunGoal* g = b.begin_next(200);
    ASSERT_NE(g, nullptr);
    order.push_back(g->id);
    EXPECT_EQ(g->attempts, 1);
    g->lit_us = o == G::OUTCOME_PROJECTED ? 250 : 0;
    g->arrival_us = 220;
    b.end_current(o, o == G::OUTCOME_FAILED ? "timeout" : "", 300);
  }
  // The retry pass: g1 and g4 (failed), not g3 (skipped by `next`).
  bimprojd::RunGoal* g = b.begin_next(400);
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->id, "g1");
  EXPECT_EQ(g->attempts, 2);
  EXPECT_EQ(g->goto_us, 400);
  EXPECT_TRUE(g->reason.empty());  // a retry starts afresh
  g->arrival_us = 450;
  g->lit_us = 500;
  g->compute_s = 0.25;
  b.end_current(G::OUTCOME_PROJECTED, "", 900);
  g = b.begin_next(1000);
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->id, "g4");
  b.end_current(G::OUTCOME_FAILED, "re-localisation degenerate", 1100);
  EXPECT_EQ(b.begin_next(1200), nullptr);  // each goal is retried once only
  EXPECT_EQ(order, (std::vector<std::string>{"g1", "g2", "g3", "g4"}));

  const S s = b.finish(-1, "", "site", 1300);
  EXPECT_FALSE(b.active());
  EXPECT_EQ(s.run_id, 7);
  EXPECT_EQ(s.outcome, +S::OUTCOME_PARTIAL);
  EXPECT_EQ(s.goals_projected, 2);
  ASSERT_EQ(s.num_goals, 4);
  EXPECT_EQ(s.goals[0].outcome, +G::OUTCOME_PROJECTED);
  EXPECT_EQ(s.goals[0].attempts, 2);
  EXPECT_DOUBLE_EQ(s.goals[0].arrival_to_light_s, 50e-6);
  EXPECT_DOUBLE_EQ(s.goals[0].lit_s, 400e-6);
  EXPECT_DOUBLE_EQ(s.goals[0].compute_s, 0.25);
  EXPECT_EQ(s.goals[2].outcome, +G::OUTCOME_SKIPPED);
  EXPECT_EQ(s.goals[3].outcome, +G::OUTCOME_FAILED);
  EXPECT_EQ(s.goals[3].attempts, 2);
  EXPECT_EQ(s.goals[3].reason, "re-localisation degenerate");
  EXPECT_DOUBLE_EQ(s.goals[3].arrival_to_light_s, 0.0);  // never lit: no figure invented
}

TEST(RunBook, CompleteWhenEveryGoalProjectedAndStoppedKeepsTheRestNotRun) {
  bimprojd::RunBook b;
  b.start(1, plan_of({"a", "b"}), 0);
  for (int i = 0; i < 2; ++i) {
    ASSERT_NE(b.begin_next(i), nullptr);
    b.end_current(G::OUTCOME_PROJECTED, "", i + 1);
  }
  EXPECT_EQ(b.begin_next(5), nullptr);
  EXPECT_EQ(b.finish(-1, "", "s", 6).outcome, +S::OUTCOME_COMPLETE);

  b.start(2, plan_of({"a", "b"}), 0);
  ASSERT_NE(b.begin_next(1), nullptr);
  const S s = b.finish(S::OUTCOME_STOPPED, "stop command", "s", 2);
  EXPECT_EQ(s.outcome, +S::OUTCOME_STOPPED);
  EXPECT_EQ(s.reason, "stop command");
  EXPECT_EQ(s.goals[1].outcome, +G::OUTCOME_NOT_RUN);
  EXPECT_EQ(s.goals[1].attempts, 0);
  EXPECT_EQ(s.goals_projected, 0);
}

// The book on disk: what serialize writes, parse reads back to the same run; resume takes the
// goal that a restart cut short again, without counting the cut attempt.
TEST(RunBook, SerializeParseResumeTakesTheCutGoalAgain) {
  bimprojd::RunBook b;
  b.start(9, plan_of({"g1", "g2", "g3"}), 100);
  b.set_aligned(150);
  bimprojd::RunGoal* g = b.begin_next(200);
  g->arrival_us = 220;
  g->lit_us = 250;
  g->compute_s = 0.125;
  b.end_current(G::OUTCOME_PROJECTED, "", 300);
  g = b.begin_next(400);
  g->reason = "odd \n reason with 12:colons";
  b.end_current(G::OUTCOME_FAILED, "not lit\nwithin: 1.5 s", 500);
  b.begin_next(600);  // g3, cut by the restart
  const std::string text = b.serialize();

  bimprojd::RunBook r;
  std::string e;
  ASSERT_TRUE(bimprojd::RunBook::parse(text, &r, &e)) << e;
  EXPECT_EQ(r.serialize(), text);
  EXPECT_TRUE(r.active());
  EXPECT_EQ(r.run_id(), 9);
  EXPECT_EQ(r.plan_id(), "p1");
  EXPECT_EQ(r.interrupted_goal(), "g3");
  r.resume();
  EXPECT_EQ(r.restarts(), 1);
  EXPECT_EQ(r.interrupted_goal(), "");
  g = r.begin_next(700);
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->id, "g3");
  EXPECT_EQ(g->attempts, 1);  // the cut attempt is not counted
  r.end_current(G::OUTCOME_PROJECTED, "", 800);
  g = r.begin_next(900);  // the retry pass: g2 failed once
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->id, "g2");
  EXPECT_EQ(g->attempts, 2);
  r.end_current(G::OUTCOME_FAILED, "again", 1000);
  EXPECT_EQ(r.begin_next(1100), nullptr);
  const S s = r.finish(-1, "", "site", 1200);
  EXPECT_EQ(s.restarts, 1);
  EXPECT_EQ(s.aligned_utime, 150);
  EXPECT_EQ(s.start_utime, 100);
  ASSERT_EQ(s.num_goals, 3);
  EXPECT_EQ(s.goals[0].outcome, +G::OUTCOME_PROJECTED);
  EXPECT_DOUBLE_EQ(s.goals[0].compute_s, 0.125);
  EXPECT_EQ(s.goals[1].outcome, +G::OUTCOME_FAILED);
  EXPECT_EQ(s.goals[2].outcome, +G::OUTCOME_PROJECTED);
}

TEST(RunBook, ResumeOnTheRetryKeepsTheFirstAttemptFailed) {
  bimprojd::RunBook b;
  b.start(3, plan_of({"g1"}), 100);
  b.begin_next(200);
  b.end_current(G::OUTCOME_FAILED, "timeout", 300);
  bimprojd::RunGoal* g = b.begin_next(400);  // its retry, cut by the restart
  ASSERT_EQ(g->attempts, 2);
  bimprojd::RunBook r;
  std::string e;
  ASSERT_TRUE(bimprojd::RunBook::parse(b.serialize(), &r, &e)) << e;
  r.resume();
  // Stopped here, the summary says what is true: one failed attempt.
  S s = bimprojd::RunBook(r).finish(-1, "", "site", 500);
  EXPECT_EQ(s.goals[0].outcome, +G::OUTCOME_FAILED);
  EXPECT_EQ(s.goals[0].attempts, 1);
  g = r.begin_next(600);
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->attempts, 2);
  r.end_current(G::OUTCOME_PROJECTED, "", 700);
  EXPECT_EQ(r.begin_next(800), nullptr);
}

TEST(RunBook, ParseRefusesWhatIsNotAWholeBook) {
  bimprojd::RunBook b;
  b.start(4, plan_of({"g1", "g2"}), 100);
  b.begin_next(200);
  const std::string text = b.serialize();
  bimprojd::RunBook r;
  std::string e;
  EXPECT_FALSE(bimprojd::RunBook::parse("", &r, &e));
  EXPECT_EQ(e, "not a bimprojd run file");
  EXPECT_FALSE(bimprojd::RunBook::parse("bimprojd-alignment 1\n", &r, &e));
  // Every cut of the file short of its end line is refused (a torn write, if rename failed us).
  for (size_t n = 0; n + 4 < text.size(); ++n) {
    EXPECT_FALSE(bimprojd::RunBook::parse(text.substr(0, n), &r, &e)) << n;
    EXPECT_FALSE(e.empty());
  }
  std::string bad = text;
  bad.replace(bad.find("queue 1 1"), 9, "queue 1 7");
  EXPECT_FALSE(bimprojd::RunBook::parse(bad, &r, &e));
  EXPECT_EQ(e, "queue index out of range");
  EXPECT_FALSE(r.active());  // left unchanged
}

}  // namespace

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

}  // namespace

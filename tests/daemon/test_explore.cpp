// SPDX-License-Identifier: Apache-2.0
// Exploration's decisions (daemon/src/explore.cpp): turns in place first, then short moves only
// into free space the sweep saw, within the radius, and nothing after stop or past its limits.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "explore.hpp"

using namespace bimprojd;

namespace {

constexpr double kPi = 3.14159265358979323846;

void pose(double x, double y, double yaw, double T[16]) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double M[16] = {c, -s, 0, x, s, c, 0, y, 0, 0, 1, 0, 0, 0, 0, 1};
  std::copy(M, M + 16, T);
}

// A sweep from the robot: walls (returns 0.8 m above the base) on a circle of radius r(a), and
// the floor seen from 1.1 m out to them (every azimuth, 1 deg apart), in the lidar frame = the
// base frame here.
std::vector<float> ring(double (*r)(double), bool with_floor = true) {
  std::vector<float> p;
  for (int k = 0; k < 360; ++k) {
    const double a = -kPi + (k + 0.5) * kPi / 180;
    p.insert(p.end(), {float(r(a) * std::cos(a)), float(r(a) * std::sin(a)), 0.8f});
    for (double d = 1.1; with_floor && d < r(a); d += 0.25)
      p.insert(p.end(), {float(d * std::cos(a)), float(d * std::sin(a)), 0.0f});
  }
  return p;
}

ExploreLimits limits() {
  ExploreLimits l;
  l.enable = true;
  l.max_moves = 3;
  return l;
}

}  // namespace

TEST(Explorer, TurnsInPlaceThenMovesIntoSeenFreeSpace) {
  Explorer ex(limits());
  double T[16];
  pose(2, 3, 0, T);
  // Open (5 m) everywhere but a wall 0.8 m to the south (-y): the robot faces along +x.
  const auto pts = ring([](double a) { return std::fabs(a + kPi / 2) < 0.6 ? 0.8 : 5.0; });
  ex.set_scan(pts.data(), pts.size() / 3, T, T);
  Explorer::Goal g;
  std::string note;
  int64_t t = 1'000'000;
  double yaw = 0;
  for (int k = 0; k < 4; ++k) {  // 4 x 90 deg
    ASSERT_TRUE(ex.step(t, T, true, &g, &note)) << k << note;
    EXPECT_TRUE(g.turn);
    EXPECT_DOUBLE_EQ(g.x, 2);
    EXPECT_DOUBLE_EQ(g.y, 3);
    EXPECT_FALSE(ex.step(t + 100, T, true, &g, &note));  // not there yet: no new goal
    yaw = g.yaw;
    pose(2, 3, yaw, T);  // arrived
    t += 1'000'000;
  }
  EXPECT_EQ(ex.turns(), 4);
  ASSERT_TRUE(ex.step(t, T, true, &g, &note)) << note;
  EXPECT_FALSE(g.turn);
  EXPECT_NEAR(std::hypot(g.x - 2, g.y - 3), 1.0, 1e-9);
  EXPECT_GT(g.y, 3 - 0.5);  // never into the wall to the south
  EXPECT_EQ(g.id, "explore-5");
}

TEST(Explorer, NothingFreeEndsAndUnknownIsNotFree) {
  Explorer ex(limits());
  double T[16];
  pose(0, 0, 0, T);
  const auto near = ring([](double) { return 1.2; });  // 1.2 m all round: a 1 m step + 0.5 m clearance does not fit
  ex.set_scan(near.data(), near.size() / 3, T, T);
  Explorer::Goal g;
  std::string note;
  int64_t t = 0;
  while (ex.step(t, T, true, &g, &note)) {  // the turns
    pose(0, 0, g.yaw, T);
    t += 1'000'000;
  }
  EXPECT_TRUE(ex.done());
  EXPECT_NE(note.find("no free space"), std::string::npos) << note;
  // Walls far off but no floor seen (a dark floor, a sensor that cannot see down): unknown
  // everywhere, so nowhere to go; a floor seen beyond a near obstacle is not free either.
  Explorer ex2(limits());
  const auto blind = ring([](double) { return 5.0; }, false);
  ex2.set_scan(blind.data(), blind.size() / 3, T, T);
  for (double r : ex2.free_range()) EXPECT_EQ(r, 0.0);
  std::vector<float> behind = {0.8f, 0.0f, 0.8f, 3.0f, 0.0f, 0.0f};  // a box 0.8 m ahead, floor 3 m ahead
  ex2.set_scan(behind.data(), 2, T, T);
  EXPECT_NEAR(ex2.free_range()[Explorer::kBins / 2], 0.8, 1e-6);
  note.clear();
  while (ex2.step(t, T, true, &g, &note)) pose(0, 0, g.yaw, T), t += 1'000'000;
  EXPECT_TRUE(ex2.done());
}

TEST(Explorer, StaysWithinTheRadiusAndTheMoveLimitAndStops) {
  ExploreLimits l = limits();
  l.max_turn_rad = 0;  // moves only
  l.max_radius_m = 1.5;
  Explorer ex(l);
  double T[16];
  pose(0, 0, 0, T);
  const auto open = ring([](double) { return 20.0; });
  Explorer::Goal g;
  std::string note;
  int64_t t = 0;
  int moves = 0;
  for (; moves < 10; ++moves) {
    ex.set_scan(open.data(), open.size() / 3, T, T);
    if (!ex.step(t, T, true, &g, &note)) break;
    EXPECT_LE(std::hypot(g.x, g.y), 1.5 + 1e-9);
    pose(g.x, g.y, g.yaw, T);
    t += 1'000'000;
  }
  EXPECT_EQ(moves, 3);  // explore.max_moves
  ex.set_scan(open.data(), open.size() / 3, T, T);
  EXPECT_FALSE(ex.step(t, T, true, &g, &note));
  EXPECT_NE(note.find("limits reached"), std::string::npos) << note;
  // COMMAND stop: nothing more until rearmed, and a goal out is no longer active.
  Explorer ex2(l);
  pose(0, 0, 0, T);
  ex2.set_scan(open.data(), open.size() / 3, T, T);
  ASSERT_TRUE(ex2.step(0, T, true, &g, &note));
  ex2.stop();
  EXPECT_FALSE(ex2.active());
  EXPECT_FALSE(ex2.step(1'000'000, T, true, &g, &note));
  ex2.reset();  // a new map does not lift a stop
  EXPECT_FALSE(ex2.step(2'000'000, T, true, &g, &note));
  ex2.rearm();
  ex2.set_scan(open.data(), open.size() / 3, T, T);  // the reset forgot the sweep: a new one from here
  note.clear();
  EXPECT_TRUE(ex2.step(3'000'000, T, true, &g, &note)) << note;
  // A goal never reached is given up after explore.goal_timeout_s and the next one follows.
  EXPECT_FALSE(ex2.step(3'000'000 + 29'000'000, T, true, &g, &note));
  EXPECT_TRUE(ex2.step(3'000'000 + 31'000'000, T, true, &g, &note));
  EXPECT_NE(note.find("not reached"), std::string::npos) << note;
  // Disabled: never a goal.
  ExploreLimits off = l;
  off.enable = false;
  Explorer ex3(off);
  ex3.set_scan(open.data(), open.size() / 3, T, T);
  EXPECT_FALSE(ex3.step(0, T, true, &g, &note));
}

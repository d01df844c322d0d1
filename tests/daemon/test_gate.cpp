// SPDX-License-Identifier: Apache-2.0
#include <gtest/gtest.h>

#include <cstdint>

#include "gate.hpp"

using bimprojd::GateInputs;
using bimprojd::ProjectorGate;

namespace {

// Every condition holds: lit. Each test then breaks exactly one.
GateInputs all_clear() {
  GateInputs in;
  in.state_projecting = true;
  in.have_pose = true;
  in.now_us = 10'000'000;
  in.pose_utime_us = 9'950'000;  // 50 ms old
  in.mono_now_us = 5'000'000;
  in.mono_pose_rx_us = 4'900'000;  // 100 ms ago
  in.reloc_ok = in.stationary = in.interlock_clear = in.frame_available = true;
  return in;
}

const ProjectorGate gate({0.2, 0.5});

}  // namespace

TEST(ProjectorGate, LitOnlyWhenEveryConditionHolds) {
  const auto d = gate.evaluate(all_clear());
  EXPECT_TRUE(d.lit);
  EXPECT_EQ(d.reason, "");
}

TEST(ProjectorGate, EachConditionAloneBlanks) {
  struct Case {
    const char* name;
    void (*breaks)(GateInputs&);
    const char* reason_start;
  };
  const Case cases[] = {
      {"state", [](GateInputs& i) { i.state_projecting = false; }, "not in the projecting state"},
      {"interlock", [](GateInputs& i) { i.interlock_clear = false; }, "interlock open"},
      {"no pose", [](GateInputs& i) { i.have_pose = false; }, "no pose"},
      {"stale pose", [](GateInputs& i) { i.pose_utime_us = i.now_us - 200'001; }, "pose stale"},
      {"pose from the future", [](GateInputs& i) { i.pose_utime_us = i.now_us + 1; }, "pose stale"},
      {"odometry waiting, newer than the limit",
       [](GateInputs& i) {
         i.odometry_waiting = true;
         i.waiting_odometry_utime_us = i.pose_utime_us + 200'001;
       },
       "pose stale"},
      {"sweep waiting, newer than the limit",
       [](GateInputs& i) {
         i.scan_waiting = true;
         i.waiting_scan_utime_us = i.pose_utime_us + 200'001;
       },
       "pose stale"},
      {"odometry silent", [](GateInputs& i) { i.mono_pose_rx_us = i.mono_now_us - 500'001; }, "no odometry for"},
      {"moving", [](GateInputs& i) { i.stationary = false; }, "robot moving"},
      {"reloc", [](GateInputs& i) { i.reloc_ok = false; }, "re-localisation not passed"},
      {"no frame", [](GateInputs& i) { i.frame_available = false; }, "no rendered frame"},
      {"shutdown", [](GateInputs& i) { i.shutting_down = true; }, "shutting down"},
  };
  for (const auto& c : cases) {
    GateInputs in = all_clear();
    c.breaks(in);
    const auto d = gate.evaluate(in);
    EXPECT_FALSE(d.lit) << c.name;
    EXPECT_EQ(d.reason.rfind(c.reason_start, 0), 0u) << c.name << ": " << d.reason;
  }
}

TEST(ProjectorGate, AgeLimitsAreInclusive) {
  GateInputs in = all_clear();
  in.pose_utime_us = in.now_us - 200'000;
  in.mono_pose_rx_us = in.mono_now_us - 500'000;
  EXPECT_TRUE(gate.evaluate(in).lit);
  // Message time is what counts for the pose, not how long ago it arrived.
  in.pose_utime_us = in.now_us - 10'000'000;
  in.mono_pose_rx_us = in.mono_now_us;
  EXPECT_FALSE(gate.evaluate(in).lit);
}

TEST(ProjectorGate, DefaultInputsAreDark) { EXPECT_FALSE(gate.evaluate(GateInputs{}).lit); }

// The loop works through a backlog one sweep per iteration; odometry that waits behind it says the
// robot has moved on, so the pose the loop last handled is stale however fresh `now` looks.
TEST(ProjectorGate, WaitingOdometryBeyondTheLimitDarkens) {
  GateInputs in = all_clear();
  in.odometry_waiting = true;
  in.waiting_odometry_utime_us = in.pose_utime_us + 200'000;  // exactly the limit: still lit
  EXPECT_TRUE(gate.evaluate(in).lit);
  in.waiting_odometry_utime_us = in.pose_utime_us - 5'000'000;  // older (reordered, a clock step back)
  EXPECT_TRUE(gate.evaluate(in).lit);
  in.waiting_odometry_utime_us = INT64_MIN;  // from bytes nothing has checked yet: no overflow
  EXPECT_TRUE(gate.evaluate(in).lit);
  in.waiting_odometry_utime_us = INT64_MAX;
  EXPECT_FALSE(gate.evaluate(in).lit);
  in.waiting_odometry_utime_us = in.pose_utime_us + 1'120'000;  // lab_faults under load: 1.12 s behind
  const auto d = gate.evaluate(in);
  EXPECT_FALSE(d.lit);
  EXPECT_NE(d.reason.find("waiting in the inbox"), std::string::npos) << d.reason;
  in.odometry_waiting = false;  // handled: only what still waits counts
  EXPECT_TRUE(gate.evaluate(in).lit);
}

// An odometry gap behind a backlog: no odometry waits, but the sweeps that do say time has moved
// on; once handled they would advance `now` and the pose-age rule would darken. They count while
// they wait.
TEST(ProjectorGate, WaitingSweepBeyondTheLimitDarkens) {
  GateInputs in = all_clear();
  in.scan_waiting = true;
  in.waiting_scan_utime_us = in.pose_utime_us + 200'000;  // exactly the limit: still lit
  EXPECT_TRUE(gate.evaluate(in).lit);
  in.waiting_scan_utime_us = in.pose_utime_us - 3'000'000;  // an old sweep (reordered, clock step back)
  EXPECT_TRUE(gate.evaluate(in).lit);
  in.waiting_scan_utime_us = INT64_MIN;  // bytes nothing has checked yet: no overflow
  EXPECT_TRUE(gate.evaluate(in).lit);
  in.waiting_scan_utime_us = in.pose_utime_us + 650'000;
  const auto d = gate.evaluate(in);
  EXPECT_FALSE(d.lit);
  EXPECT_NE(d.reason.find("sweep waiting in the inbox"), std::string::npos) << d.reason;
  in.scan_waiting = false;  // handled (or shed): only what still waits counts
  EXPECT_TRUE(gate.evaluate(in).lit);
}

// SPDX-License-Identifier: Apache-2.0
// The loop's own fds (daemon/src/loop_fds.*): signals arrive as data, timers wake poll(), and an
// fd a part does not have is never readable.
#include "loop_fds.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <string>

using namespace bimprojd;

TEST(LoopFds, SignalsAreReadInOrderNotDelivered) {
  LoopFds fds;
  std::string err;
  ASSERT_TRUE(fds.open(10, 10, 0, &err)) << err;
  EXPECT_LT(fds.watchdog_fd(), 0);
  EXPECT_TRUE(fds.read_signals().empty());
  // Blocked by open(): queued on the signalfd instead of ending this process.
  ASSERT_EQ(::kill(::getpid(), SIGHUP), 0);
  ASSERT_EQ(::kill(::getpid(), SIGTERM), 0);
  PollSet p;
  const int i = p.add(fds.signal_fd());
  ASSERT_EQ(p.wait(1000), 1);
  ASSERT_TRUE(p.readable(i));
  const std::vector<uint32_t> got = fds.read_signals();
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], static_cast<uint32_t>(SIGHUP));
  EXPECT_EQ(got[1], static_cast<uint32_t>(SIGTERM));
  EXPECT_TRUE(fds.read_signals().empty());
}

TEST(LoopFds, TimersWakeAndDrain) {
  LoopFds fds;
  std::string err;
  ASSERT_TRUE(fds.open(0.2, 10, 0.5, &err)) << err;
  ASSERT_GE(fds.watchdog_fd(), 0);
  PollSet p;
  const int i_status = p.add(fds.status_fd());
  const int i_frame = p.add(fds.frame_fd());
  const int i_none = p.add(-1);
  EXPECT_EQ(i_none, -1);
  ASSERT_EQ(p.wait(2000), 1);
  EXPECT_TRUE(p.readable(i_status));
  EXPECT_FALSE(p.readable(i_frame));  // 10 s period
  EXPECT_FALSE(p.readable(i_none));
  LoopFds::drain(fds.status_fd());
  PollSet q;
  q.add(fds.status_fd());
  EXPECT_EQ(q.wait(0), 0);  // drained: readable again only at the next expiry, 0.2 s on
}

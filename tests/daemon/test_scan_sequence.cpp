// SPDX-License-Identifier: Apache-2.0
// LIDAR_SCAN sequence accounting (daemon/src/scan_sequence.*): gaps are sweeps lost before the
// daemon, less those the daemon shed itself; duplicates are refused; a jump is a restart.
#include "scan_sequence.hpp"

#include <gtest/gtest.h>

using bimprojd::ScanSequence;
using Step = ScanSequence::Step;

TEST(ScanSequence, GapsLessTheSweepsShedHere) {
  ScanSequence s;
  int64_t lost = -1;
  EXPECT_EQ(s.take(10, &lost), Step::kFirst);
  EXPECT_EQ(lost, 0);
  EXPECT_EQ(s.take(11, &lost), Step::kNext);
  EXPECT_EQ(lost, 0);
  // 12..15 missing; 13 and 14 were shed by the inbox (counted there): 2 lost upstream.
  s.shed(13);
  s.shed(14);
  EXPECT_EQ(s.take(16, &lost), Step::kNext);
  EXPECT_EQ(lost, 2);
  // The shed seqs behind the newest sweep are forgotten: they cannot be in a later gap.
  EXPECT_EQ(s.take(18, &lost), Step::kNext);
  EXPECT_EQ(lost, 1);
  EXPECT_EQ(s.last(), 18);
}

TEST(ScanSequence, DuplicateIsRefusedAndChangesNothing) {
  ScanSequence s;
  int64_t lost = 0;
  s.take(5, &lost);
  EXPECT_EQ(s.take(5, &lost), Step::kDuplicate);
  EXPECT_EQ(s.last(), 5);
  EXPECT_EQ(s.take(6, &lost), Step::kNext);
  EXPECT_EQ(lost, 0);
}

TEST(ScanSequence, BackwardOrHugeJumpIsARestartNotDrops) {
  ScanSequence s;
  int64_t lost = 0;
  s.take(1000, &lost);
  EXPECT_EQ(s.take(3, &lost), Step::kRestart);
  EXPECT_EQ(lost, 0);
  EXPECT_EQ(s.take(3 + ScanSequence::kMaxGap + 1, &lost), Step::kNext);
  EXPECT_EQ(lost, ScanSequence::kMaxGap);
  EXPECT_EQ(s.take(3 + 2 * ScanSequence::kMaxGap + 3, &lost), Step::kRestart);
  EXPECT_EQ(lost, 0);
}

TEST(ScanSequence, ShedSeqsAreBounded) {
  ScanSequence s;
  int64_t lost = 0;
  s.take(0, &lost);
  // More shed seqs than it keeps: the oldest are forgotten, so the gap counts them as lost.
  for (int64_t q = 1; q <= static_cast<int64_t>(ScanSequence::kMaxShed) + 10; ++q) s.shed(q);
  const int64_t next = static_cast<int64_t>(ScanSequence::kMaxShed) + 11;
  EXPECT_EQ(s.take(next, &lost), Step::kNext);
  EXPECT_EQ(lost, 10);
}

// SPDX-License-Identifier: Apache-2.0
// The loop's inbox and its load-shedding rule (input_queue.hpp, daemon/README.md "Load").
#include <gtest/gtest.h>

#include <bimproj/lidar_scan_t.hpp>
#include <algorithm>
#include <string>
#include <vector>

#include "input_queue.hpp"

using bimprojd::Input;
using bimprojd::InputQueue;

namespace {

std::vector<uint8_t> scan_bytes(int64_t seq) {
  bimproj::lidar_scan_t m{};
  m.utime = 1000 * seq;
  m.seq = seq;
  m.frame = "lidar";
  m.sensor = "os1-64";
  m.num_points = 1;
  m.points = {{1.0f, 2.0f, 3.0f}};
  std::vector<uint8_t> out(static_cast<size_t>(m.getEncodedSize()));
  m.encode(out.data(), 0, static_cast<int>(out.size()));
  return out;
}

void push(InputQueue* q, Input kind, const std::vector<uint8_t>& b, int* shed_count, std::vector<int64_t>* shed_seqs) {
  InputQueue::Item shed;
  if (q->push(kind, b.data(), b.size(), &shed)) {
    ++*shed_count;
    int64_t seq = -1;
    ASSERT_TRUE(bimprojd::peek_scan_seq(shed.bytes.data(), shed.bytes.size(), &seq));
    shed_seqs->push_back(seq);
  }
}

}  // namespace

TEST(InputQueue, KeepsArrivalOrderAndShedsTheOldestSweepsOnly) {
  InputQueue q(3);
  const std::vector<uint8_t> odo(40, 1), cmd(60, 2);
  int shed = 0;
  std::vector<int64_t> shed_seqs;
  // Ten sweeps with odometry and a command between each: a loop that fell behind.
  for (int64_t k = 1; k <= 10; ++k) {
    push(&q, Input::kScan, scan_bytes(k), &shed, &shed_seqs);
    push(&q, Input::kOdometry, odo, &shed, &shed_seqs);
    push(&q, Input::kCommand, cmd, &shed, &shed_seqs);
    EXPECT_LE(q.scans(), 3u);
  }
  EXPECT_EQ(shed, 7);
  EXPECT_EQ(shed_seqs, (std::vector<int64_t>{1, 2, 3, 4, 5, 6, 7}));
  // Everything else is still there, in arrival order: 10 odometry and 10 commands, then the
  // three newest sweeps in their places.
  std::vector<Input> kinds;
  std::vector<int64_t> seqs;
  InputQueue::Item it;
  while (q.pop(&it)) {
    kinds.push_back(it.kind);
    int64_t s = 0;
    if (it.kind == Input::kScan) {
      ASSERT_TRUE(bimprojd::peek_scan_seq(it.bytes.data(), it.bytes.size(), &s));
      seqs.push_back(s);
    } else {
      EXPECT_EQ(it.bytes, it.kind == Input::kOdometry ? odo : cmd);
    }
  }
  EXPECT_EQ(kinds.size(), 23u);
  EXPECT_EQ(std::count(kinds.begin(), kinds.end(), Input::kCommand), 10);
  EXPECT_EQ(std::count(kinds.begin(), kinds.end(), Input::kOdometry), 10);
  EXPECT_EQ(seqs, (std::vector<int64_t>{8, 9, 10}));
  EXPECT_EQ(kinds[kinds.size() - 3], Input::kScan);  // sweep 10, then its odometry and command
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.scans(), 0u);
}

TEST(InputQueue, NeverShedsWithinTheBound) {
  InputQueue q(2);
  int shed = 0;
  std::vector<int64_t> shed_seqs;
  for (int64_t k = 1; k <= 50; ++k) {
    push(&q, Input::kScan, scan_bytes(k), &shed, &shed_seqs);
    InputQueue::Item it;
    ASSERT_TRUE(q.pop(&it));  // a loop that keeps up: one in, one out
  }
  EXPECT_EQ(shed, 0);
  // Commands alone are never bounded by the sweep limit.
  const std::vector<uint8_t> cmd(10, 3);
  for (int k = 0; k < 1000; ++k) push(&q, Input::kCommand, cmd, &shed, &shed_seqs);
  EXPECT_EQ(shed, 0);
  EXPECT_EQ(q.size(), 1000u);
  EXPECT_EQ(InputQueue(0).max_scans(), 1u);  // at least one sweep can always wait
}

TEST(InputQueue, PeekSeqNeedsALidarScan) {
  int64_t seq = 0;
  const auto b = scan_bytes(123456789012);
  ASSERT_TRUE(bimprojd::peek_scan_seq(b.data(), b.size(), &seq));
  EXPECT_EQ(seq, 123456789012);
  EXPECT_FALSE(bimprojd::peek_scan_seq(b.data(), 23, &seq));
  std::vector<uint8_t> other = b;
  other[0] ^= 0xff;  // another fingerprint
  EXPECT_FALSE(bimprojd::peek_scan_seq(other.data(), other.size(), &seq));
}

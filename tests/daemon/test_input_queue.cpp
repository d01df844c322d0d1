// SPDX-License-Identifier: Apache-2.0
// The loop's inbox and its load-shedding rule (input_queue.hpp, daemon/README.md "Load").
#include <gtest/gtest.h>

#include <bimproj/lidar_scan_t.hpp>
#include <bimproj/odometry_t.hpp>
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

namespace {

std::vector<uint8_t> odometry_bytes(int64_t utime) {
  bimproj::odometry_t m{};
  m.utime = utime;
  m.frame = "map";
  m.child_frame = "base";
  m.pose.orientation[0] = 1.0;
  std::vector<uint8_t> out(static_cast<size_t>(m.getEncodedSize()));
  m.encode(out.data(), 0, static_cast<int>(out.size()));
  return out;
}

}  // namespace

TEST(InputQueue, PeekOdometryUtimeNeedsAnOdometry) {
  int64_t u = 0;
  const auto b = odometry_bytes(-123456789012);
  ASSERT_TRUE(bimprojd::peek_odometry_utime(b.data(), b.size(), &u));
  EXPECT_EQ(u, -123456789012);
  EXPECT_FALSE(bimprojd::peek_odometry_utime(b.data(), 15, &u));
  const auto scan = scan_bytes(7);
  EXPECT_FALSE(bimprojd::peek_odometry_utime(scan.data(), scan.size(), &u));  // another fingerprint
}

// What the gate holds the pose against (gate.hpp odometry_waiting): the newest odometry still
// queued, whatever order it came in, and nothing once it has been handled.
TEST(InputQueue, NewestWaitingOdometry) {
  InputQueue q(2);
  InputQueue::Item shed, out;
  int64_t u = 0;
  EXPECT_FALSE(q.newest_waiting_odometry(&u));
  const auto s1 = scan_bytes(1);
  q.push(Input::kScan, s1.data(), s1.size(), &shed);
  EXPECT_FALSE(q.newest_waiting_odometry(&u));
  const std::vector<uint8_t> o1 = odometry_bytes(3'000'000), o2 = odometry_bytes(2'000'000), bad(40, 7);
  q.push(Input::kOdometry, o1.data(), o1.size(), &shed);
  q.push(Input::kOdometry, o2.data(), o2.size(), &shed);    // overtaken: older than the one before
  q.push(Input::kOdometry, bad.data(), bad.size(), &shed);  // not an odometry_t: no utime
  ASSERT_TRUE(q.newest_waiting_odometry(&u));
  EXPECT_EQ(u, 3'000'000);
  ASSERT_TRUE(q.pop(&out));  // the sweep
  ASSERT_TRUE(q.pop(&out));  // the newest odometry handled
  ASSERT_TRUE(q.newest_waiting_odometry(&u));
  EXPECT_EQ(u, 2'000'000);
  ASSERT_TRUE(q.pop(&out));
  EXPECT_FALSE(q.newest_waiting_odometry(&u));  // only the undecodable one waits
}

// The sweeps' side of the same (gate.hpp scan_waiting): the newest utime of the sweeps still
// queued, read from their bytes; a shed sweep stops counting with the rest.
TEST(InputQueue, NewestWaitingScan) {
  InputQueue q(2);
  InputQueue::Item shed, out;
  int64_t u = 0;
  EXPECT_FALSE(q.newest_waiting_scan(&u));
  const std::vector<uint8_t> o1 = odometry_bytes(9'000'000), bad(40, 7);
  q.push(Input::kOdometry, o1.data(), o1.size(), &shed);
  EXPECT_FALSE(q.newest_waiting_scan(&u));                                // odometry is not a sweep
  const auto s5 = scan_bytes(5), s3 = scan_bytes(3), s4 = scan_bytes(4);  // utime 1000 * seq
  q.push(Input::kScan, s5.data(), s5.size(), &shed);
  q.push(Input::kScan, s3.data(), s3.size(), &shed);  // overtaken
  ASSERT_TRUE(q.newest_waiting_scan(&u));
  EXPECT_EQ(u, 5000);
  EXPECT_TRUE(q.push(Input::kScan, s4.data(), s4.size(), &shed));  // sheds the oldest: seq 5
  ASSERT_TRUE(q.newest_waiting_scan(&u));
  EXPECT_EQ(u, 4000);
  ASSERT_TRUE(q.pop(&out));  // the odometry
  ASSERT_TRUE(q.pop(&out));  // seq 3
  ASSERT_TRUE(q.pop(&out));  // seq 4
  EXPECT_FALSE(q.newest_waiting_scan(&u));
  q.push(Input::kScan, bad.data(), bad.size(), &shed);  // not a lidar_scan_t: no utime
  EXPECT_FALSE(q.newest_waiting_scan(&u));
}

TEST(InputQueue, PeekScanUtimeNeedsALidarScan) {
  int64_t u = 0;
  const auto scan = scan_bytes(42);
  ASSERT_TRUE(bimprojd::peek_scan_utime(scan.data(), scan.size(), &u));
  EXPECT_EQ(u, 42'000);
  EXPECT_FALSE(bimprojd::peek_scan_utime(scan.data(), 15, &u));
  const auto odo = odometry_bytes(1);
  EXPECT_FALSE(bimprojd::peek_scan_utime(odo.data(), odo.size(), &u));  // another fingerprint
}

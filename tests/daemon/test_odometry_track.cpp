// SPDX-License-Identifier: Apache-2.0
// The daemon's odometry state (odometry_track.hpp): what a message changes and what it may not.
#include <gtest/gtest.h>

#include <bimproj/odometry_t.hpp>
#include <string>

#include "odometry_track.hpp"

using bimprojd::OdometryTrack;

namespace {

bimproj::odometry_t msg(int64_t utime, double vx, double wz) {
  bimproj::odometry_t m{};
  m.utime = utime;
  m.linear_velocity[0] = vx;
  m.angular_velocity[2] = wz;
  return m;
}

void pose_at_x(double x, double T[16]) {
  for (int i = 0; i < 16; ++i) T[i] = (i % 5 == 0) ? 1.0 : 0.0;
  T[3] = x;
}

}  // namespace

TEST(OdometryTrack, TakesANewerPoseWithItsTimesAndSpeeds) {
  OdometryTrack t;
  EXPECT_FALSE(t.have());
  double T[16];
  pose_at_x(1.5, T);
  std::string why;
  ASSERT_TRUE(t.take(msg(1000, 0.3, -0.4), T, 77, &why));
  EXPECT_TRUE(t.have());
  EXPECT_EQ(t.utime(), 1000);
  EXPECT_EQ(t.rx_mono_us(), 77);
  EXPECT_DOUBLE_EQ(t.T_map_base()[3], 1.5);
  EXPECT_DOUBLE_EQ(t.linear_speed(), 0.3);
  EXPECT_DOUBLE_EQ(t.angular_speed(), 0.4);
  EXPECT_FALSE(t.stationary(0.05, 1.0));
  EXPECT_FALSE(t.stationary(1.0, 0.05));
  EXPECT_TRUE(t.stationary(0.3, 0.4));
}

// A replayed or reordered message must not move the pose (or its time) back.
TEST(OdometryTrack, RefusesAnOlderOrEqualUtimeAndChangesNothing) {
  OdometryTrack t;
  double T[16];
  pose_at_x(2.0, T);
  std::string why;
  ASSERT_TRUE(t.take(msg(5000, 0.0, 0.0), T, 10, &why));
  double U[16];
  pose_at_x(9.0, U);
  for (int64_t u : {5000, 4999, -1}) {
    EXPECT_FALSE(t.take(msg(u, 1.0, 1.0), U, 20, &why)) << u;
    EXPECT_EQ(why, "utime not increasing");
  }
  EXPECT_EQ(t.utime(), 5000);
  EXPECT_EQ(t.rx_mono_us(), 10);
  EXPECT_DOUBLE_EQ(t.T_map_base()[3], 2.0);
  EXPECT_DOUBLE_EQ(t.linear_speed(), 0.0);
  EXPECT_EQ(t.history().size(), 1u);
}

// The deskew history holds the last history_us of poses, and never fewer than the newest two.
TEST(OdometryTrack, HistoryKeepsTheWindowAndAtLeastTwoPoses) {
  OdometryTrack t(1'000'000);
  double T[16];
  std::string why;
  for (int k = 0; k < 50; ++k) {  // 10 Hz for 5 s
    pose_at_x(0.1 * k, T);
    ASSERT_TRUE(t.take(msg(100'000 * k, 0.0, 0.0), T, k, &why));
  }
  ASSERT_FALSE(t.history().empty());
  EXPECT_EQ(t.history().back().first, 4'900'000);
  EXPECT_GE(t.history().front().first, 4'900'000 - 1'000'000);
  EXPECT_EQ(t.history().size(), 11u);
  EXPECT_DOUBLE_EQ(t.history().front().second[3], 0.1 * 39);
  OdometryTrack sparse(1'000'000);  // 0.2 Hz: each pose older than the window, two kept
  for (int k = 0; k < 4; ++k) ASSERT_TRUE(sparse.take(msg(5'000'000 * k, 0.0, 0.0), T, k, &why));
  EXPECT_EQ(sparse.history().size(), 2u);
}

// SPDX-License-Identifier: Apache-2.0
// The journal's rate limits (log_throttle.hpp): a flood from the bus writes one line per period
// and the line says how many were left out.
#include <gtest/gtest.h>

#include <cstdint>

#include "log_throttle.hpp"

using bimprojd::LogThrottle;

TEST(LogThrottle, AFloodWritesOneLinePerPeriodAndCountsTheRest) {
  LogThrottle t(1'000'000);
  int lines = 0;
  int64_t left_out = -1, total_left_out = 0;
  // 3,000 rejections over 2.999 s (one per ms), as the hostile probe sent them.
  for (int64_t k = 0; k < 3000; ++k) {
    int64_t n = -1;
    if (t.due(5'000'000 + k * 1000, &n)) {
      ++lines;
      left_out = n;
      total_left_out += n;
    }
  }
  EXPECT_EQ(lines, 3);       // at 0, 1 and 2 s
  EXPECT_EQ(left_out, 999);  // the line at 2 s counts the 999 after the one at 1 s
  EXPECT_EQ(total_left_out, 1998);
  int64_t n = -1;
  EXPECT_TRUE(t.due(8'000'000, &n));  // the next line carries the 999 since 2 s
  EXPECT_EQ(n, 999);
}

TEST(LogThrottle, TheFirstEventIsWrittenWhateverTheClockReads) {
  for (int64_t t0 : {int64_t{0}, int64_t{-5}, int64_t{42}}) {
    LogThrottle t(30'000'000);
    int64_t n = -1;
    EXPECT_TRUE(t.due(t0, &n)) << t0;
    EXPECT_EQ(n, 0);
    EXPECT_FALSE(t.due(t0 + 29'999'999));
    EXPECT_TRUE(t.due(t0 + 30'000'000, &n));
    EXPECT_EQ(n, 1);
  }
}

// SPDX-License-Identifier: Apache-2.0
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "config.hpp"

using bimprojd::Config;
using bimprojd::parse_config;

TEST(DaemonConfig, DefaultsAndOverrides) {
  Config c;
  std::string err;
  ASSERT_TRUE(
      parse_config("# comment\n\nsafety.pose_max_age_s = 0.5  # trailing\ngpio.backend=gpiod\ngpio.blank_line = "
                   "5\ngpio.interlock_line = 6\n",
                   &c, &err))
      << err;
  EXPECT_DOUBLE_EQ(c.pose_max_age_s, 0.5);
  EXPECT_EQ(c.gpio, "gpiod");
  EXPECT_EQ(c.lcm_url, "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304");
}

TEST(DaemonConfig, ErrorsNameTheLine) {
  Config c;
  c.pose_max_age_s = 42;  // must stay untouched on failure
  std::string err;
  EXPECT_FALSE(parse_config("gpio.backend = none\nsafety.pose_max_age = 1\n", &c, &err));
  EXPECT_EQ(err, "line 2: unknown key 'safety.pose_max_age'");
  EXPECT_FALSE(parse_config("safety.pose_max_age_s = -1\n", &c, &err));
  EXPECT_NE(err.find("outside"), std::string::npos) << err;
  EXPECT_FALSE(parse_config("safety.pose_max_age_s = nan\n", &c, &err));
  EXPECT_FALSE(parse_config("display.backend = x11\n", &c, &err));
  EXPECT_NE(err.find("offscreen | kms"), std::string::npos) << err;
  EXPECT_FALSE(parse_config("lcm.url = tcpq://1.2.3.4\n", &c, &err));
  EXPECT_FALSE(parse_config("state.dir = relative/path\n", &c, &err));
  EXPECT_FALSE(parse_config("input.max_scan_points = 12abc\n", &c, &err));
  EXPECT_FALSE(parse_config("just words\n", &c, &err));
  EXPECT_EQ(err, "line 1: expected 'key = value'");
  EXPECT_DOUBLE_EQ(c.pose_max_age_s, 42);
}

TEST(DaemonConfig, CameraCheckKeys) {
  Config c;
  std::string err;
  EXPECT_DOUBLE_EQ(c.check_max_error_mm, 2.0);  // DESIGN.md §6's 2 mm outline target
  EXPECT_TRUE(c.check_blank_failed);
  ASSERT_TRUE(parse_config(
      "check.max_error_mm = 3.5\ncheck.search_px = 6\ncheck.min_interval_s = 0\ncheck.blank_failed = 0\n", &c, &err))
      << err;
  EXPECT_DOUBLE_EQ(c.check_max_error_mm, 3.5);
  EXPECT_DOUBLE_EQ(c.check_search_px, 6);
  EXPECT_DOUBLE_EQ(c.check_min_interval_s, 0);
  EXPECT_FALSE(c.check_blank_failed);
  EXPECT_FALSE(parse_config("check.max_error_mm = 0\n", &c, &err));
  EXPECT_FALSE(parse_config("check.search_px = 1\n", &c, &err));
  EXPECT_FALSE(parse_config("check.max_error_mm = nan\n", &c, &err));
  // Applying the refinement: on by default, its limits in mm and degrees.
  Config d;
  EXPECT_TRUE(d.check_refine_apply);
  EXPECT_DOUBLE_EQ(d.check_refine_max_mm, 20);
  EXPECT_DOUBLE_EQ(d.check_refine_max_deg, 1.0);
  ASSERT_TRUE(parse_config("check.refine_apply = 0\ncheck.refine_max_mm = 5\ncheck.refine_max_deg = 0.5\n", &d, &err))
      << err;
  EXPECT_FALSE(d.check_refine_apply);
  EXPECT_DOUBLE_EQ(d.check_refine_max_mm, 5);
  EXPECT_DOUBLE_EQ(d.check_refine_max_deg, 0.5);
  EXPECT_FALSE(parse_config("check.refine_max_deg = 4\n", &d, &err));
  EXPECT_FALSE(parse_config("check.refine_max_mm = 0\n", &d, &err));
  EXPECT_FALSE(parse_config("check.refine_apply = 2\n", &d, &err));
}

TEST(DaemonConfig, DisambiguateKeys) {
  Config d;
  std::string err;
  EXPECT_TRUE(d.disambiguate.enable);  // the claim guard holds a standing claim: an ambiguous robot must move
  EXPECT_TRUE(d.disambiguate.guard);   // a claim made standing still after ambiguity is never taken
  Config g;
  ASSERT_TRUE(parse_config("align.claim_guard = 0\n", &g, &err)) << err;
  EXPECT_FALSE(g.disambiguate.guard);
  EXPECT_FALSE(parse_config("align.claim_guard = 2\n", &g, &err));
  ASSERT_TRUE(
      parse_config("disambiguate.enable = 1\ndisambiguate.max_moves = 5\ndisambiguate.settle_s = 1.5\n"
                   "disambiguate.min_separation = 0.02\n",
                   &d, &err))
      << err;
  EXPECT_TRUE(d.disambiguate.enable);
  EXPECT_EQ(d.disambiguate.max_moves, 5);
  EXPECT_DOUBLE_EQ(d.disambiguate.settle_s, 1.5);
  EXPECT_DOUBLE_EQ(d.disambiguate.min_separation, 0.02);
  Config e;
  EXPECT_FALSE(parse_config("disambiguate.min_separation = 0\n", &e, &err));  // every viewpoint would do
  EXPECT_FALSE(parse_config("disambiguate.max_moves = 21\n", &e, &err));
  // The rays reach no farther than the map does.
  EXPECT_DOUBLE_EQ(bimprojd::limits_for_range(d.disambiguate, 3.0).max_range_m, 3.0);
  EXPECT_DOUBLE_EQ(bimprojd::limits_for_range(d.disambiguate, 80.0).max_range_m, 12.0);
}

TEST(DaemonConfig, ShippedDefaultFileParses) {
  Config c;
  std::string err;
  ASSERT_TRUE(bimprojd::load_config(BIMPROJ_SOURCE_DIR "/config/bimprojd.conf", &c, &err)) << err;
  EXPECT_FALSE(bimprojd::load_config("/nonexistent/bimprojd.conf", &c, &err));
  EXPECT_NE(err.find("cannot open"), std::string::npos);
}

TEST(DaemonConfig, RefusesTwiceSetKeysNulBytesAndDirectories) {
  Config c;
  c.pose_max_age_s = 42;
  std::string err;
  EXPECT_FALSE(
      parse_config("safety.pose_max_age_s = 0.5\nstatus.period_s = 1\nsafety.pose_max_age_s = 0.2\n", &c, &err));
  EXPECT_EQ(err, "line 3: safety.pose_max_age_s is already set on line 1");
  EXPECT_FALSE(parse_config(std::string("state.dir = /var/lib/bimproj\0/x\n", 33), &c, &err));
  EXPECT_EQ(err, "line 1: contains a NUL byte");
  EXPECT_DOUBLE_EQ(c.pose_max_age_s, 42);
  // A directory opens as an empty stream: it must not pass as a config of defaults.
  EXPECT_FALSE(bimprojd::load_config(BIMPROJ_SOURCE_DIR "/config", &c, &err));
  EXPECT_EQ(err, BIMPROJ_SOURCE_DIR "/config: not a regular file");
  EXPECT_FALSE(bimprojd::load_safe_state_config(BIMPROJ_SOURCE_DIR "/config", &c, &err));
}

TEST(DaemonConfig, SafeStateReadsOnlyTheOutputsKeys) {
  // Broken everywhere but in the keys --safe-state needs: those are still read and checked.
  const std::string text =
      "align.min_support = 7\nno equals sign here\nbogus.key = 1\nlcm.url = memq://\n"
      "gpio.backend = gpiod\ngpio.chip = /dev/gpiochip3\ngpio.blank_line = 4\ngpio.interlock_line = 5\n"
      "display.width = 64\nsafety.pose_max_age_s = 0.5\nsafety.pose_max_age_s = 0.6\n";
  Config c;
  std::string err;
  EXPECT_FALSE(parse_config(text, &c, &err));
  ASSERT_TRUE(bimprojd::parse_safe_state_config(text, &c, &err)) << err;
  EXPECT_EQ(c.lcm_url, "memq://");
  EXPECT_EQ(c.gpio, "gpiod");
  EXPECT_EQ(c.gpio_chip, "/dev/gpiochip3");
  EXPECT_EQ(c.gpio_blank_line, 4);
  EXPECT_EQ(c.display_width, 64);
  EXPECT_DOUBLE_EQ(c.pose_max_age_s, Config{}.pose_max_age_s);  // not its key: never read
  // Its own keys keep every check: a GPIO wiring it cannot trust is an error, not a guess.
  EXPECT_FALSE(bimprojd::parse_safe_state_config("gpio.backend = gpiod\ngpio.blank_line = 4\n", &c, &err));
  EXPECT_NE(err.find("gpio.interlock_line"), std::string::npos) << err;
  EXPECT_FALSE(bimprojd::parse_safe_state_config("gpio.blank_line = x\n", &c, &err));
  EXPECT_EQ(err, "line 1: gpio.blank_line: 'x' is not an integer");
}

TEST(DaemonConfig, TrafficOffTheHostMustBeMeant) {
  Config c;
  std::string err;
  EXPECT_FALSE(parse_config("lcm.url = udpm://239.255.76.67:7667?ttl=1\n", &c, &err));
  EXPECT_EQ(err, "lcm.url: ttl=1 sends off this host; set lcm.allow_network = 1 to mean it");
  EXPECT_TRUE(parse_config("lcm.url = udpm://239.255.76.67:7667?ttl=1\nlcm.allow_network = 1\n", &c, &err)) << err;
  EXPECT_TRUE(c.lcm_allow_network);
  EXPECT_TRUE(parse_config("lcm.url = udpm://239.255.76.67:7667\n", &c, &err)) << err;  // LCM's default ttl is 0
  EXPECT_FALSE(
      parse_config("lcm.url = udpm://239.255.76.67:7667?recv_buf_size=1&ttl=x\nlcm.allow_network = 1\n", &c, &err));
  EXPECT_EQ(err, "lcm.url: ttl must be an integer in [0, 255]");
  EXPECT_FALSE(bimprojd::parse_safe_state_config("lcm.url = udpm://239.255.76.67:7667?ttl=3\n", &c, &err));
}

TEST(DaemonConfig, RobotIdIsChecked) {
  Config c;
  std::string err;
  EXPECT_EQ(c.lcm_robot_id, "");  // default: the bare channel names, as before robot ids
  ASSERT_TRUE(parse_config("lcm.robot_id = site3-arm_2\n", &c, &err)) << err;
  EXPECT_EQ(c.lcm_robot_id, "site3-arm_2");
  ASSERT_TRUE(parse_config("lcm.robot_id =\n", &c, &err)) << err;
  EXPECT_EQ(c.lcm_robot_id, "");
  c.lcm_robot_id = "keep";
  EXPECT_FALSE(parse_config("lcm.robot_id = a/b\n", &c, &err));
  EXPECT_EQ(err, "line 1: lcm.robot_id: robot id 'a/b' may only hold A-Z a-z 0-9 _ -");
  EXPECT_FALSE(parse_config("lcm.robot_id = r2 d2\n", &c, &err));
  EXPECT_FALSE(parse_config("lcm.robot_id = abcdefghijklmnopq\n", &c, &err));  // 17
  EXPECT_NE(err.find("longer than 16"), std::string::npos) << err;
  EXPECT_EQ(c.lcm_robot_id, "keep");  // a refused file changes nothing
}

// The key table (issue #15 point 4): a key forwarded to libcore has libcore's range, type and unit
// by construction, and libcore's default unless the row says why not.
TEST(DaemonConfig, ForwardedKeysUseTheLibcoreTable) {
  size_t forwarded = 0;
  const Config defaults;
  for (const auto& k : bimprojd::config_keys()) {
    if (k.libcore_component < 0) continue;
    ++forwarded;
    SCOPED_TRACE(k.name);
    double def = 0, lo = 0, hi = 0;
    const char* unit = nullptr;
    ASSERT_TRUE(bimprojd::libcore_setting(k.libcore_component, k.libcore_name, &def, &lo, &hi, &unit));
    EXPECT_EQ(k.min, lo);
    EXPECT_EQ(k.max, hi);
    EXPECT_EQ(k.unit, unit);
    EXPECT_EQ(std::stod(k.default_value) == def, k.own_default.empty()) << k.default_value << " vs " << def;
    // The bounds parse, just past them does not.
    Config c;
    std::string err;
    if (k.type == bimprojd::ConfigKeyType::kFlag) continue;
    char past[64];
    std::snprintf(past, sizeof past, "%.17g", hi + std::max(1.0, std::fabs(hi)) * 1e-3);
    EXPECT_FALSE(parse_config(k.name + " = " + past + "\n", &c, &err));
    EXPECT_NE(err.find("outside"), std::string::npos) << err;
  }
  EXPECT_GE(forwarded, 29u);  // align 8, reloc 8, map 8, planes 3, check 2
  EXPECT_DOUBLE_EQ(defaults.align_min_support, bimprojd::libcore_default(BIMPROJ_SETTINGS_ALIGNMENT, "min_support"));
  Config c;
  std::string err;
  EXPECT_FALSE(parse_config("align.max_distance_m = 5\n", &c, &err));  // libcore's old 10 m bound is gone
  EXPECT_NE(err.find("[0.010000, 2.000000]"), std::string::npos) << err;
}

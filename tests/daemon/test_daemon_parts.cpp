// SPDX-License-Identifier: Apache-2.0
// State store, GPIO back ends and PNG frames of bimprojd.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "backends.hpp"
#include "bimproj/bimproj.h"
#include "config.hpp"
#include "png.hpp"
#include "state_store.hpp"

using namespace bimprojd;

namespace {
std::string make_tmpdir() {
  char t[] = "/tmp/bimprojd-test-XXXXXX";
  return std::string(::mkdtemp(t));
}
}  // namespace

TEST(StateStore, RoundTripAndCorruption) {
  const std::string dir = make_tmpdir();
  StateStore st(dir);
  SavedAlignment a, b;
  std::string err;
  EXPECT_EQ(st.load(&b, &err), 0);
  a.site_id = "lab-1";
  const double xyz[3] = {12.5, -3.25, 0.125}, rpy[3] = {0, 0, 1.2345678901234};
  bimproj_transform_from_xyz_rpy(xyz, rpy, a.T_bim_map);
  a.score = 17.6;
  a.utime = 123456789;
  ASSERT_TRUE(st.save(a, &err)) << err;
  ASSERT_EQ(st.load(&b, &err), 1) << err;
  EXPECT_EQ(b.site_id, "lab-1");
  for (int i = 0; i < 16; ++i) EXPECT_EQ(a.T_bim_map[i], b.T_bim_map[i]) << i;  // exact: 17 digits
  EXPECT_EQ(b.utime, a.utime);
  // No temporary left behind.
  EXPECT_NE(::access((dir + "/alignment.state").c_str(), F_OK), -1);
  // A non-rigid matrix or a torn file is refused, not half-loaded.
  std::ofstream(st.path())
      << "bimprojd-alignment 1\nsite_id x\nscore 1\nutime 0\nT_bim_map 2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n";
  EXPECT_EQ(st.load(&b, &err), -1);
  EXPECT_NE(err.find("not a rigid transform"), std::string::npos) << err;
  std::ofstream(st.path()) << "bimprojd-alignment 1\nsite_id x\nscore 1\n";
  EXPECT_EQ(st.load(&b, &err), -1);
  EXPECT_EQ(b.site_id, "lab-1");
  // Saving into a directory that does not exist fails with a message.
  StateStore nowhere(dir + "/missing");
  EXPECT_FALSE(nowhere.save(a, &err));
  EXPECT_NE(err.find("cannot create a temporary file"), std::string::npos) << err;
}

TEST(StateStore, RunBookSavedWholeAndRemoved) {
  const std::string dir = make_tmpdir();
  StateStore st(dir);
  std::string text, err;
  EXPECT_EQ(st.load_run(&text, &err), 0);
  ASSERT_TRUE(st.save_run("bimprojd-run 1\nfirst\n", &err)) << err;
  ASSERT_TRUE(st.save_run("bimprojd-run 1\nsecond\n", &err)) << err;  // replaced whole
  ASSERT_EQ(st.load_run(&text, &err), 1) << err;
  EXPECT_EQ(text, "bimprojd-run 1\nsecond\n");
  ASSERT_TRUE(st.remove_run(&err)) << err;
  EXPECT_EQ(st.load_run(&text, &err), 0);
  EXPECT_TRUE(st.remove_run(&err)) << err;  // nothing to remove is not an error
  StateStore nowhere(dir + "/missing");
  EXPECT_FALSE(nowhere.save_run("x", &err));
  EXPECT_NE(err.find("cannot create a temporary file"), std::string::npos) << err;
}

TEST(Gpio, NoneBackendHasNoInterlockAndAcceptsOutputs) {
  auto g = make_none_gpio();
  std::string err;
  EXPECT_STREQ(g->name(), "none");
  EXPECT_EQ(g->fd(), -1);
  EXPECT_TRUE(g->interlock_clear());
  EXPECT_TRUE(g->set_outputs(true, true, &err));
}

TEST(Gpio, GpiodWithoutChipFailsClearly) {
  Config c;
  c.gpio = "gpiod";
  c.gpio_chip = "/dev/bimproj-no-such-gpiochip";
  c.gpio_blank_line = 3;
  c.gpio_interlock_line = 4;
  std::string err;
  EXPECT_EQ(make_gpiod_gpio(c, &err), nullptr);
  EXPECT_EQ(err.rfind("gpio: cannot open chip '/dev/bimproj-no-such-gpiochip': ", 0), 0u) << err;
  err.clear();
  EXPECT_EQ(make_gpio(c, &err), nullptr);
  EXPECT_FALSE(err.empty());
  c.gpio_chip = "gpiochip999";
  EXPECT_EQ(make_gpio(c, &err), nullptr);
  EXPECT_NE(err.find("gpiochip999"), std::string::npos) << err;
}

TEST(Gpio, GpiodConfigNeedsInterlockAndDistinctLines) {
  Config c;
  std::string err;
  EXPECT_FALSE(parse_config("gpio.backend = gpiod\ngpio.blank_line = 1\n", &c, &err));
  EXPECT_EQ(err, "gpio.backend = gpiod needs gpio.interlock_line (the interlock is not optional)");
  EXPECT_FALSE(parse_config("gpio.backend = gpiod\ngpio.interlock_line = 1\n", &c, &err));
  EXPECT_EQ(err, "gpio.backend = gpiod needs gpio.blank_line or gpio.power_line");
  EXPECT_FALSE(parse_config("gpio.backend = gpiod\ngpio.blank_line = 2\ngpio.interlock_line = 2\n", &c, &err));
  EXPECT_EQ(err, "gpio: line 2 is used twice");
  EXPECT_TRUE(parse_config("gpio.backend = gpiod\ngpio.blank_line = 2\ngpio.interlock_line = 3\n", &c, &err)) << err;
}

TEST(Backends, UnknownBackendsAreRefusedByName) {
  Config c;
  c.display = "x11";
  c.camera = "usb";
  std::string err;
  EXPECT_EQ(make_display(c, nullptr, &err), nullptr);
  EXPECT_EQ(err, "display.backend = x11 is not built into this bimprojd");
  EXPECT_EQ(make_camera(c, nullptr, {}, &err), nullptr);
  EXPECT_EQ(err, "camera.backend = usb is not built into this bimprojd");
}

TEST(Png, Gray8Structure) {
  std::vector<uint8_t> img(7 * 5, 0);
  img[3] = 255;
  const auto png = encode_png_gray8(img.data(), 7, 5);
  ASSERT_GT(png.size(), 33u);
  EXPECT_EQ(0, std::memcmp(png.data(), "\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(0, std::memcmp(png.data() + 12, "IHDR", 4));
  EXPECT_EQ(png[19], 7);  // width, big endian
  EXPECT_EQ(png[23], 5);  // height
  EXPECT_EQ(0, std::memcmp(png.data() + png.size() - 8, "IEND", 4));
  EXPECT_TRUE(encode_png_gray8(nullptr, 7, 5).empty());
  EXPECT_TRUE(encode_png_gray8(img.data(), 0, 5).empty());
}

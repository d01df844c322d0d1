// SPDX-License-Identifier: Apache-2.0
// bimprojd's display and camera back ends (kms, v4l2, lcm) through the same calls the daemon
// makes: make_display / make_camera by config. This machine has no /dev/dri and no camera, so
// kms and v4l2 are tested on what a deployment gets wrong (a missing node, the wrong kind of
// file); the lcm camera on real in-process LCM (memq://).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <bimproj/camera_frame_t.hpp>
#include <bimproj/channels.hpp>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdlib>
#include <fstream>
#include <lcm/lcm-cpp.hpp>

#include "backends.hpp"
#include "config.hpp"

using namespace bimprojd;

namespace {

std::string tmp_regular_file() {
  char t[] = "/tmp/bimprojd-backend-XXXXXX";
  const int fd = ::mkstemp(t);
  if (fd >= 0) ::close(fd);
  return t;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST(BackendsBuilt, ConfigRefusesWhatIsNotBuiltIn) {
  Config c;
  std::string err;
  EXPECT_TRUE(backend_built("display", "offscreen"));
  EXPECT_TRUE(backend_built("camera", "lcm"));
  EXPECT_TRUE(backend_built("gpio", "gpiod"));
  EXPECT_FALSE(backend_built("display", "x11"));
#ifdef BIMPROJD_HAVE_KMS
  EXPECT_TRUE(parse_config("display.backend = kms\n", &c, &err)) << err;
  EXPECT_EQ(c.display, "kms");
#else
  EXPECT_FALSE(parse_config("display.backend = kms\n", &c, &err));
  EXPECT_TRUE(contains(err, "'kms' is not built into this bimprojd")) << err;
#endif
#ifdef BIMPROJD_HAVE_V4L2
  EXPECT_TRUE(parse_config("camera.backend = v4l2\n", &c, &err)) << err;
  EXPECT_EQ(c.camera, "v4l2");
#else
  EXPECT_FALSE(parse_config("camera.backend = v4l2\n", &c, &err));
  EXPECT_TRUE(contains(err, "'v4l2' is not built into this bimprojd")) << err;
#endif
}

TEST(BackendsConfig, DisplayModeAndCameraKeys) {
  Config c;
  std::string err;
  ASSERT_TRUE(
      parse_config("display.width = 1280\ndisplay.height = 800\ndisplay.mode = 1280x800@60\n"
                   "display.connector = HDMI-A-1\ndisplay.device = /dev/dri/card1\n",
                   &c, &err))
      << err;
  EXPECT_EQ(c.display_mode, "1280x800@60");
  EXPECT_EQ(c.display_connector, "HDMI-A-1");
  EXPECT_EQ(c.display_device, "/dev/dri/card1");
  EXPECT_TRUE(parse_config("display.mode = 1920x1080\n", &c, &err)) << err;  // the default display.width x height
  EXPECT_FALSE(parse_config("display.mode = 1280x720\n", &c, &err));
  EXPECT_EQ(err, "display.mode 1280x720 is not display.width x display.height (1920x1080)");
  EXPECT_FALSE(parse_config("display.mode = 1920x1080@\n", &c, &err));
  EXPECT_TRUE(contains(err, "is not auto, WIDTHxHEIGHT or WIDTHxHEIGHT@HZ")) << err;
  EXPECT_FALSE(parse_config("display.mode = 1920x1080@60Hz\n", &c, &err));
  EXPECT_FALSE(parse_config("display.device = dri/card0\n", &c, &err));
  EXPECT_EQ(err, "line 1: display.device: must be an absolute path");
  ASSERT_TRUE(
      parse_config("camera.format = YUYV\ncamera.width = 640\ncamera.height = 480\ncamera.frame_rate_hz = 29.97\n"
                   "camera.intrinsics = 600 600 319.5 239.5\ncamera.T_projector_camera = 0.05 0 0 0 0.1 0\n",
                   &c, &err))
      << err;
  EXPECT_EQ(c.camera_format, "YUYV");
  EXPECT_TRUE(c.camera_T_projector_camera_known);
  EXPECT_FALSE(parse_config("camera.format = MJPG\n", &c, &err));
  EXPECT_TRUE(contains(err, "GREY | YUYV | UYVY | NV12")) << err;
  EXPECT_FALSE(parse_config("camera.intrinsics = -1 600 320 240\n", &c, &err));
  EXPECT_EQ(err, "camera.intrinsics: fx and fy must be > 0 (or all 0: not calibrated)");
  EXPECT_FALSE(parse_config("camera.T_projector_camera = 5 0 0 0 0 0\n", &c, &err));
  EXPECT_FALSE(parse_config("camera.format = NV12\ncamera.width = 641\n", &c, &err));
  EXPECT_EQ(err, "camera.format NV12 needs an even camera.width and camera.height");
}

#ifdef BIMPROJD_HAVE_KMS
TEST(KmsDisplay, MissingNodeIsAClearError) {
  Config c;
  c.display = "kms";
  c.display_device = "/dev/dri/bimproj-no-card";
  std::string err;
  EXPECT_EQ(make_display(c, nullptr, &err), nullptr);
  EXPECT_TRUE(contains(err, "kms: no DRM device node /dev/dri/bimproj-no-card (No such file or directory)")) << err;
}

TEST(KmsDisplay, NonDrmFilesAreRefused) {
  Config c;
  c.display = "kms";
  std::string err;
  for (const std::string& dev : {std::string("/dev/null"), tmp_regular_file()}) {
    c.display_device = dev;
    EXPECT_EQ(make_display(c, nullptr, &err), nullptr);
    EXPECT_EQ(err, "kms: " + dev + " is not a DRM device node (want /dev/dri/cardN)");
  }
}

// A card node whose driver is not there (a stale /dev entry, a module not loaded): the kernel
// refuses the open. Needs mknod (root); this test machine's kernel has no DRM at all.
TEST(KmsDisplay, NodeWithoutADriverIsAClearError) {
  char dir[] = "/tmp/bimprojd-dri-XXXXXX";
  ASSERT_NE(::mkdtemp(dir), nullptr);
  const std::string node = std::string(dir) + "/card0";
  if (::mknod(node.c_str(), S_IFCHR | 0600, makedev(226, 0)) != 0) GTEST_SKIP() << "mknod: " << std::strerror(errno);
  Config c;
  c.display = "kms";
  c.display_device = node;
  std::string err;
  std::unique_ptr<Display> d = make_display(c, nullptr, &err);
  ::unlink(node.c_str());
  ::rmdir(dir);
  if (d) GTEST_SKIP() << "this kernel has a DRM driver at 226:0";
  EXPECT_TRUE(contains(err, "kms: cannot open " + node + ": ") || contains(err, "is not a KMS device")) << err;
}
#endif

#ifdef BIMPROJD_HAVE_V4L2
TEST(V4l2Camera, MissingDeviceIsAClearError) {
  Config c;
  c.camera = "v4l2";
  c.camera_device = "/dev/bimproj-no-video";
  std::string err;
  EXPECT_EQ(make_camera(c, nullptr, {}, &err), nullptr);
  EXPECT_TRUE(contains(err, "camera: v4l2: no device /dev/bimproj-no-video (No such file or directory)")) << err;
}

TEST(V4l2Camera, NonV4l2FilesAreRefused) {
  Config c;
  c.camera = "v4l2";
  std::string err;
  c.camera_device = "/dev/null";  // a character device that knows no V4L2 ioctl
  EXPECT_EQ(make_camera(c, nullptr, {}, &err), nullptr);
  EXPECT_TRUE(contains(err, "camera: v4l2: /dev/null is not a V4L2 device (VIDIOC_QUERYCAP: ")) << err;
  c.camera_device = tmp_regular_file();
  EXPECT_EQ(make_camera(c, nullptr, {}, &err), nullptr);
  EXPECT_EQ(err, "camera: v4l2: " + c.camera_device + " is not a device node");
}

// A video node whose driver is not there (camera module not loaded): the kernel refuses the open.
TEST(V4l2Camera, NodeWithoutADriverIsAClearError) {
  char dir[] = "/tmp/bimprojd-video-XXXXXX";
  ASSERT_NE(::mkdtemp(dir), nullptr);
  const std::string node = std::string(dir) + "/video0";
  if (::mknod(node.c_str(), S_IFCHR | 0600, makedev(81, 0)) != 0) GTEST_SKIP() << "mknod: " << std::strerror(errno);
  Config c;
  c.camera = "v4l2";
  c.camera_device = node;
  std::string err;
  std::unique_ptr<Camera> cam = make_camera(c, nullptr, {}, &err);
  ::unlink(node.c_str());
  ::rmdir(dir);
  if (cam) GTEST_SKIP() << "this kernel has a V4L2 driver at 81:0";
  EXPECT_TRUE(contains(err, "camera: v4l2: cannot open " + node + ": ") || contains(err, "is not a")) << err;
}
#endif

namespace {

bimproj::camera_frame_t camera_msg(int w, int h, int8_t enc) {
  bimproj::camera_frame_t m{};
  m.utime = 1234567;
  m.seq = 7;
  m.width = w;
  m.height = h;
  const double K[9] = {500, 0, 1.5, 0, 501, 1, 0, 0, 1};
  std::copy(K, K + 9, m.K);
  m.distortion[0] = -0.1;
  m.T_projector_camera.position[0] = 0.05;
  m.T_projector_camera.orientation[0] = 1;
  m.encoding = enc;
  const int ch = enc == bimproj::camera_frame_t::ENCODING_RGB8 ? 3 : 1;
  for (int i = 0; i < w * h * ch; ++i) m.data.push_back(static_cast<uint8_t>(i * 10));
  m.num_bytes = static_cast<int32_t>(m.data.size());
  return m;
}

void pump(lcm::LCM& lcm) {
  while (lcm.handleTimeout(0) > 0) {}
}

}  // namespace

TEST(LcmCamera, ReceivesFramesAndRejectsBadOnes) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  Config c;
  c.camera = "lcm";
  std::vector<std::string> rejects;
  std::string err;
  auto cam = make_camera(
      c, &lcm, [&](const std::string& ch, const std::string& why) { rejects.push_back(ch + ": " + why); }, &err);
  ASSERT_NE(cam, nullptr) << err;
  EXPECT_STREQ(cam->name(), "lcm");
  EXPECT_EQ(cam->fd(), -1);
  EXPECT_EQ(cam->latest(), nullptr);

  auto m = camera_msg(4, 3, bimproj::camera_frame_t::ENCODING_GRAY8);
  lcm.publish(bimproj::channels::CAMERA_FRAME, &m);
  pump(lcm);
  ASSERT_NE(cam->latest(), nullptr);
  const CameraFrame& f = *cam->latest();
  EXPECT_EQ(f.utime, 1234567);
  EXPECT_EQ(f.seq, 7);
  EXPECT_EQ(f.width, 4);
  EXPECT_EQ(f.height, 3);
  ASSERT_EQ(f.gray.size(), 12u);
  EXPECT_EQ(f.gray[11], 110);
  EXPECT_TRUE(f.has_intrinsics);
  EXPECT_DOUBLE_EQ(f.K[4], 501);
  EXPECT_DOUBLE_EQ(f.distortion[0], -0.1);
  EXPECT_TRUE(f.has_T_projector_camera);
  EXPECT_DOUBLE_EQ(f.T_projector_camera[3], 0.05);
  EXPECT_TRUE(rejects.empty());

  // RGB8: BT.601 luma.
  auto rgb = camera_msg(2, 1, bimproj::camera_frame_t::ENCODING_RGB8);
  rgb.data = {255, 0, 0, 0, 0, 255};
  rgb.seq = 8;
  lcm.publish(bimproj::channels::CAMERA_FRAME, &rgb);
  pump(lcm);
  ASSERT_EQ(cam->frames(), 2);
  EXPECT_EQ(cam->latest()->gray, (std::vector<uint8_t>{77, 29}));

  // Bad messages are rejected with a reason and leave the newest good frame in place.
  auto wrong = camera_msg(4, 3, bimproj::camera_frame_t::ENCODING_GRAY8);
  wrong.width = 5;
  lcm.publish(bimproj::channels::CAMERA_FRAME, &wrong);
  auto nan = camera_msg(4, 3, bimproj::camera_frame_t::ENCODING_GRAY8);
  nan.K[0] = std::nan("");
  lcm.publish(bimproj::channels::CAMERA_FRAME, &nan);
  auto png = camera_msg(4, 3, bimproj::camera_frame_t::ENCODING_PNG);
  lcm.publish(bimproj::channels::CAMERA_FRAME, &png);
  // A hostile byte count, hand-written past the encoder: refused before decoding.
  std::vector<uint8_t> buf(static_cast<size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  const size_t off = 8 + 8 + 8 + 4 + 4 + 72 + 40 + 56 + 1;
  buf[off] = 0x7f, buf[off + 1] = 0xff, buf[off + 2] = 0xff, buf[off + 3] = 0xff;
  lcm.publish(bimproj::channels::CAMERA_FRAME, buf.data(), static_cast<unsigned>(buf.size()));
  pump(lcm);
  ASSERT_EQ(rejects.size(), 4u);
  EXPECT_EQ(rejects[0], "BIMPROJ_CAMERA_FRAME: num_bytes 12 does not match 5x3 GRAY8");
  EXPECT_EQ(rejects[1], "BIMPROJ_CAMERA_FRAME: non-finite intrinsics, distortion or T_projector_camera");
  EXPECT_EQ(rejects[2], "BIMPROJ_CAMERA_FRAME: encoding 1 not accepted (GRAY8 or RGB8)");
  EXPECT_TRUE(contains(rejects[3], "num_bytes = 2147483647 exceeds the limit")) << rejects[3];
  EXPECT_EQ(cam->frames(), 2);
  EXPECT_EQ(cam->latest()->seq, 8);
}

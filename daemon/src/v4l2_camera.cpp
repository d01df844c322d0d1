// SPDX-License-Identifier: Apache-2.0
// camera.backend = v4l2: the check camera through V4L2 mmap streaming. Non-blocking: the
// fd is in the daemon's poll loop and each readable event dequeues whatever is ready, keeps
// the newest frame's luma and hands the buffers straight back to the driver.
#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "backends.hpp"
#include "bimproj/bimproj.h"
#include "config.hpp"

namespace bimprojd {
namespace {

int xioctl(int fd, unsigned long req, void* arg) {
  int r;
  do r = ::ioctl(fd, req, arg);
  while (r < 0 && errno == EINTR);
  return r;
}

std::string fourcc_str(uint32_t f) {
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) s[i] = static_cast<char>((f >> (8 * i)) & 0xff);
  return s;
}

uint32_t fourcc_of(const std::string& name) {
  if (name == "GREY") return V4L2_PIX_FMT_GREY;
  if (name == "YUYV") return V4L2_PIX_FMT_YUYV;
  if (name == "UYVY") return V4L2_PIX_FMT_UYVY;
  if (name == "NV12") return V4L2_PIX_FMT_NV12;
  return 0;
}

class V4l2Camera final : public Camera {
 public:
  ~V4l2Camera() override {
    if (fd_ >= 0 && streaming_) {
      v4l2_buf_type t = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      xioctl(fd_, VIDIOC_STREAMOFF, &t);
    }
    for (auto& b : bufs_)
      if (b.p != MAP_FAILED) ::munmap(b.p, b.len);
    if (fd_ >= 0) ::close(fd_);
  }
  const char* name() const override { return "v4l2"; }
  int fd() const override { return fd_; }

  bool open(const Config& c, std::string* error) {
    if (!open_device(c.camera_device, error) || !set_format(c, error) || !set_frame_rate(c, error) ||
        !start_streaming(c, error))
      return false;
    describe(c);
    return true;
  }

  bool on_readable(std::string* error) override {
    // Drain: under load several buffers may be ready; only the newest is kept.
    for (;;) {
      v4l2_buffer b{};
      b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      b.memory = V4L2_MEMORY_MMAP;
      if (xioctl(fd_, VIDIOC_DQBUF, &b) != 0) {
        if (errno == EAGAIN) return true;
        *error = "camera: v4l2: " + card_ + ": VIDIOC_DQBUF: " + std::strerror(errno);
        return false;
      }
      const bool whole = b.index < bufs_.size() && !(b.flags & V4L2_BUF_FLAG_ERROR) && b.bytesused >= min_bytes_;
      if (whole) take(static_cast<const uint8_t*>(bufs_[b.index].p), b);
      if (xioctl(fd_, VIDIOC_QBUF, &b) != 0) {
        *error = "camera: v4l2: " + card_ + ": VIDIOC_QBUF: " + std::strerror(errno);
        return false;
      }
    }
  }

 private:
  // A V4L2 single-planar capture node with streaming I/O.
  bool open_device(const std::string& dev, std::string* error) {
    struct stat st {};
    if (::stat(dev.c_str(), &st) != 0) {
      *error = "camera: v4l2: no device " + dev + " (" + std::strerror(errno) +
               "): camera unplugged, or camera.device is wrong";
      return false;
    }
    if (!S_ISCHR(st.st_mode)) {
      *error = "camera: v4l2: " + dev + " is not a device node";
      return false;
    }
    fd_ = ::open(dev.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) {
      *error = "camera: v4l2: cannot open " + dev + ": " + std::strerror(errno);
      return false;
    }
    v4l2_capability cap{};
    if (xioctl(fd_, VIDIOC_QUERYCAP, &cap) != 0) {
      *error = "camera: v4l2: " + dev + " is not a V4L2 device (VIDIOC_QUERYCAP: " + std::strerror(errno) + ")";
      return false;
    }
    const uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) {
      *error = "camera: v4l2: " + dev + " (" + reinterpret_cast<const char*>(cap.card) +
               ") is not a single-planar video capture device (a metadata or output node?)";
      return false;
    }
    if (!(caps & V4L2_CAP_STREAMING)) {
      *error = "camera: v4l2: " + dev + " does not support streaming I/O";
      return false;
    }
    card_ = reinterpret_cast<const char*>(cap.card);
    return true;
  }

  bool set_format(const Config& c, std::string* error) {
    const std::string& dev = c.camera_device;
    // The format must be one the driver lists: S_FMT would silently substitute another.
    const uint32_t want = fourcc_of(c.camera_format);
    std::string offered;
    bool found = false;
    for (uint32_t i = 0;; ++i) {
      v4l2_fmtdesc d{};
      d.index = i;
      d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      if (xioctl(fd_, VIDIOC_ENUM_FMT, &d) != 0) break;
      offered += (offered.empty() ? "" : ", ") + fourcc_str(d.pixelformat);
      found = found || d.pixelformat == want;
    }
    if (!found) {
      *error = "camera: v4l2: " + dev + " does not offer format " + c.camera_format +
               " (offers: " + (offered.empty() ? "none" : offered) + ")";
      return false;
    }
    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    f.fmt.pix.width = static_cast<uint32_t>(c.camera_width);
    f.fmt.pix.height = static_cast<uint32_t>(c.camera_height);
    f.fmt.pix.pixelformat = want;
    f.fmt.pix.field = V4L2_FIELD_NONE;
    if (xioctl(fd_, VIDIOC_S_FMT, &f) != 0) {
      *error = "camera: v4l2: setting " + c.camera_format + " " + std::to_string(c.camera_width) + "x" +
               std::to_string(c.camera_height) + " failed: " + std::strerror(errno);
      return false;
    }
    if (f.fmt.pix.pixelformat != want || int64_t(f.fmt.pix.width) != c.camera_width ||
        int64_t(f.fmt.pix.height) != c.camera_height) {
      *error = "camera: v4l2: " + dev + " does not offer " + c.camera_format + " " + std::to_string(c.camera_width) +
               "x" + std::to_string(c.camera_height) + " (the driver chose " + fourcc_str(f.fmt.pix.pixelformat) + " " +
               std::to_string(f.fmt.pix.width) + "x" + std::to_string(f.fmt.pix.height) + ")";
      return false;
    }
    if (f.fmt.pix.field != V4L2_FIELD_NONE && f.fmt.pix.field != V4L2_FIELD_ANY) {
      *error = "camera: v4l2: " + dev + " delivers interlaced fields; the check needs progressive frames";
      return false;
    }
    fmt_ = want;
    w_ = int(f.fmt.pix.width);
    h_ = int(f.fmt.pix.height);
    stride_ = f.fmt.pix.bytesperline;
    const size_t bpp = (want == V4L2_PIX_FMT_YUYV || want == V4L2_PIX_FMT_UYVY) ? 2 : 1;
    if (stride_ < size_t(w_) * bpp) stride_ = size_t(w_) * bpp;
    min_bytes_ = stride_ * size_t(h_);  // the luma plane is all that is read
    return true;
  }

  // Only where the driver lets the rate be set (V4L2_CAP_TIMEPERFRAME); otherwise it is the driver's.
  bool set_frame_rate(const Config& c, std::string* error) {
    const std::string& dev = c.camera_device;
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd_, VIDIOC_G_PARM, &parm) == 0 && (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
      // Rates are rational; ask for 1000 / (1000 * hz) so fractional rates (29.97) survive.
      parm.parm.capture.timeperframe.numerator = 1000;
      parm.parm.capture.timeperframe.denominator = static_cast<uint32_t>(std::lround(c.camera_frame_rate_hz * 1000));
      if (xioctl(fd_, VIDIOC_S_PARM, &parm) != 0) {
        *error =
            "camera: v4l2: setting " + std::to_string(c.camera_frame_rate_hz) + " Hz failed: " + std::strerror(errno);
        return false;
      }
      const auto& tpf = parm.parm.capture.timeperframe;
      const double got = tpf.numerator ? double(tpf.denominator) / tpf.numerator : 0;
      if (std::fabs(got - c.camera_frame_rate_hz) > 0.01 * c.camera_frame_rate_hz) {
        *error = "camera: v4l2: " + dev + " does not offer " + std::to_string(c.camera_frame_rate_hz) +
                 " Hz at this size (the driver chose " + std::to_string(got) + " Hz)";
        return false;
      }
    }
    return true;
  }

  bool start_streaming(const Config& c, std::string* error) {
    const std::string& dev = c.camera_device;
    v4l2_requestbuffers rb{};
    rb.count = static_cast<uint32_t>(c.camera_buffers);
    rb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    rb.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_REQBUFS, &rb) != 0 || rb.count < 2) {
      *error = "camera: v4l2: " + dev +
               " cannot give mmap buffers: " + (rb.count < 2 ? std::string("fewer than 2") : std::strerror(errno));
      return false;
    }
    bufs_.resize(rb.count);
    for (uint32_t i = 0; i < rb.count; ++i) {
      v4l2_buffer b{};
      b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      b.memory = V4L2_MEMORY_MMAP;
      b.index = i;
      if (xioctl(fd_, VIDIOC_QUERYBUF, &b) != 0) {
        *error = std::string("camera: v4l2: VIDIOC_QUERYBUF: ") + std::strerror(errno);
        return false;
      }
      bufs_[i].len = b.length;
      bufs_[i].p = ::mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
      if (bufs_[i].p == MAP_FAILED) {
        *error = std::string("camera: v4l2: mmap: ") + std::strerror(errno);
        return false;
      }
      if (xioctl(fd_, VIDIOC_QBUF, &b) != 0) {
        *error = std::string("camera: v4l2: VIDIOC_QBUF: ") + std::strerror(errno);
        return false;
      }
    }
    v4l2_buf_type t = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd_, VIDIOC_STREAMON, &t) != 0) {
      *error = std::string("camera: v4l2: VIDIOC_STREAMON: ") + std::strerror(errno);
      return false;
    }
    streaming_ = true;
    return true;
  }

  // What every frame carries beside its pixels: size, calibration, mount.
  void describe(const Config& c) {
    latest_.width = w_;
    latest_.height = h_;
    const auto& k = c.camera_fx_fy_cx_cy;
    latest_.has_intrinsics = k[0] > 0 && k[1] > 0;
    const double K[9] = {k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1};
    std::memcpy(latest_.K, K, sizeof K);
    std::memcpy(latest_.distortion, c.camera_distortion.data(), sizeof latest_.distortion);
    latest_.has_T_projector_camera = c.camera_T_projector_camera_known;
    const auto& x = c.camera_T_projector_camera_xyzrpy;
    const double xyz[3] = {x[0], x[1], x[2]}, rpy[3] = {x[3], x[4], x[5]};
    bimproj_transform_from_xyz_rpy(xyz, rpy, latest_.T_projector_camera);
  }

  void take(const uint8_t* src, const v4l2_buffer& b) {
    latest_.gray.resize(size_t(w_) * h_);
    uint8_t* dst = latest_.gray.data();
    for (int y = 0; y < h_; ++y) {
      const uint8_t* row = src + size_t(y) * stride_;
      uint8_t* out = dst + size_t(y) * w_;
      switch (fmt_) {
        case V4L2_PIX_FMT_YUYV:
          for (int x = 0; x < w_; ++x) out[x] = row[2 * x];
          break;
        case V4L2_PIX_FMT_UYVY:
          for (int x = 0; x < w_; ++x) out[x] = row[2 * x + 1];
          break;
        default: std::memcpy(out, row, size_t(w_)); break;  // GREY, and NV12's Y plane
      }
    }
    latest_.seq = b.sequence;
    latest_.utime = realtime_us(b);
    ++frames_;
  }

  // Drivers stamp buffers on CLOCK_MONOTONIC; the daemon's utimes are CLOCK_REALTIME.
  static int64_t realtime_us(const v4l2_buffer& b) {
    timespec m, r;
    clock_gettime(CLOCK_MONOTONIC, &m);
    clock_gettime(CLOCK_REALTIME, &r);
    const int64_t now_rt = int64_t(r.tv_sec) * 1000000 + r.tv_nsec / 1000;
    if ((b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) != V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) return now_rt;
    const int64_t now_mono = int64_t(m.tv_sec) * 1000000 + m.tv_nsec / 1000;
    const int64_t stamp = int64_t(b.timestamp.tv_sec) * 1000000 + b.timestamp.tv_usec;
    return now_rt - (now_mono - stamp);
  }

  struct Buf {
    void* p = MAP_FAILED;
    size_t len = 0;
  };
  int fd_ = -1;
  bool streaming_ = false;
  std::string card_;
  uint32_t fmt_ = 0;
  int w_ = 0, h_ = 0;
  size_t stride_ = 0, min_bytes_ = 0;
  std::vector<Buf> bufs_;
};

}  // namespace

std::unique_ptr<Camera> make_v4l2_camera(const Config& c, std::string* error) {
  auto cam = std::make_unique<V4l2Camera>();
  if (!cam->open(c, error)) return nullptr;
  return cam;
}

}  // namespace bimprojd

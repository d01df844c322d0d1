// SPDX-License-Identifier: Apache-2.0
#include "backends.hpp"

#include <gpiod.h>

#include <bimproj/channels.hpp>
#include <bimproj/projector_frame_t.hpp>
#include <cerrno>
#include <cstring>
#include <lcm/lcm-cpp.hpp>

#include "bimproj/bimproj.h"
#include "config.hpp"
#include "png.hpp"

namespace bimprojd {
namespace {

class OffscreenDisplay final : public Display {
 public:
  OffscreenDisplay(const Config& c, lcm::LCM* lcm)
      : lcm_(lcm),
        channel_(bimproj::channels::for_robot(c.lcm_robot_id).PROJECTOR_FRAME),
        w_(int(c.display_width)),
        h_(int(c.display_height)) {
    const auto& k = c.projector_fx_fy_cx_cy;
    const double K[9] = {k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1};
    std::memcpy(K_, K, sizeof K_);
    std::memcpy(dist_, c.projector_distortion.data(), sizeof dist_);
    const std::vector<uint8_t> black(static_cast<size_t>(w_) * h_, 0);
    black_png_ = encode_png_gray8(black.data(), w_, h_, 9);
  }
  const char* name() const override { return "offscreen"; }

  bool show(const Frame& f, std::string* error) override {
    bimproj::projector_frame_t m{};
    m.utime = f.utime;
    m.seq = seq_++;
    m.goal_id = f.goal_id;
    const bool lit = f.lit && f.gray.size() == static_cast<size_t>(w_) * h_;
    m.lit = lit ? 1 : 0;
    m.width = w_;
    m.height = h_;
    double t[3], q[4];
    if (bimproj_transform_to_quaternion(f.T_bim_projector, t, q) != BIMPROJ_OK) {
      t[0] = t[1] = t[2] = 0;
      q[0] = 1, q[1] = q[2] = q[3] = 0;
    }
    std::memcpy(m.T_bim_projector.position, t, sizeof t);
    std::memcpy(m.T_bim_projector.orientation, q, sizeof q);
    std::memcpy(m.K, K_, sizeof K_);
    std::memcpy(m.distortion, dist_, sizeof dist_);  // the lens the frame was pre-distorted for
    m.encoding = bimproj::projector_frame_t::ENCODING_PNG;
    m.data = lit ? encode_png_gray8(f.gray.data(), w_, h_) : black_png_;
    if (m.data.empty()) {
      *error = "PNG encoding failed";
      return false;
    }
    m.num_bytes = static_cast<int32_t>(m.data.size());
    if (lcm_->publish(channel_, &m) != 0) {
      *error = "LCM publish of the frame failed";
      return false;
    }
    return true;
  }

 private:
  lcm::LCM* lcm_;
  std::string channel_;  // this robot's PROJECTOR_FRAME
  int w_, h_;
  double K_[9];
  double dist_[5];
  int64_t seq_ = 0;
  std::vector<uint8_t> black_png_;
};

class NoneGpio final : public Gpio {
 public:
  const char* name() const override { return "none"; }
  bool interlock_clear() const override { return true; }
  bool set_outputs(bool, bool, std::string*) override { return true; }
};

class GpiodGpio final : public Gpio {
 public:
  ~GpiodGpio() override {
    if (chip_) {
      // Leave dark before letting go; the hardware pulls keep it dark afterwards.
      if (power_) gpiod_line_set_value(power_, 0);
      if (blank_) gpiod_line_set_value(blank_, 1);
      gpiod_chip_close(chip_);  // releases every requested line
    }
  }
  const char* name() const override { return "gpiod"; }
  int fd() const override { return interlock_ ? gpiod_line_event_get_fd(interlock_) : -1; }

  bool open(const Config& c, std::string* error) {
    chip_ = gpiod_chip_open_lookup(c.gpio_chip.c_str());
    if (!chip_) {
      *error = "gpio: cannot open chip '" + c.gpio_chip + "': " + std::strerror(errno);
      return false;
    }
    auto line = [&](int64_t off, const char* what) -> gpiod_line* {
      gpiod_line* l = gpiod_chip_get_line(chip_, static_cast<unsigned>(off));
      if (!l)
        *error = std::string("gpio: chip '") + c.gpio_chip + "' has no line " + std::to_string(off) + " (" + what +
                 "): " + std::strerror(errno);
      return l;
    };
    const char* consumer = "bimprojd";
    if (c.gpio_power_line >= 0) {
      if (!(power_ = line(c.gpio_power_line, "power"))) return false;
      if (gpiod_line_request_output_flags(power_, consumer,
                                          c.gpio_power_active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0, 0) != 0) {
        *error = "gpio: cannot request power line " + std::to_string(c.gpio_power_line) + ": " + std::strerror(errno);
        return false;
      }
    }
    if (c.gpio_blank_line >= 0) {
      if (!(blank_ = line(c.gpio_blank_line, "blank"))) return false;
      if (gpiod_line_request_output_flags(blank_, consumer,
                                          c.gpio_blank_active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0, 1) != 0) {
        *error = "gpio: cannot request blank line " + std::to_string(c.gpio_blank_line) + ": " + std::strerror(errno);
        return false;
      }
    }
    if (!(interlock_ = line(c.gpio_interlock_line, "interlock"))) return false;
    if (gpiod_line_request_both_edges_events_flags(
            interlock_, consumer, c.gpio_interlock_active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0) != 0) {
      *error =
          "gpio: cannot request interlock line " + std::to_string(c.gpio_interlock_line) + ": " + std::strerror(errno);
      return false;
    }
    return read_interlock(error);
  }

  bool on_readable(std::string* error) override {
    gpiod_line_event ev;
    if (gpiod_line_event_read(interlock_, &ev) != 0) {
      clear_ = false;
      *error = std::string("gpio: interlock event read failed: ") + std::strerror(errno);
      return false;
    }
    // Re-read the level rather than trusting the edge: bounces can leave edges unpaired.
    return read_interlock(error);
  }
  bool interlock_clear() const override { return clear_; }

  bool set_outputs(bool power_on, bool lit, std::string* error) override {
    if (power_ && gpiod_line_set_value(power_, power_on ? 1 : 0) != 0) {
      *error = std::string("gpio: setting power failed: ") + std::strerror(errno);
      return false;
    }
    if (blank_ && gpiod_line_set_value(blank_, lit ? 0 : 1) != 0) {
      *error = std::string("gpio: setting blank failed: ") + std::strerror(errno);
      return false;
    }
    return true;
  }

 private:
  bool read_interlock(std::string* error) {
    const int v = gpiod_line_get_value(interlock_);
    if (v < 0) {
      clear_ = false;
      *error = std::string("gpio: reading the interlock failed: ") + std::strerror(errno);
      return false;
    }
    clear_ = v == 1;
    return true;
  }

  gpiod_chip* chip_ = nullptr;
  gpiod_line* power_ = nullptr;
  gpiod_line* blank_ = nullptr;
  gpiod_line* interlock_ = nullptr;
  bool clear_ = false;
};

class NoneCamera final : public Camera {
 public:
  const char* name() const override { return "none"; }
};

}  // namespace

std::unique_ptr<Display> make_offscreen_display(const Config& c, lcm::LCM* lcm) {
  return std::make_unique<OffscreenDisplay>(c, lcm);
}
std::unique_ptr<Gpio> make_none_gpio() { return std::make_unique<NoneGpio>(); }
std::unique_ptr<Gpio> make_gpiod_gpio(const Config& c, std::string* error) {
  auto g = std::make_unique<GpiodGpio>();
  if (!g->open(c, error)) return nullptr;
  return g;
}
std::unique_ptr<Camera> make_none_camera() { return std::make_unique<NoneCamera>(); }

std::unique_ptr<Display> make_display(const Config& c, lcm::LCM* lcm, std::string* error) {
  if (c.display == "offscreen") return make_offscreen_display(c, lcm);
#ifdef BIMPROJD_HAVE_KMS
  if (c.display == "kms") return make_kms_display(c, error);
#endif
  *error = "display.backend = " + c.display + " is not built into this bimprojd";
  return nullptr;
}
std::unique_ptr<Gpio> make_gpio(const Config& c, std::string* error) {
  if (c.gpio == "none") return make_none_gpio();
  if (c.gpio == "gpiod") return make_gpiod_gpio(c, error);
  *error = "gpio.backend = " + c.gpio + " is unknown";
  return nullptr;
}
std::unique_ptr<Camera> make_camera(const Config& c, lcm::LCM* lcm, RejectFn reject, std::string* error) {
  if (c.camera == "none") return make_none_camera();
  if (c.camera == "lcm") {
    if (!lcm) {
      *error = "camera.backend = lcm needs the daemon's LCM";
      return nullptr;
    }
    return make_lcm_camera(c, lcm, std::move(reject));
  }
#ifdef BIMPROJD_HAVE_V4L2
  if (c.camera == "v4l2") return make_v4l2_camera(c, error);
#endif
  *error = "camera.backend = " + c.camera + " is not built into this bimprojd";
  return nullptr;
}

}  // namespace bimprojd

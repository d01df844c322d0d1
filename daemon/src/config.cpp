// SPDX-License-Identifier: Apache-2.0
#include "config.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <array>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <sys/stat.h>

#include <bimproj/bimproj.h>
#include <bimproj/channels.hpp>

namespace bimprojd {

bool backend_built(const std::string& kind, const std::string& name) {
  if (kind == "display") {
    if (name == "offscreen") return true;
#ifdef BIMPROJD_HAVE_KMS
    if (name == "kms") return true;
#endif
    return false;
  }
  if (kind == "gpio") return name == "none" || name == "gpiod";  // libgpiod is a hard dependency
  if (kind == "camera") {
    if (name == "none" || name == "lcm") return true;
#ifdef BIMPROJD_HAVE_V4L2
    if (name == "v4l2") return true;
#endif
    return false;
  }
  return false;
}

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

bool parse_double(const std::string& v, double lo, double hi, double* out, std::string* err) {
  char* end = nullptr;
  errno = 0;
  const double d = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || errno != 0 || !std::isfinite(d)) {
    *err = "'" + v + "' is not a number";
    return false;
  }
  if (d < lo || d > hi) {
    *err = v + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    return false;
  }
  *out = d;
  return true;
}

bool parse_int(const std::string& v, int64_t lo, int64_t hi, int64_t* out, std::string* err) {
  char* end = nullptr;
  errno = 0;
  const long long d = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno != 0) {
    *err = "'" + v + "' is not an integer";
    return false;
  }
  if (d < lo || d > hi) {
    *err = v + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    return false;
  }
  *out = d;
  return true;
}

bool parse_choice(const std::string& v, std::initializer_list<const char*> choices, std::string* out,
                  std::string* err) {
  std::string all;
  for (const char* c : choices) {
    if (v == c) {
      *out = v;
      return true;
    }
    all += all.empty() ? c : std::string(" | ") + c;
  }
  *err = "'" + v + "' is not one of " + all;
  return false;
}

template <size_t N>
bool parse_doubles(const std::string& v, std::array<double, N>* out, std::string* err) {
  std::istringstream in(v);
  std::array<double, N> r{};
  for (size_t i = 0; i < N; ++i) {
    std::string tok;
    if (!(in >> tok)) {
      *err = "expected " + std::to_string(N) + " numbers";
      return false;
    }
    if (!parse_double(tok, -1e6, 1e6, &r[i], err)) return false;
  }
  std::string extra;
  if (in >> extra) {
    *err = "expected " + std::to_string(N) + " numbers, got more";
    return false;
  }
  *out = r;
  return true;
}

bool parse_bool(const std::string& v, bool* out, std::string* err) {
  if (v == "0" || v == "false") {
    *out = false;
    return true;
  }
  if (v == "1" || v == "true") {
    *out = true;
    return true;
  }
  *err = "'" + v + "' is not one of 0 | 1 | false | true";
  return false;
}

// A backend key: one of the known names, and compiled in, so that --check-config refuses
// what start-up could only fail at.
bool parse_backend(const std::string& kind, const std::string& v, std::initializer_list<const char*> choices,
                   std::string* out, std::string* err) {
  std::string chosen;
  if (!parse_choice(v, choices, &chosen, err)) return false;
  if (!backend_built(kind, chosen)) {
    *err = "'" + chosen + "' is not built into this bimprojd (CMake BIMPROJ_WITH_" +
           (kind == "display" ? std::string("KMS") : std::string("V4L2")) +
           ": its headers were not found, or it was turned off)";
    return false;
  }
  *out = chosen;
  return true;
}

bool parse_path(const std::string& v, std::string* out, std::string* err) {
  if (v.empty() || v[0] != '/') {
    *err = "must be an absolute path";
    return false;
  }
  *out = v;
  return true;
}

// "WIDTHxHEIGHT" or "WIDTHxHEIGHT@HZ" (or "auto").
bool parse_mode(const std::string& v, std::string* out, std::string* err) {
  if (v == "auto") {
    *out = v;
    return true;
  }
  unsigned w = 0, h = 0, hz = 0;
  char tail = 0;
  const int n = std::sscanf(v.c_str(), "%ux%u@%u%c", &w, &h, &hz, &tail);
  const bool ok = (n == 2 && v.find('@') == std::string::npos) || n == 3;
  if (!ok || w < 1 || h < 1 || w > 8192 || h > 8192 || (n == 3 && (hz < 1 || hz > 1000))) {
    *err = "'" + v + "' is not auto, WIDTHxHEIGHT or WIDTHxHEIGHT@HZ";
    return false;
  }
  *out = v;
  return true;
}

// Checks that need more than one key; reported without a line number. The GPIO ones are all
// --safe-state needs (it drives those lines), so they are their own function.
bool gpio_check(const Config& c, std::string* err) {
  if (c.gpio == "gpiod") {
    if (c.gpio_blank_line < 0 && c.gpio_power_line < 0) {
      *err = "gpio.backend = gpiod needs gpio.blank_line or gpio.power_line";
      return false;
    }
    if (c.gpio_interlock_line < 0) {
      *err = "gpio.backend = gpiod needs gpio.interlock_line (the interlock is not optional)";
      return false;
    }
    const int64_t l[3] = {c.gpio_power_line, c.gpio_blank_line, c.gpio_interlock_line};
    for (int i = 0; i < 3; ++i)
      for (int j = i + 1; j < 3; ++j)
        if (l[i] >= 0 && l[i] == l[j]) {
          *err = "gpio: line " + std::to_string(l[i]) + " is used twice";
          return false;
        }
  }
  return true;
}

// The multicast TTL of a udpm:// URL (LCM's default when absent is 0: host only); -1 if garbled.
int64_t lcm_ttl(const std::string& url) {
  const auto q = url.find('?');
  if (q == std::string::npos) return 0;
  std::istringstream in(url.substr(q + 1));
  std::string kv;
  while (std::getline(in, kv, '&')) {
    if (kv.rfind("ttl=", 0) != 0) continue;
    int64_t ttl = -1;
    std::string e;
    return parse_int(kv.substr(4), 0, 255, &ttl, &e) ? ttl : -1;
  }
  return 0;
}

// Commands are signed, but scans, odometry and plans are not: letting them reach other hosts
// is a deployment decision (a planning host on the site network), never a default.
bool lcm_check(const Config& c, std::string* err) {
  if (c.lcm_url.rfind("udpm://", 0) != 0) return true;
  const int64_t ttl = lcm_ttl(c.lcm_url);
  if (ttl < 0) {
    *err = "lcm.url: ttl must be an integer in [0, 255]";
    return false;
  }
  if (ttl > 0 && !c.lcm_allow_network) {
    *err = "lcm.url: ttl=" + std::to_string(ttl) + " sends off this host; set lcm.allow_network = 1 to mean it";
    return false;
  }
  return true;
}

bool cross_check(const Config& c, std::string* err) {
  if (!gpio_check(c, err) || !lcm_check(c, err)) return false;
  if (c.display_mode != "auto") {
    unsigned w = 0, h = 0;
    std::sscanf(c.display_mode.c_str(), "%ux%u", &w, &h);
    // The layout is rendered at the projector's resolution; a scaled mode would move every mark.
    if (int64_t(w) != c.display_width || int64_t(h) != c.display_height) {
      *err = "display.mode " + c.display_mode + " is not display.width x display.height (" +
             std::to_string(c.display_width) + "x" + std::to_string(c.display_height) + ")";
      return false;
    }
  }
  if (c.map_min_range_m >= c.map_max_range_m) {
    *err = "map.min_range_m must be below map.max_range_m";
    return false;
  }
  // The lidar mounting is a rigid transform: angles beyond a full turn are a typo (degrees?).
  for (int i = 3; i < 6; ++i)
    if (std::fabs(c.T_base_lidar_xyzrpy[i]) > 6.2832) {
      *err = "robot.T_base_lidar: roll, pitch, yaw are radians in [-2 pi, 2 pi]";
      return false;
    }
  for (int i = 0; i < 3; ++i)
    if (std::fabs(c.T_base_lidar_xyzrpy[i]) > 10) {
      *err = "robot.T_base_lidar: x, y, z must be within 10 m of the base";
      return false;
    }
  const auto& k = c.projector_fx_fy_cx_cy;
  if (k[0] <= 0 || k[1] <= 0) {
    *err = "projector.intrinsics: fx and fy must be > 0";
    return false;
  }
  const auto& kc = c.camera_fx_fy_cx_cy;
  const bool cam_uncalibrated = kc[0] == 0 && kc[1] == 0 && kc[2] == 0 && kc[3] == 0;
  if (!cam_uncalibrated && (kc[0] <= 0 || kc[1] <= 0)) {
    *err = "camera.intrinsics: fx and fy must be > 0 (or all 0: not calibrated)";
    return false;
  }
  for (double d : c.camera_distortion)
    if (std::fabs(d) > 10) {
      *err = "camera.distortion: |k1 k2 p1 p2 k3| must be <= 10";
      return false;
    }
  for (int i = 3; i < 6; ++i)
    if (std::fabs(c.camera_T_projector_camera_xyzrpy[i]) > 6.2832) {
      *err = "camera.T_projector_camera: roll, pitch, yaw are radians in [-2 pi, 2 pi]";
      return false;
    }
  for (int i = 0; i < 3; ++i)
    if (std::fabs(c.camera_T_projector_camera_xyzrpy[i]) > 2) {
      *err = "camera.T_projector_camera: the camera is on the projector head, within 2 m";
      return false;
    }
  if (c.camera_format == "NV12" && (c.camera_width % 2 || c.camera_height % 2)) {
    *err = "camera.format NV12 needs an even camera.width and camera.height";
    return false;
  }
  // OpenCV coefficients of a real projector lens are well below 1; larger is a units mistake.
  for (double d : c.projector_distortion)
    if (std::fabs(d) > 10) {
      *err = "projector.distortion: |k1 k2 p1 p2 k3| must be <= 10";
      return false;
    }
  return true;
}

// What --safe-state reads: the outputs it drives dark (GPIO, display) and the bus for the black
// frame. Everything else in the file may be wrong without stopping it (main.cpp).
bool safe_state_key(const std::string& key) {
  return key.rfind("lcm.", 0) == 0 || key.rfind("gpio.", 0) == 0 || key.rfind("display.", 0) == 0;
}

// The key table. Every key is one row: its name, how its value is read (type, range, unit) and
// where it goes in a Config. The parser checks a value against its row, `bimprojd
// --describe-config` prints the rows, and tests/python/test_settings_tables.py checks the shipped
// bimprojd.conf and daemon/README.md against that print-out, so the numbers live here only.
// A key the daemon hands to libcore (align.*, reloc.*, map.*, planes.*, check.*) names its
// libcore setting instead of a range: the range, the type and the unit come from the table
// libcore's setter checks (bimproj_settings_describe), so the two cannot disagree.
using Setter = bool (*)(Config& c, const std::string& v, std::string* e);
using RealRef = double& (*)(Config&);
using IntRef = int64_t& (*)(Config&);
using FlagRef = bool& (*)(Config&);
using Show = std::string (*)(const Config&);

// A Config member as a reference getter: one row reaches top-level and nested members alike.
#define BIMPROJD_FIELD(member) \
  [](Config & c) -> auto& { return c.member; }

struct Key {
  ConfigKey info;
  RealRef real = nullptr;
  IntRef integer = nullptr;
  FlagRef flag = nullptr;
  Setter text = nullptr;
  Show show = nullptr;
  double scale = 1;  ///< stored = value * scale (degree keys are kept in radians)
};

std::string format_number(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.12g", v);
  return b;
}

Key row(const char* name, ConfigKeyType type, double lo, double hi, const char* unit) {
  Key k;
  k.info.name = name;
  k.info.type = type;
  k.info.min = lo;
  k.info.max = hi;
  k.info.unit = unit;
  return k;
}

Key real(const char* name, double lo, double hi, const char* unit, RealRef f) {
  Key k = row(name, ConfigKeyType::kReal, lo, hi, unit);
  k.real = f;
  return k;
}

// A key in degrees for a member in radians.
Key degrees(const char* name, double lo, double hi, RealRef f) {
  Key k = real(name, lo, hi, "deg", f);
  k.scale = 3.14159265358979323846 / 180.0;
  return k;
}

Key integer(const char* name, int64_t lo, int64_t hi, const char* unit, IntRef f) {
  Key k = row(name, ConfigKeyType::kInteger, double(lo), double(hi), unit);
  k.integer = f;
  return k;
}

Key flag(const char* name, FlagRef f) {
  Key k = row(name, ConfigKeyType::kFlag, 0, 1, "");
  k.flag = f;
  return k;
}

Key text(const char* name, Setter set, Show show) {
  Key k = row(name, ConfigKeyType::kText, 0, 0, "");
  k.text = set;
  k.show = show;
  return k;
}

// The range, type and unit of libcore setting `setting` of `component`; a missing one is a
// build mistake (a renamed setting), reported when the table is first built.
void from_libcore(Key* k, int component, const char* setting) {
  const char* unit = "";
  double lo = 0, hi = 0;
  if (!libcore_setting(component, setting, nullptr, &lo, &hi, &unit))
    throw std::logic_error(std::string("config key ") + k->info.name + ": libcore has no setting " + setting);
  k->info.min = lo;
  k->info.max = hi;
  k->info.unit = unit;
  k->info.libcore_component = component;
  k->info.libcore_name = setting;
}

Key forward(const char* name, int component, const char* setting, RealRef f) {
  Key k = real(name, 0, 0, "", f);
  from_libcore(&k, component, setting);
  return k;
}

Key forward(const char* name, int component, const char* setting, IntRef f) {
  Key k = integer(name, 0, 0, "", f);
  from_libcore(&k, component, setting);
  return k;
}

Key forward(const char* name, int component, const char* setting, FlagRef f) {
  Key k = flag(name, f);
  from_libcore(&k, component, setting);
  return k;
}

// The daemon's own default for a forwarded key, and why it is not the library's.
Key own_default(Key k, const char* why) {
  k.info.own_default = why;
  return k;
}

template <size_t N>
std::string show_numbers(const std::array<double, N>& a) {
  std::string out;
  for (double d : a) out += (out.empty() ? "" : " ") + format_number(d);
  return out;
}

bool set_key(const Key& k, Config& c, const std::string& v, std::string* e) {
  switch (k.info.type) {
    case ConfigKeyType::kReal: {
      double d = 0;
      if (!parse_double(v, k.info.min, k.info.max, &d, e)) return false;
      k.real(c) = d * k.scale;
      return true;
    }
    case ConfigKeyType::kInteger: return parse_int(v, int64_t(k.info.min), int64_t(k.info.max), &k.integer(c), e);
    case ConfigKeyType::kFlag: return parse_bool(v, &k.flag(c), e);
    case ConfigKeyType::kText: return k.text(c, v, e);
  }
  return false;
}

std::string show_default(const Key& k) {
  Config c;
  switch (k.info.type) {
    case ConfigKeyType::kReal: return format_number(k.real(c) / k.scale);
    case ConfigKeyType::kInteger: return std::to_string(k.integer(c));
    case ConfigKeyType::kFlag: return k.flag(c) ? "1" : "0";
    case ConfigKeyType::kText: return k.show(c);
  }
  return "";
}

using Keys = std::vector<Key>;

// The bus, the outputs the daemon drives (display, GPIO, projector) and its own files.
void add_output_keys(Keys* keys) {
  keys->insert(
      keys->end(),
      {
          text(
              "lcm.url",
              [](Config& c, const std::string& v, std::string* e) {
                if (v.rfind("udpm://", 0) != 0 && v.rfind("memq://", 0) != 0) {
                  *e = "only udpm:// and memq:// LCM URLs are allowed";
                  return false;
                }
                c.lcm_url = v;
                return true;
              },
              [](const Config& c) { return c.lcm_url; }),
          text(
              "lcm.robot_id",
              [](Config& c, const std::string& v, std::string* e) {
                if (!bimproj::channels::valid_robot_id(v, e)) return false;
                c.lcm_robot_id = v;
                return true;
              },
              [](const Config& c) { return c.lcm_robot_id; }),
          flag("lcm.allow_network", BIMPROJD_FIELD(lcm_allow_network)),
          real("status.period_s", 0.01, 60, "s", BIMPROJD_FIELD(status_period_s)),
          text(
              "display.backend",
              [](Config& c, const std::string& v, std::string* e) {
                return parse_backend("display", v, {"offscreen", "kms"}, &c.display, e);
              },
              [](const Config& c) { return c.display; }),
          text(
              "display.device",
              [](Config& c, const std::string& v, std::string* e) { return parse_path(v, &c.display_device, e); },
              [](const Config& c) { return c.display_device; }),
          text(
              "display.connector",
              [](Config& c, const std::string& v, std::string* e) {
                if (v.empty() || v.size() > 32) {
                  *e = "must be auto or a connector name such as HDMI-A-1";
                  return false;
                }
                c.display_connector = v;
                return true;
              },
              [](const Config& c) { return c.display_connector; }),
          text(
              "display.mode",
              [](Config& c, const std::string& v, std::string* e) { return parse_mode(v, &c.display_mode, e); },
              [](const Config& c) { return c.display_mode; }),
          text(
              "gpio.backend",
              [](Config& c, const std::string& v, std::string* e) {
                return parse_backend("gpio", v, {"none", "gpiod"}, &c.gpio, e);
              },
              [](const Config& c) { return c.gpio; }),
          text(
              "auth.key_file",
              [](Config& c, const std::string& v, std::string* e) { return parse_path(v, &c.key_file, e); },
              [](const Config& c) { return c.key_file; }),
          real("auth.replay_window_s", 0.1, 300, "s", BIMPROJD_FIELD(replay_window_s)),
          text(
              "state.dir",
              [](Config& c, const std::string& v, std::string* e) { return parse_path(v, &c.state_dir, e); },
              [](const Config& c) { return c.state_dir; }),
          integer("display.width", 1, 8192, "px", BIMPROJD_FIELD(display_width)),
          integer("display.height", 1, 8192, "px", BIMPROJD_FIELD(display_height)),
          real("display.frame_rate_hz", 0.1, 240, "Hz", BIMPROJD_FIELD(display_frame_rate_hz)),
          text(
              "projector.intrinsics",
              [](Config& c, const std::string& v, std::string* e) {
                return parse_doubles(v, &c.projector_fx_fy_cx_cy, e);
              },
              [](const Config& c) { return show_numbers(c.projector_fx_fy_cx_cy); }),
          text(
              "projector.distortion",
              [](Config& c, const std::string& v, std::string* e) {
                return parse_doubles(v, &c.projector_distortion, e);
              },
              [](const Config& c) { return show_numbers(c.projector_distortion); }),
          real("projector.line_width_mm", 0.1, 100, "mm", BIMPROJD_FIELD(projector_line_width_mm)),
          text(
              "gpio.chip",
              [](Config& c, const std::string& v, std::string* e) {
                if (v.empty()) {
                  *e = "must not be empty";
                  return false;
                }
                c.gpio_chip = v;
                return true;
              },
              [](const Config& c) { return c.gpio_chip; }),
          integer("gpio.power_line", -1, 4095, "", BIMPROJD_FIELD(gpio_power_line)),
          integer("gpio.blank_line", -1, 4095, "", BIMPROJD_FIELD(gpio_blank_line)),
          integer("gpio.interlock_line", -1, 4095, "", BIMPROJD_FIELD(gpio_interlock_line)),
          flag("gpio.power_active_low", BIMPROJD_FIELD(gpio_power_active_low)),
          flag("gpio.blank_active_low", BIMPROJD_FIELD(gpio_blank_active_low)),
          flag("gpio.interlock_active_low", BIMPROJD_FIELD(gpio_interlock_active_low)),
      });
}

// The camera and its closed-loop check of lit frames (docs/camera-check.md).
void add_camera_keys(Keys* keys) {
  keys->insert(
      keys->end(),
      {
          text(
              "camera.backend",
              [](Config& c, const std::string& v, std::string* e) {
                return parse_backend("camera", v, {"none", "v4l2", "lcm"}, &c.camera, e);
              },
              [](const Config& c) { return c.camera; }),
          text(
              "camera.device",
              [](Config& c, const std::string& v, std::string* e) { return parse_path(v, &c.camera_device, e); },
              [](const Config& c) { return c.camera_device; }),
          text(
              "camera.format",
              [](Config& c, const std::string& v, std::string* e) {
                return parse_choice(v, {"GREY", "YUYV", "UYVY", "NV12"}, &c.camera_format, e);
              },
              [](const Config& c) { return c.camera_format; }),
          integer("camera.width", 16, 16384, "px", BIMPROJD_FIELD(camera_width)),
          integer("camera.height", 16, 16384, "px", BIMPROJD_FIELD(camera_height)),
          real("camera.frame_rate_hz", 0.1, 1000, "Hz", BIMPROJD_FIELD(camera_frame_rate_hz)),
          integer("camera.buffers", 2, 32, "", BIMPROJD_FIELD(camera_buffers)),
          text(
              "camera.intrinsics",
              [](Config& c, const std::string& v, std::string* e) {
                return parse_doubles(v, &c.camera_fx_fy_cx_cy, e);
              },
              [](const Config& c) { return show_numbers(c.camera_fx_fy_cx_cy); }),
          text(
              "camera.distortion",
              [](Config& c, const std::string& v, std::string* e) { return parse_doubles(v, &c.camera_distortion, e); },
              [](const Config& c) { return show_numbers(c.camera_distortion); }),
          // Unset by default (""): the mount is unknown until given.
          text(
              "camera.T_projector_camera",
              [](Config& c, const std::string& v, std::string* e) {
                if (!parse_doubles(v, &c.camera_T_projector_camera_xyzrpy, e)) return false;
                c.camera_T_projector_camera_known = true;
                return true;
              },
              [](const Config& c) {
                return c.camera_T_projector_camera_known ? show_numbers(c.camera_T_projector_camera_xyzrpy)
                                                         : std::string();
              }),
          forward("check.max_error_mm", BIMPROJ_SETTINGS_CAMERA_CHECK, "max_error_mm",
                  BIMPROJD_FIELD(check_max_error_mm)),
          forward("check.search_px", BIMPROJ_SETTINGS_CAMERA_CHECK, "search_px", BIMPROJD_FIELD(check_search_px)),
          real("check.min_interval_s", 0, 3600, "s", BIMPROJD_FIELD(check_min_interval_s)),
          flag("check.blank_failed", BIMPROJD_FIELD(check_blank_failed)),
          flag("check.refine_apply", BIMPROJD_FIELD(check_refine_apply)),
          real("check.refine_max_mm", 0.1, 100, "mm", BIMPROJD_FIELD(check_refine_max_mm)),
          real("check.refine_max_deg", 0.01, 3, "deg", BIMPROJD_FIELD(check_refine_max_deg)),
      });
}

// Input limits, the safety gate, navigation, runs and the robot's mounts.
void add_motion_keys(Keys* keys) {
  keys->insert(keys->end(),
               {
                   real("safety.pose_max_age_s", 0.001, 10, "s", BIMPROJD_FIELD(pose_max_age_s)),
                   integer("input.max_scan_points", 1, 4 << 20, "", BIMPROJD_FIELD(max_scan_points)),
                   integer("input.max_site_map_bytes", 1024, 1 << 30, "bytes", BIMPROJD_FIELD(max_site_map_bytes)),
                   integer("input.max_site_surfaces", 1, 1 << 22, "", BIMPROJD_FIELD(max_site_surfaces)),
                   integer("input.max_mesh_triangles", 1, 1 << 26, "", BIMPROJD_FIELD(max_mesh_triangles)),
                   integer("input.max_plan_bytes", 1024, 1 << 30, "bytes", BIMPROJD_FIELD(max_plan_bytes)),
                   integer("input.max_plan_goals", 1, 1 << 20, "", BIMPROJD_FIELD(max_plan_goals)),
                   integer("input.max_camera_bytes", 1024, 1 << 30, "bytes", BIMPROJD_FIELD(max_camera_bytes)),
                   integer("input.max_queued_scans", 1, 1000, "", BIMPROJD_FIELD(max_queued_scans)),
                   integer("input.max_plan_items", 1, 1 << 20, "", BIMPROJD_FIELD(max_plan_items)),
                   real("safety.odometry_timeout_s", 0.01, 10, "s", BIMPROJD_FIELD(odometry_timeout_s)),
                   real("safety.stationary_linear_mps", 0, 1, "m/s", BIMPROJD_FIELD(stationary_linear_mps)),
                   real("safety.stationary_angular_rps", 0, 1, "rad/s", BIMPROJD_FIELD(stationary_angular_rps)),
                   real("nav.position_tolerance_m", 0.001, 5, "m", BIMPROJD_FIELD(nav_position_tolerance_m)),
                   real("nav.yaw_tolerance_rad", 0.001, 3.2, "rad", BIMPROJD_FIELD(nav_yaw_tolerance_rad)),
                   real("nav.arrival_hold_s", 0, 60, "s", BIMPROJD_FIELD(nav_arrival_hold_s)),
                   real("run.hold_s", 0, 86400, "s", BIMPROJD_FIELD(run_hold_s)),
                   real("run.goal_timeout_s", 1, 86400, "s", BIMPROJD_FIELD(run_goal_timeout_s)),
                   real("run.align_timeout_s", 1, 86400, "s", BIMPROJD_FIELD(run_align_timeout_s)),
                   text(
                       "robot.T_base_lidar",
                       [](Config& c, const std::string& v, std::string* e) {
                         return parse_doubles(v, &c.T_base_lidar_xyzrpy, e);
                       },
                       [](const Config& c) { return show_numbers(c.T_base_lidar_xyzrpy); }),
                   text(
                       "robot.T_base_projector",
                       [](Config& c, const std::string& v, std::string* e) {
                         return parse_doubles(v, &c.T_base_projector_xyzrpy, e);
                       },
                       [](const Config& c) { return show_numbers(c.T_base_projector_xyzrpy); }),
               });
}

// Re-localisation, the local map and the planes.
void add_mapping_keys(Keys* keys) {
  constexpr int kReloc = BIMPROJ_SETTINGS_RELOCALIZATION, kMap = BIMPROJ_SETTINGS_LOCAL_MAP,
                kPlanes = BIMPROJ_SETTINGS_SEGMENTATION;
  keys->insert(
      keys->end(),
      {
          integer("reloc.sweeps", 1, 100, "", BIMPROJD_FIELD(reloc_sweeps)),
          integer("reloc.max_attempts", 1, 100, "", BIMPROJD_FIELD(reloc_max_attempts)),
          real("reloc.max_motion_m", 0.001, 1, "m", BIMPROJD_FIELD(reloc_max_motion_m)),
          real("reloc.max_creep_m", 0.002, 1, "m", BIMPROJD_FIELD(reloc_max_creep_m)),
          forward("reloc.voxel_m", kReloc, "voxel_fine", BIMPROJD_FIELD(reloc_voxel_m)),
          forward("reloc.inlier_distance_m", kReloc, "inlier_distance", BIMPROJD_FIELD(reloc_inlier_distance_m)),
          forward("reloc.min_inlier_ratio", kReloc, "min_inlier_ratio", BIMPROJD_FIELD(reloc_min_inlier_ratio)),
          forward("reloc.max_rms_m", kReloc, "max_rms", BIMPROJD_FIELD(reloc_max_rms_m)),
          forward("reloc.min_constraint", kReloc, "min_constraint", BIMPROJD_FIELD(reloc_min_constraint)),
          own_default(forward("reloc.max_prior_translation_m", kReloc, "max_prior_translation",
                              BIMPROJD_FIELD(reloc_max_prior_translation_m)),
                      "the daemon's prior is the alignment it verified moments before, not a rough guess"),
          own_default(forward("reloc.max_prior_rotation_rad", kReloc, "max_prior_rotation",
                              BIMPROJD_FIELD(reloc_max_prior_rotation_rad)),
                      "the daemon's prior is the alignment it verified moments before, not a rough guess"),
          forward("reloc.deviation_m", kReloc, "deviation", BIMPROJD_FIELD(reloc_deviation_m)),
          forward("map.voxel_size_m", kMap, "voxel_size", BIMPROJD_FIELD(map_voxel_size_m)),
          own_default(forward("map.max_points", kMap, "max_points", BIMPROJD_FIELD(map_max_points)),
                      "alignment time grows with the map: half the library's cap keeps an attempt short"),
          forward("map.keep_radius_m", kMap, "keep_radius", BIMPROJD_FIELD(map_keep_radius_m)),
          forward("map.min_range_m", kMap, "min_range", BIMPROJD_FIELD(map_min_range_m)),
          forward("map.max_range_m", kMap, "max_range", BIMPROJD_FIELD(map_max_range_m)),
          forward("map.max_linear_speed_mps", kMap, "max_linear_speed", BIMPROJD_FIELD(map_max_linear_speed_mps)),
          forward("map.max_angular_speed_rps", kMap, "max_angular_speed", BIMPROJD_FIELD(map_max_angular_speed_rps)),
          forward("map.icp", kMap, "icp_enable", BIMPROJD_FIELD(map_icp)),
          forward("planes.distance_threshold_m", kPlanes, "distance_threshold",
                  BIMPROJD_FIELD(planes_distance_threshold_m)),
          forward("planes.min_inliers", kPlanes, "min_inliers", BIMPROJD_FIELD(planes_min_inliers)),
          forward("planes.min_area_m2", kPlanes, "min_area", BIMPROJD_FIELD(planes_min_area_m2)),
      });
}

// Alignment, exploration and disambiguation.
void add_alignment_keys(Keys* keys) {
  constexpr int kAlign = BIMPROJ_SETTINGS_ALIGNMENT;
  keys->insert(
      keys->end(),
      {
          forward("align.max_distance_m", kAlign, "max_distance", BIMPROJD_FIELD(align_max_distance_m)),
          forward("align.min_score", kAlign, "min_score", BIMPROJD_FIELD(align_min_score)),
          forward("align.ambiguity_margin", kAlign, "ambiguity_margin", BIMPROJD_FIELD(align_ambiguity_margin)),
          forward("align.min_match_ratio", kAlign, "min_match_ratio", BIMPROJD_FIELD(align_min_match_ratio)),
          forward("align.verify", kAlign, "verify", BIMPROJD_FIELD(align_verify)),
          forward("align.min_support", kAlign, "min_support", BIMPROJD_FIELD(align_min_support)),
          forward("align.ambiguity_area_m2", kAlign, "ambiguity_area", BIMPROJD_FIELD(align_ambiguity_area_m2)),
          forward("align.refine_robust_scale_m", kAlign, "refine_robust_scale",
                  BIMPROJD_FIELD(align_refine_robust_scale_m)),
          flag("explore.enable", BIMPROJD_FIELD(explore.enable)),
          real("explore.wait_s", 0, 3600, "s", BIMPROJD_FIELD(explore.wait_s)),
          degrees("explore.turn_step_deg", 10, 180, BIMPROJD_FIELD(explore.turn_step_rad)),
          degrees("explore.max_turn_deg", 0, 720, BIMPROJD_FIELD(explore.max_turn_rad)),
          real("explore.step_m", 0.1, 5, "m", BIMPROJD_FIELD(explore.step_m)),
          real("explore.max_radius_m", 0, 50, "m", BIMPROJD_FIELD(explore.max_radius_m)),
          integer("explore.max_moves", 0, 100, "", BIMPROJD_FIELD(explore.max_moves)),
          real("explore.clearance_m", 0.1, 5, "m", BIMPROJD_FIELD(explore.clearance_m)),
          real("explore.goal_timeout_s", 1, 600, "s", BIMPROJD_FIELD(explore.goal_timeout_s)),
          flag("align.claim_guard", BIMPROJD_FIELD(disambiguate.guard)),
          flag("disambiguate.enable", BIMPROJD_FIELD(disambiguate.enable)),
          integer("disambiguate.max_moves", 0, 20, "", BIMPROJD_FIELD(disambiguate.max_moves)),
          real("disambiguate.settle_s", 0, 60, "s", BIMPROJD_FIELD(disambiguate.settle_s)),
          real("disambiguate.min_separation", 0.005, 1, "", BIMPROJD_FIELD(disambiguate.min_separation)),
          text(
              "align.zone",
              [](Config& c, const std::string& v, std::string* e) {
                return parse_choice(v, {"plan", "site"}, &c.align_zone, e);
              },
              [](const Config& c) { return c.align_zone; }),
          degrees("align.hint_yaw_tolerance_deg", 1, 180, BIMPROJD_FIELD(align_hint_yaw_tolerance_rad)),
          flag("align.auto", BIMPROJD_FIELD(align_auto)),
          real("align.auto_retry_s", 0.1, 3600, "s", BIMPROJD_FIELD(align_auto_retry_s)),
          integer("align.auto_min_walls", 2, 100, "", BIMPROJD_FIELD(align_auto_min_walls)),
          real("align.min_wall_fill", 0, 1, "", BIMPROJD_FIELD(align_min_wall_fill)),
          real("align.auto_min_wall_area_m2", 0.1, 1000, "m^2", BIMPROJD_FIELD(align_auto_min_wall_area_m2)),
      });
}

#undef BIMPROJD_FIELD

// Built once: the table is the same for every call (a parse that rebuilt its closures each time
// spent most of its time on that), and the libcore ranges are fixed at build time.
const Keys& key_table() {
  static const Keys keys = [] {
    Keys k;
    add_output_keys(&k);
    add_camera_keys(&k);
    add_motion_keys(&k);
    add_mapping_keys(&k);
    add_alignment_keys(&k);
    return k;
  }();
  return keys;
}

const Key* find_key(const std::string& name) {
  static const std::map<std::string, const Key*> index = [] {
    std::map<std::string, const Key*> m;
    for (const Key& k : key_table())
      if (!m.emplace(k.info.name, &k).second)
        throw std::logic_error("config key " + k.info.name + " is in the table twice");
    return m;
  }();
  const auto it = index.find(name);
  return it == index.end() ? nullptr : it->second;
}

bool parse(const std::string& text, bool safe_state_only, Config* out, std::string* error) {
  Config c;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  std::map<std::string, int> seen;  // key -> line it was set on
  while (std::getline(in, line)) {
    ++n;
    // A NUL would end the value early wherever it is used as a C string (paths, URLs):
    // what the daemon used would not be what the file says.
    if (line.find('\0') != std::string::npos) {
      if (safe_state_only) continue;
      *error = "line " + std::to_string(n) + ": contains a NUL byte";
      return false;
    }
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    line = trim(line);
    if (line.empty()) continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos) {
      if (safe_state_only) continue;
      *error = "line " + std::to_string(n) + ": expected 'key = value'";
      return false;
    }
    const std::string key = trim(line.substr(0, eq)), value = trim(line.substr(eq + 1));
    if (safe_state_only && !safe_state_key(key)) continue;
    const Key* k = find_key(key);  // every key, with its range (daemon/README.md, Configuration)
    if (!k) {
      *error = "line " + std::to_string(n) + ": unknown key '" + key + "'";
      return false;
    }
    // A key set twice is a merge mistake (an override appended to a file): which value was meant
    // is not knowable, so neither is taken.
    const auto [prev, fresh] = seen.emplace(key, n);
    if (!fresh) {
      *error = "line " + std::to_string(n) + ": " + key + " is already set on line " + std::to_string(prev->second);
      return false;
    }
    std::string e;
    if (!set_key(*k, c, value, &e)) {
      *error = "line " + std::to_string(n) + ": " + key + ": " + e;
      return false;
    }
  }
  std::string e;
  if (!(safe_state_only ? gpio_check(c, &e) && lcm_check(c, &e) : cross_check(c, &e))) {
    *error = e;
    return false;
  }
  *out = c;
  return true;
}

bool read_file(const std::string& path, std::string* text, std::string* error) {
  // A directory opens as a stream on Linux and reads as empty: the daemon would run on defaults.
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    *error = "cannot open " + path + ": " + std::strerror(errno);
    return false;
  }
  if (!S_ISREG(st.st_mode)) {
    *error = path + ": not a regular file";
    return false;
  }
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    *error = "cannot open " + path + ": " + std::strerror(errno);
    return false;
  }
  std::stringstream ss;
  ss << f.rdbuf();
  if (f.bad()) {
    *error = "cannot read " + path;
    return false;
  }
  *text = ss.str();
  return true;
}

}  // namespace

bool parse_config(const std::string& text, Config* out, std::string* error) { return parse(text, false, out, error); }

const std::vector<ConfigKey>& config_keys() {
  static const std::vector<ConfigKey> keys = [] {
    std::vector<ConfigKey> out;
    for (const Key& k : key_table()) {
      out.push_back(k.info);
      out.back().default_value = show_default(k);
    }
    return out;
  }();
  return keys;
}

bool libcore_setting(int component, const std::string& name, double* default_value, double* min, double* max,
                     const char** unit) {
  size_t n = 0;
  if (bimproj_settings_count(component, &n) != BIMPROJ_OK) return false;
  for (size_t i = 0; i < n; ++i) {
    const char* s = nullptr;
    if (bimproj_settings_describe(component, i, &s, nullptr, default_value, min, max, unit, nullptr) == BIMPROJ_OK &&
        name == s)
      return true;
  }
  return false;
}

double libcore_default(int component, const char* name) {
  double v = 0;
  if (!libcore_setting(component, name, &v, nullptr, nullptr, nullptr))
    throw std::logic_error(std::string("libcore has no setting ") + name);
  return v;
}

bool parse_safe_state_config(const std::string& text, Config* out, std::string* error) {
  return parse(text, true, out, error);
}

bool load_config(const std::string& path, Config* out, std::string* error) {
  std::string text, e;
  if (!read_file(path, &text, error)) return false;
  if (!parse_config(text, out, &e)) {
    *error = path + ": " + e;
    return false;
  }
  return true;
}

bool load_safe_state_config(const std::string& path, Config* out, std::string* error) {
  std::string text, e;
  if (!read_file(path, &text, error)) return false;
  if (!parse_safe_state_config(text, out, &e)) {
    *error = path + ": " + e;
    return false;
  }
  return true;
}

}  // namespace bimprojd

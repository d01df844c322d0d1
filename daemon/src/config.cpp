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

#include <sys/stat.h>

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
  if (v.empty() || *end != '\0' || errno != 0 || !std::isfinite(d)) { *err = "'" + v + "' is not a number"; return false; }
  if (d < lo || d > hi) { *err = v + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]"; return false; }
  *out = d;
  return true;
}

bool parse_int(const std::string& v, int64_t lo, int64_t hi, int64_t* out, std::string* err) {
  char* end = nullptr;
  errno = 0;
  const long long d = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno != 0) { *err = "'" + v + "' is not an integer"; return false; }
  if (d < lo || d > hi) { *err = v + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]"; return false; }
  *out = d;
  return true;
}

bool parse_choice(const std::string& v, std::initializer_list<const char*> choices, std::string* out, std::string* err) {
  std::string all;
  for (const char* c : choices) {
    if (v == c) { *out = v; return true; }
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
    if (!(in >> tok)) { *err = "expected " + std::to_string(N) + " numbers"; return false; }
    if (!parse_double(tok, -1e6, 1e6, &r[i], err)) return false;
  }
  std::string extra;
  if (in >> extra) { *err = "expected " + std::to_string(N) + " numbers, got more"; return false; }
  *out = r;
  return true;
}

bool parse_bool(const std::string& v, bool* out, std::string* err) {
  if (v == "0" || v == "false") { *out = false; return true; }
  if (v == "1" || v == "true") { *out = true; return true; }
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
           (kind == "display" ? std::string("KMS") : std::string("V4L2")) + ": its headers were not found, or it was turned off)";
    return false;
  }
  *out = chosen;
  return true;
}

bool parse_path(const std::string& v, std::string* out, std::string* err) {
  if (v.empty() || v[0] != '/') { *err = "must be an absolute path"; return false; }
  *out = v;
  return true;
}

// "WIDTHxHEIGHT" or "WIDTHxHEIGHT@HZ" (or "auto").
bool parse_mode(const std::string& v, std::string* out, std::string* err) {
  if (v == "auto") { *out = v; return true; }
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
    if (c.gpio_blank_line < 0 && c.gpio_power_line < 0) { *err = "gpio.backend = gpiod needs gpio.blank_line or gpio.power_line"; return false; }
    if (c.gpio_interlock_line < 0) { *err = "gpio.backend = gpiod needs gpio.interlock_line (the interlock is not optional)"; return false; }
    const int64_t l[3] = {c.gpio_power_line, c.gpio_blank_line, c.gpio_interlock_line};
    for (int i = 0; i < 3; ++i)
      for (int j = i + 1; j < 3; ++j)
        if (l[i] >= 0 && l[i] == l[j]) { *err = "gpio: line " + std::to_string(l[i]) + " is used twice"; return false; }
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
  if (ttl < 0) { *err = "lcm.url: ttl must be an integer in [0, 255]"; return false; }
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
      *err = "display.mode " + c.display_mode + " is not display.width x display.height (" + std::to_string(c.display_width) +
             "x" + std::to_string(c.display_height) + ")";
      return false;
    }
  }
  if (c.map_min_range_m >= c.map_max_range_m) { *err = "map.min_range_m must be below map.max_range_m"; return false; }
  // The lidar mounting is a rigid transform: angles beyond a full turn are a typo (degrees?).
  for (int i = 3; i < 6; ++i)
    if (std::fabs(c.T_base_lidar_xyzrpy[i]) > 6.2832) { *err = "robot.T_base_lidar: roll, pitch, yaw are radians in [-2 pi, 2 pi]"; return false; }
  for (int i = 0; i < 3; ++i)
    if (std::fabs(c.T_base_lidar_xyzrpy[i]) > 10) { *err = "robot.T_base_lidar: x, y, z must be within 10 m of the base"; return false; }
  const auto& k = c.projector_fx_fy_cx_cy;
  if (k[0] <= 0 || k[1] <= 0) { *err = "projector.intrinsics: fx and fy must be > 0"; return false; }
  const auto& kc = c.camera_fx_fy_cx_cy;
  const bool cam_uncalibrated = kc[0] == 0 && kc[1] == 0 && kc[2] == 0 && kc[3] == 0;
  if (!cam_uncalibrated && (kc[0] <= 0 || kc[1] <= 0)) { *err = "camera.intrinsics: fx and fy must be > 0 (or all 0: not calibrated)"; return false; }
  for (double d : c.camera_distortion)
    if (std::fabs(d) > 10) { *err = "camera.distortion: |k1 k2 p1 p2 k3| must be <= 10"; return false; }
  for (int i = 3; i < 6; ++i)
    if (std::fabs(c.camera_T_projector_camera_xyzrpy[i]) > 6.2832) { *err = "camera.T_projector_camera: roll, pitch, yaw are radians in [-2 pi, 2 pi]"; return false; }
  for (int i = 0; i < 3; ++i)
    if (std::fabs(c.camera_T_projector_camera_xyzrpy[i]) > 2) { *err = "camera.T_projector_camera: the camera is on the projector head, within 2 m"; return false; }
  if (c.camera_format == "NV12" && (c.camera_width % 2 || c.camera_height % 2)) { *err = "camera.format NV12 needs an even camera.width and camera.height"; return false; }
  // OpenCV coefficients of a real projector lens are well below 1; larger is a units mistake.
  for (double d : c.projector_distortion)
    if (std::fabs(d) > 10) { *err = "projector.distortion: |k1 k2 p1 p2 k3| must be <= 10"; return false; }
  return true;
}

// What --safe-state reads: the outputs it drives dark (GPIO, display) and the bus for the black
// frame. Everything else in the file may be wrong without stopping it (main.cpp).
bool safe_state_key(const std::string& key) {
  return key.rfind("lcm.", 0) == 0 || key.rfind("gpio.", 0) == 0 || key.rfind("display.", 0) == 0;
}

// Built once (parse's static table): the table is the same for every call, and a parse that
// rebuilt its 110 closures each time spent most of its time on that. Each setter fills the Config
// it is given.
using Setter = bool (*)(Config& c, const std::string& v, std::string* e);
using Keys = std::map<std::string, Setter>;

// The bus, the outputs the daemon drives (display, GPIO, projector) and its own files.
void add_output_keys(Keys* keys) {
  keys->insert({
      {"lcm.url", [](Config& c, const std::string& v, std::string* e) {
         if (v.rfind("udpm://", 0) != 0 && v.rfind("memq://", 0) != 0) { *e = "only udpm:// and memq:// LCM URLs are allowed"; return false; }
         c.lcm_url = v;
         return true;
       }},
      {"lcm.robot_id", [](Config& c, const std::string& v, std::string* e) {
         if (!bimproj::channels::valid_robot_id(v, e)) return false;
         c.lcm_robot_id = v;
         return true;
       }},
      {"lcm.allow_network", [](Config& c, const std::string& v, std::string* e) { return parse_bool(v, &c.lcm_allow_network, e); }},
      {"status.period_s", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.01, 60, &c.status_period_s, e); }},
      {"display.backend", [](Config& c, const std::string& v, std::string* e) { return parse_backend("display", v, {"offscreen", "kms"}, &c.display, e); }},
      {"display.device", [](Config& c, const std::string& v, std::string* e) { return parse_path(v, &c.display_device, e); }},
      {"display.connector", [](Config& c, const std::string& v, std::string* e) {
         if (v.empty() || v.size() > 32) { *e = "must be auto or a connector name such as HDMI-A-1"; return false; }
         c.display_connector = v;
         return true;
       }},
      {"display.mode", [](Config& c, const std::string& v, std::string* e) { return parse_mode(v, &c.display_mode, e); }},
      {"gpio.backend", [](Config& c, const std::string& v, std::string* e) { return parse_backend("gpio", v, {"none", "gpiod"}, &c.gpio, e); }},
      {"auth.key_file", [](Config& c, const std::string& v, std::string* e) {
         if (v.empty() || v[0] != '/') { *e = "must be an absolute path"; return false; }
         c.key_file = v;
         return true;
       }},
      {"auth.replay_window_s", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.1, 300, &c.replay_window_s, e); }},
      {"state.dir", [](Config& c, const std::string& v, std::string* e) {
         if (v.empty() || v[0] != '/') { *e = "must be an absolute path"; return false; }
         c.state_dir = v;
         return true;
       }},
      {"display.width", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 1, 8192, &c.display_width, e); }},
      {"display.height", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 1, 8192, &c.display_height, e); }},
      {"display.frame_rate_hz", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.1, 240, &c.display_frame_rate_hz, e); }},
      {"projector.intrinsics", [](Config& c, const std::string& v, std::string* e) { return parse_doubles(v, &c.projector_fx_fy_cx_cy, e); }},
      {"projector.distortion", [](Config& c, const std::string& v, std::string* e) { return parse_doubles(v, &c.projector_distortion, e); }},
      {"projector.line_width_mm", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.1, 100, &c.projector_line_width_mm, e); }},
      {"gpio.chip", [](Config& c, const std::string& v, std::string* e) {
         if (v.empty()) { *e = "must not be empty"; return false; }
         c.gpio_chip = v;
         return true;
       }},
      {"gpio.power_line", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, -1, 4095, &c.gpio_power_line, e); }},
      {"gpio.blank_line", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, -1, 4095, &c.gpio_blank_line, e); }},
      {"gpio.interlock_line", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, -1, 4095, &c.gpio_interlock_line, e); }},
      {"gpio.power_active_low", [](Config& c, const std::string& v, std::string* e) { return parse_bool(v, &c.gpio_power_active_low, e); }},
      {"gpio.blank_active_low", [](Config& c, const std::string& v, std::string* e) { return parse_bool(v, &c.gpio_blank_active_low, e); }},
      {"gpio.interlock_active_low", [](Config& c, const std::string& v, std::string* e) { return parse_bool(v, &c.gpio_interlock_active_low, e); }},
  });
}

// The camera and its closed-loop check of lit frames (docs/camera-check.md).
void add_camera_keys(Keys* keys) {
  keys->insert({
      {"camera.backend", [](Config& c, const std::string& v, std::string* e) { return parse_backend("camera", v, {"none", "v4l2", "lcm"}, &c.camera, e); }},
      {"camera.device", [](Config& c, const std::string& v, std::string* e) { return parse_path(v, &c.camera_device, e); }},
      {"camera.format", [](Config& c, const std::string& v, std::string* e) { return parse_choice(v, {"GREY", "YUYV", "UYVY", "NV12"}, &c.camera_format, e); }},
      {"camera.width", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 16, 16384, &c.camera_width, e); }},
      {"camera.height", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 16, 16384, &c.camera_height, e); }},
      {"camera.frame_rate_hz", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.1, 1000, &c.camera_frame_rate_hz, e); }},
      {"camera.buffers", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 2, 32, &c.camera_buffers, e); }},
      {"camera.intrinsics", [](Config& c, const std::string& v, std::string* e) { return parse_doubles(v, &c.camera_fx_fy_cx_cy, e); }},
      {"camera.distortion", [](Config& c, const std::string& v, std::string* e) { return parse_doubles(v, &c.camera_distortion, e); }},
      {"camera.T_projector_camera", [](Config& c, const std::string& v, std::string* e) {
         if (!parse_doubles(v, &c.camera_T_projector_camera_xyzrpy, e)) return false;
         c.camera_T_projector_camera_known = true;
         return true;
       }},
      {"check.max_error_mm", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.1, 100, &c.check_max_error_mm, e); }},
      {"check.search_px", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 2, 100, &c.check_search_px, e); }},
      {"check.min_interval_s", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 3600, &c.check_min_interval_s, e); }},
      {"check.blank_failed", [](Config& c, const std::string& v, std::string* e) { return parse_bool(v, &c.check_blank_failed, e); }},
      {"check.refine_apply", [](Config& c, const std::string& v, std::string* e) { return parse_bool(v, &c.check_refine_apply, e); }},
      {"check.refine_max_mm", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.1, 100, &c.check_refine_max_mm, e); }},
      {"check.refine_max_deg", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.01, 3, &c.check_refine_max_deg, e); }},
  });
}

// Input limits, the safety gate, navigation, runs and the robot's mounts.
void add_motion_keys(Keys* keys) {
  keys->insert({
      {"safety.pose_max_age_s", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.001, 10, &c.pose_max_age_s, e); }},
      {"input.max_scan_points", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 1, 4 << 20, &c.max_scan_points, e); }},
      {"input.max_site_map_bytes", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 1024, 1 << 30, &c.max_site_map_bytes, e); }},
      {"input.max_site_surfaces", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 1, 1 << 22, &c.max_site_surfaces, e); }},
      {"input.max_mesh_triangles", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 1, 1 << 26, &c.max_mesh_triangles, e); }},
      {"input.max_plan_bytes", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 1024, 1 << 30, &c.max_plan_bytes, e); }},
      {"input.max_plan_goals", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 1, 1 << 20, &c.max_plan_goals, e); }},
      {"input.max_camera_bytes", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 1024, 1 << 30, &c.max_camera_bytes, e); }},
      {"input.max_queued_scans", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 1, 1000, &c.max_queued_scans, e); }},
      {"input.max_plan_items", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 1, 1 << 20, &c.max_plan_items, e); }},
      {"safety.odometry_timeout_s", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.01, 10, &c.odometry_timeout_s, e); }},
      {"safety.stationary_linear_mps", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 1, &c.stationary_linear_mps, e); }},
      {"safety.stationary_angular_rps", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 1, &c.stationary_angular_rps, e); }},
      {"nav.position_tolerance_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.001, 5, &c.nav_position_tolerance_m, e); }},
      {"nav.yaw_tolerance_rad", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.001, 3.2, &c.nav_yaw_tolerance_rad, e); }},
      {"nav.arrival_hold_s", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 60, &c.nav_arrival_hold_s, e); }},
      {"run.hold_s", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 86400, &c.run_hold_s, e); }},
      {"run.goal_timeout_s", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 1, 86400, &c.run_goal_timeout_s, e); }},
      {"run.align_timeout_s", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 1, 86400, &c.run_align_timeout_s, e); }},
      {"robot.T_base_lidar", [](Config& c, const std::string& v, std::string* e) { return parse_doubles(v, &c.T_base_lidar_xyzrpy, e); }},
      {"robot.T_base_projector", [](Config& c, const std::string& v, std::string* e) { return parse_doubles(v, &c.T_base_projector_xyzrpy, e); }},
  });
}

// Local map, planes, alignment, exploration and re-localisation.
void add_perception_keys(Keys* keys) {
  keys->insert({
      {"reloc.sweeps", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 1, 100, &c.reloc_sweeps, e); }},
      {"reloc.max_attempts", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 1, 100, &c.reloc_max_attempts, e); }},
      {"reloc.max_motion_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.001, 1, &c.reloc_max_motion_m, e); }},
      {"reloc.max_creep_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.002, 1, &c.reloc_max_creep_m, e); }},
      {"reloc.voxel_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.01, 0.3, &c.reloc_voxel_m, e); }},
      {"reloc.inlier_distance_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.005, 0.5, &c.reloc_inlier_distance_m, e); }},
      {"reloc.min_inlier_ratio", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 1, &c.reloc_min_inlier_ratio, e); }},
      {"reloc.max_rms_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.001, 0.5, &c.reloc_max_rms_m, e); }},
      {"reloc.min_constraint", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 1, &c.reloc_min_constraint, e); }},
      {"reloc.max_prior_translation_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.01, 10, &c.reloc_max_prior_translation_m, e); }},
      {"reloc.max_prior_rotation_rad", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.001, 3.14, &c.reloc_max_prior_rotation_rad, e); }},
      {"reloc.deviation_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.001, 1, &c.reloc_deviation_m, e); }},
      {"map.voxel_size_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.01, 1, &c.map_voxel_size_m, e); }},
      {"map.max_points", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 10000, 20000000, &c.map_max_points, e); }},
      {"map.keep_radius_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 1000, &c.map_keep_radius_m, e); }},
      {"map.min_range_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 10, &c.map_min_range_m, e); }},
      {"map.max_range_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.5, 300, &c.map_max_range_m, e); }},
      {"map.max_linear_speed_mps", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.1, 20, &c.map_max_linear_speed_mps, e); }},
      {"map.max_angular_speed_rps", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.1, 20, &c.map_max_angular_speed_rps, e); }},
      {"map.icp", [](Config& c, const std::string& v, std::string* e) { return parse_bool(v, &c.map_icp, e); }},
      {"planes.distance_threshold_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.005, 0.5, &c.planes_distance_threshold_m, e); }},
      {"planes.min_inliers", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 10, 1000000, &c.planes_min_inliers, e); }},
      {"planes.min_area_m2", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.01, 100, &c.planes_min_area_m2, e); }},
      {"align.max_distance_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.01, 2, &c.align_max_distance_m, e); }},
      {"align.min_score", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 1000, &c.align_min_score, e); }},
      {"align.ambiguity_margin", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 1000, &c.align_ambiguity_margin, e); }},
      {"align.min_match_ratio", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 1, &c.align_min_match_ratio, e); }},
      {"align.verify", [](Config& c, const std::string& v, std::string* e) { return parse_bool(v, &c.align_verify, e); }},
      {"align.min_support", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 1, &c.align_min_support, e); }},
      {"align.ambiguity_area_m2", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 1000, &c.align_ambiguity_area_m2, e); }},
      {"align.refine_robust_scale_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 1, &c.align_refine_robust_scale_m, e); }},
      {"explore.enable", [](Config& c, const std::string& v, std::string* e) { return parse_bool(v, &c.explore.enable, e); }},
      {"explore.wait_s", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 3600, &c.explore.wait_s, e); }},
      {"explore.turn_step_deg", [](Config& c, const std::string& v, std::string* e) {
         double d = 0;
         if (!parse_double(v, 10, 180, &d, e)) return false;
         c.explore.turn_step_rad = d * 3.14159265358979323846 / 180.0;
         return true;
       }},
      {"explore.max_turn_deg", [](Config& c, const std::string& v, std::string* e) {
         double d = 0;
         if (!parse_double(v, 0, 720, &d, e)) return false;
         c.explore.max_turn_rad = d * 3.14159265358979323846 / 180.0;
         return true;
       }},
      {"explore.step_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.1, 5, &c.explore.step_m, e); }},
      {"explore.max_radius_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 50, &c.explore.max_radius_m, e); }},
      {"explore.max_moves", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 0, 100, &c.explore.max_moves, e); }},
      {"explore.clearance_m", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.1, 5, &c.explore.clearance_m, e); }},
      {"explore.goal_timeout_s", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 1, 600, &c.explore.goal_timeout_s, e); }},
      {"align.claim_guard", [](Config& c, const std::string& v, std::string* e) { return parse_bool(v, &c.disambiguate.guard, e); }},
      {"disambiguate.enable", [](Config& c, const std::string& v, std::string* e) { return parse_bool(v, &c.disambiguate.enable, e); }},
      {"disambiguate.max_moves", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 0, 20, &c.disambiguate.max_moves, e); }},
      {"disambiguate.settle_s", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 60, &c.disambiguate.settle_s, e); }},
      {"disambiguate.min_separation", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.005, 1, &c.disambiguate.min_separation, e); }},
      {"align.zone", [](Config& c, const std::string& v, std::string* e) { return parse_choice(v, {"plan", "site"}, &c.align_zone, e); }},
      {"align.hint_yaw_tolerance_deg", [](Config& c, const std::string& v, std::string* e) {
         double d = 0;
         if (!parse_double(v, 1, 180, &d, e)) return false;
         c.align_hint_yaw_tolerance_rad = d * 3.14159265358979323846 / 180.0;
         return true;
       }},
      {"align.auto", [](Config& c, const std::string& v, std::string* e) { return parse_bool(v, &c.align_auto, e); }},
      {"align.auto_retry_s", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.1, 3600, &c.align_auto_retry_s, e); }},
      {"align.auto_min_walls", [](Config& c, const std::string& v, std::string* e) { return parse_int(v, 2, 100, &c.align_auto_min_walls, e); }},
      {"align.min_wall_fill", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0, 1, &c.align_min_wall_fill, e); }},
      {"align.auto_min_wall_area_m2", [](Config& c, const std::string& v, std::string* e) { return parse_double(v, 0.1, 1000, &c.align_auto_min_wall_area_m2, e); }},
  });
}

bool parse(const std::string& text, bool safe_state_only, Config* out, std::string* error) {
  Config c;
  // Every key with its setter into c, which checks the value's range (daemon/README.md, Configuration).
  static const Keys keys = [] {
    Keys k;
    add_output_keys(&k);
    add_camera_keys(&k);
    add_motion_keys(&k);
    add_perception_keys(&k);
    return k;
  }();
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
    const auto it = keys.find(key);
    if (it == keys.end()) { *error = "line " + std::to_string(n) + ": unknown key '" + key + "'"; return false; }
    // A key set twice is a merge mistake (an override appended to a file): which value was meant
    // is not knowable, so neither is taken.
    const auto [prev, fresh] = seen.emplace(key, n);
    if (!fresh) {
      *error = "line " + std::to_string(n) + ": " + key + " is already set on line " + std::to_string(prev->second);
      return false;
    }
    std::string e;
    if (!it->second(c, value, &e)) { *error = "line " + std::to_string(n) + ": " + key + ": " + e; return false; }
  }
  std::string e;
  if (!(safe_state_only ? gpio_check(c, &e) && lcm_check(c, &e) : cross_check(c, &e))) { *error = e; return false; }
  *out = c;
  return true;
}

bool read_file(const std::string& path, std::string* text, std::string* error) {
  // A directory opens as a stream on Linux and reads as empty: the daemon would run on defaults.
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) { *error = "cannot open " + path + ": " + std::strerror(errno); return false; }
  if (!S_ISREG(st.st_mode)) { *error = path + ": not a regular file"; return false; }
  std::ifstream f(path, std::ios::binary);
  if (!f) { *error = "cannot open " + path + ": " + std::strerror(errno); return false; }
  std::stringstream ss;
  ss << f.rdbuf();
  if (f.bad()) { *error = "cannot read " + path; return false; }
  *text = ss.str();
  return true;
}

}  // namespace

bool parse_config(const std::string& text, Config* out, std::string* error) { return parse(text, false, out, error); }

bool parse_safe_state_config(const std::string& text, Config* out, std::string* error) {
  return parse(text, true, out, error);
}

bool load_config(const std::string& path, Config* out, std::string* error) {
  std::string text, e;
  if (!read_file(path, &text, error)) return false;
  if (!parse_config(text, out, &e)) { *error = path + ": " + e; return false; }
  return true;
}

bool load_safe_state_config(const std::string& path, Config* out, std::string* error) {
  std::string text, e;
  if (!read_file(path, &text, error)) return false;
  if (!parse_safe_state_config(text, out, &e)) { *error = path + ": " + e; return false; }
  return true;
}

}  // namespace bimprojd

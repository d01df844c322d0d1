// SPDX-License-Identifier: Apache-2.0
// bimprojd configuration: a flat `key = value` file (/etc/bimproj/bimprojd.conf).
// Every key has a default and a range; an unknown key or a bad value is an error, so a
// typo in the field cannot silently fall back to a default.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <bimproj/bimproj.h>

#include "disambiguate.hpp"
#include "explore.hpp"

namespace bimprojd {

/// The default of libcore setting `name` of `component` (::bimproj_settings_component), read from
/// the table libcore's setter checks: a key the daemon forwards takes the library's default, so
/// the number is written once (in libcore). Throws std::logic_error for an unknown setting.
double libcore_default(int component, const char* name);

/// Range and unit of a libcore setting (bimproj_settings_describe); outputs may be null. False if
/// `component` has no setting `name`.
bool libcore_setting(int component, const std::string& name, double* default_value, double* min, double* max,
                     const char** unit);

struct Config {
  std::string lcm_url =
      "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304";  ///< ttl=0: never leaves the host; 4 MiB receive buffer
                                                                ///< for fragmented sweeps
  /// Several robots on one site network: a non-empty id puts "ID/" in front of every channel this
  /// daemon uses and is bound into every command's MAC (lcmtypes/channels.txt, DESIGN.md §3).
  /// "" = the bare channel names.
  std::string lcm_robot_id;
  bool lcm_allow_network = false;  ///< 1: a udpm:// TTL above 0 (traffic off this host) is meant
  double status_period_s = 1.0;    ///< STATUS publication period [s]

  // Safety (DESIGN.md §5): every condition here must hold for the projector to be lit.
  double pose_max_age_s = 0.2;           ///< dark when the odometry pose is older than this in message time [s]
  double odometry_timeout_s = 0.5;       ///< dark when no odometry arrived for this long in wall time [s]
  double stationary_linear_mps = 0.02;   ///< |v| below this counts as standing still [m/s]
  double stationary_angular_rps = 0.02;  ///< |w| below this counts as standing still [rad/s]

  // Navigation (DESIGN.md §4.4): arrival = within tolerance and stationary for the hold time.
  double nav_position_tolerance_m = 0.10;  ///< [m]
  double nav_yaw_tolerance_rad = 0.05;     ///< [rad]
  double nav_arrival_hold_s = 1.0;         ///< [s] of message time
  // Autonomous runs (the `run` command, daemon/README.md "Runs"), all in message time.
  double run_hold_s = 10.0;            ///< each goal is lit this long, then the next goal [s]; 0 = until `next`
  double run_goal_timeout_s = 180.0;   ///< goto to light longer than this: the goal fails [s]
  double run_align_timeout_s = 300.0;  ///< a run not aligned within this after its start is aborted [s]
  // Re-localisation at the stand (DESIGN.md §4.5): static scan, registration, trust checks.
  int64_t reloc_sweeps = 3;          ///< static-scan sweeps collected before re-localising
  int64_t reloc_max_attempts = 2;    ///< static scans tried per stand before FAULT
  double reloc_max_motion_m = 0.01;  ///< odometry motion during collection that restarts it [m]
  /// Odometry pose change since the accepted re-localisation (m, plus rad at 1 m) that voids it
  /// while projecting, whatever the twist says. Above a legged base's settling creep (~1 cm),
  /// below a push or an odometry jump; within it the odometry carries the small motion.
  double reloc_max_creep_m = 0.03;
  double reloc_voxel_m =
      libcore_default(BIMPROJ_SETTINGS_RELOCALIZATION, "voxel_fine");  ///< finest registration voxel [m]
  double reloc_inlier_distance_m =
      libcore_default(BIMPROJ_SETTINGS_RELOCALIZATION, "inlier_distance");  ///< |point-to-plane| of an inlier [m]
  double reloc_min_inlier_ratio =
      libcore_default(BIMPROJ_SETTINGS_RELOCALIZATION, "min_inlier_ratio");  ///< fewer inliers: poor fit
  double reloc_max_rms_m =
      libcore_default(BIMPROJ_SETTINGS_RELOCALIZATION, "max_rms");  ///< inlier RMS above this: poor fit [m]
  double reloc_min_constraint =
      libcore_default(BIMPROJ_SETTINGS_RELOCALIZATION,
                      "min_constraint");  ///< scaled Hessian eigenvalue per inlier below this: degenerate
  // The daemon's own defaults (config.cpp own_default: its prior is an alignment just verified).
  double reloc_max_prior_translation_m = 0.5;  ///< estimate farther from the aligned pose: poor fit [m]
  double reloc_max_prior_rotation_rad = 0.1;   ///< [rad]
  double reloc_deviation_m =
      libcore_default(BIMPROJ_SETTINGS_RELOCALIZATION, "deviation");  ///< surfaces off the BIM by more are flagged [m]

  // Robot geometry: x y z [m] roll pitch yaw [rad].
  std::array<double, 6> T_base_lidar_xyzrpy{0, 0, 0.3, 0, 0, 0};
  std::array<double, 6> T_base_projector_xyzrpy{0, 0, 0.5, 0, 0, 0};

  // Perception (DESIGN.md §4.1-4.3): local map, plane segmentation, BIM-SLAM alignment. The keys
  // forwarded to libcore take its defaults, except where config.cpp's table says own_default.
  double map_voxel_size_m = libcore_default(BIMPROJ_SETTINGS_LOCAL_MAP, "voxel_size");  ///< local-map voxel edge [m]
  int64_t map_max_points =
      1000000;  ///< voxel cap; beyond it the oldest, then furthest go (own default: alignment time)
  double map_keep_radius_m = libcore_default(BIMPROJ_SETTINGS_LOCAL_MAP,
                                             "keep_radius");  ///< keep points within this of the robot [m] (0 = all)
  double map_min_range_m =
      libcore_default(BIMPROJ_SETTINGS_LOCAL_MAP, "min_range");  ///< LiDAR returns closer than this are dropped [m]
  double map_max_range_m = libcore_default(BIMPROJ_SETTINGS_LOCAL_MAP, "max_range");  ///< ... and farther than this [m]
  double map_max_linear_speed_mps = libcore_default(
      BIMPROJ_SETTINGS_LOCAL_MAP, "max_linear_speed");  ///< faster odometry is a jump: the map restarts [m/s]
  double map_max_angular_speed_rps = libcore_default(BIMPROJ_SETTINGS_LOCAL_MAP, "max_angular_speed");  ///< [rad/s]
  bool map_icp = libcore_default(BIMPROJ_SETTINGS_LOCAL_MAP, "icp_enable") !=
                 0;  ///< scan-to-map ICP on each sweep (cuts drift, O(map))
  double planes_distance_threshold_m =
      libcore_default(BIMPROJ_SETTINGS_SEGMENTATION, "distance_threshold");  ///< RANSAC inlier gate [m]
  int64_t planes_min_inliers =
      int64_t(libcore_default(BIMPROJ_SETTINGS_SEGMENTATION, "min_inliers"));  ///< smallest plane, in voxels
  double planes_min_area_m2 =
      libcore_default(BIMPROJ_SETTINGS_SEGMENTATION, "min_area");  ///< smallest plane extent [m^2]
  double align_max_distance_m = libcore_default(BIMPROJ_SETTINGS_ALIGNMENT,
                                                "max_distance");  ///< point-to-plane gate of a match (paper: 0.2 m) [m]
  double align_min_score = libcore_default(BIMPROJ_SETTINGS_ALIGNMENT, "min_score");  ///< best S below this = refused
  double align_ambiguity_margin =
      libcore_default(BIMPROJ_SETTINGS_ALIGNMENT,
                      "ambiguity_margin");  ///< best S - runner-up S below this = ambiguous (align.verify = 0)
  double align_min_match_ratio =
      libcore_default(BIMPROJ_SETTINGS_ALIGNMENT,
                      "min_match_ratio");  ///< matched / detected walls below this = refused (align.verify = 0)
  bool align_verify = libcore_default(BIMPROJ_SETTINGS_ALIGNMENT, "verify") !=
                      0;  ///< decide on verified point evidence; false = S margin alone
  double align_min_support = libcore_default(
      BIMPROJ_SETTINGS_ALIGNMENT, "min_support");  ///< verified share of the observed plane area below this = refused
  double align_ambiguity_area_m2 = libcore_default(
      BIMPROJ_SETTINGS_ALIGNMENT, "ambiguity_area");  ///< runner-up must be contradicted by this much more area [m^2]
  double align_refine_robust_scale_m =
      libcore_default(BIMPROJ_SETTINGS_ALIGNMENT,
                      "refine_robust_scale");  ///< Cauchy scale of the last refinement round [m]; 0 = plain LSQ
  bool align_auto = true;                      ///< align unasked once the coverage criterion holds
  double align_auto_retry_s = 5.0;             ///< at most one automatic attempt per this [s] of message time
  int64_t align_auto_min_walls = 3;            ///< coverage: wall planes needed ...
  double align_auto_min_wall_area_m2 = 1.0;    ///< ... each at least this large [m^2]
  ExploreLimits explore;                       ///< explore.*: moving to map while coverage is lacking (explore.hpp)
  DisambiguateLimits disambiguate;  ///< disambiguate.*: driving to tell ambiguous hypotheses apart (disambiguate.hpp)
  std::string align_zone =
      "plan";  ///< plan: hypotheses outside the plan's work zone are discarded; site: whole building
  double align_hint_yaw_tolerance_rad =
      30 * 3.14159265358979323846 /
      180;  ///< an `align near=x,y,yaw` hint's heading tolerance [rad] (30 deg, as the key says)
  double align_min_wall_fill = 0.0;  ///< occupied share of the walls' extent needed to claim an alignment (0 = off:
                                     ///< libcore verifies every claim on point evidence)

  std::string display = "offscreen";              ///< offscreen | kms
  std::string display_device = "/dev/dri/card0";  ///< kms: the DRM card node (not a render node)
  std::string display_connector =
      "auto";  ///< kms: connector name as the kernel calls it (HDMI-A-1, DP-2), or auto = first connected
  std::string display_mode =
      "auto";  ///< kms: WIDTHxHEIGHT[@HZ]; must be display.width x display.height; auto = best mode of that size
  int64_t display_width = 1920;                                       ///< projector resolution [px]
  int64_t display_height = 1080;                                      ///< [px]
  double display_frame_rate_hz = 10;                                  ///< frames per second on the offscreen/kms output
  std::array<double, 4> projector_fx_fy_cx_cy{1500, 1500, 960, 540};  ///< intrinsics [px]
  std::array<double, 5> projector_distortion{0, 0, 0, 0, 0};  ///< k1 k2 p1 p2 k3 (OpenCV); st-1080p: none calibrated
  double projector_line_width_mm = 3.0;  ///< layout line width ON THE SURFACE [mm] (st-1080p: 3 mm)

  std::string gpio = "none";            ///< none | gpiod
  std::string gpio_chip = "gpiochip0";  ///< gpiod chip: name, path, label or number
  int64_t gpio_power_line = -1;         ///< offset of the projector power output, -1 = not wired
  int64_t gpio_blank_line = -1;         ///< offset of the blank (shutter) output, -1 = not wired
  int64_t gpio_interlock_line = -1;     ///< offset of the interlock input (required for gpiod)
  bool gpio_power_active_low = false;
  bool gpio_blank_active_low = false;
  bool gpio_interlock_active_low = false;

  std::string camera = "none";                ///< none | v4l2 | lcm
  std::string camera_device = "/dev/video0";  ///< v4l2: the capture node
  std::string camera_format = "GREY";         ///< v4l2 pixel format: GREY | YUYV | UYVY | NV12 (only the luma is kept)
  int64_t camera_width = 1280;                ///< v4l2 capture size [px]
  int64_t camera_height = 720;                ///< [px]
  double camera_frame_rate_hz = 30;           ///< v4l2 frame rate asked of the driver [Hz]
  int64_t camera_buffers = 4;                 ///< v4l2 mmap buffers
  std::array<double, 4> camera_fx_fy_cx_cy{0, 0, 0, 0};    ///< v4l2 intrinsics [px]; all 0 = not calibrated
  std::array<double, 5> camera_distortion{0, 0, 0, 0, 0};  ///< k1 k2 p1 p2 k3 (OpenCV)
  bool camera_T_projector_camera_known = false;            ///< camera.T_projector_camera given
  std::array<double, 6> camera_T_projector_camera_xyzrpy{0, 0, 0,
                                                         0, 0, 0};  ///< camera mount on the projector head [m, rad]
  // The closed-loop camera check of lit frames (docs/camera-check.md); needs camera != none.
  double check_max_error_mm =
      libcore_default(BIMPROJ_SETTINGS_CAMERA_CHECK,
                      "max_error_mm");  ///< an outline whose worst point is farther off fails (DESIGN.md §6: 2 mm) [mm]
  double check_search_px = libcore_default(
      BIMPROJ_SETTINGS_CAMERA_CHECK, "search_px");  ///< half-length of the profile across each predicted line [px]
  double check_min_interval_s = 1.0;                ///< at most one check per this much message time [s]
  bool check_blank_failed = true;  ///< hide an item whose outline failed (issue #9 item 5); 0 = report only
  bool check_refine_apply =
      true;  ///< once per goal, render at a well-conditioned refined pose and check again (refinement.hpp)
  double check_refine_max_mm = 20;    ///< a refinement moving the projector farther is refused (a wrong match) [mm]
  double check_refine_max_deg = 1.0;  ///< ... or turning it more [deg]
  std::string key_file = "/etc/bimproj/keys";  ///< HMAC deployment keys (root-only)
  double replay_window_s = 5.0;                ///< accepted clock skew of signed commands [s]
  std::string state_dir = "/var/lib/bimproj";  ///< last good alignment is kept here

  // Untrusted input bounds (DESIGN.md §5): larger messages are rejected before decoding.
  int64_t max_scan_points = 262144;       ///< points per lidar_scan_t
  int64_t max_site_map_bytes = 64 << 20;  ///< encoded site_map_t [bytes]
  int64_t max_site_surfaces = 100000;
  int64_t max_mesh_triangles = 4 << 20;
  int64_t max_plan_bytes = 16 << 20;  ///< encoded plan_t [bytes]
  int64_t max_plan_goals = 1000;
  int64_t max_plan_items = 10000;
  int64_t max_camera_bytes = 64 << 20;  ///< camera_frame_t pixel data [bytes]
  /// Load shedding (input_queue.hpp): at most this many LIDAR_SCAN sweeps wait in the loop's
  /// inbox; one more sheds the oldest waiting. Commands and odometry are never shed.
  int64_t max_queued_scans = 4;
};

enum class ConfigKeyType { kReal, kInteger, kFlag, kText };

/// One key of the config file as the parser checks it (config.cpp's table).
struct ConfigKey {
  std::string name;
  ConfigKeyType type = ConfigKeyType::kText;
  double min = 0, max = 0;     ///< kReal, kInteger: inclusive range, in the key's unit
  std::string unit;            ///< "m", "s", "deg", ... ; "" = a count, a ratio, a flag or text
  std::string default_value;   ///< as the config file writes it; "" for text = unset
  int libcore_component = -1;  ///< a forwarded key: range, type and unit are libcore's setting ...
  std::string libcore_name;    ///< ... of this name (bimproj_settings_describe)
  std::string own_default;     ///< a forwarded key whose default is not libcore's: why
};

/// Every key, in the table's order (what `bimprojd --describe-config` prints).
const std::vector<ConfigKey>& config_keys();

/// Whether a back end of this name is compiled into this binary (daemon/CMakeLists.txt
/// BIMPROJ_WITH_KMS / BIMPROJ_WITH_V4L2); `kind` is "display", "gpio" or "camera".
bool backend_built(const std::string& kind, const std::string& name);

/// Parses `text`; on failure returns false and sets `error` to "LINE: message".
bool parse_config(const std::string& text, Config* out, std::string* error);

/// Reads and parses a file; false with a message on I/O or parse failure (a directory or
/// other non-regular file, a NUL byte, a key set twice, an unknown key, a value out of range).
bool load_config(const std::string& path, Config* out, std::string* error);

/// What `bimprojd --safe-state` reads: only lcm.url and the gpio.* and display.* keys, with the
/// same checks; every other line is skipped unread, so a config broken elsewhere still lets the
/// outputs be driven dark. False only when one of those keys is itself wrong.
bool parse_safe_state_config(const std::string& text, Config* out, std::string* error);
bool load_safe_state_config(const std::string& path, Config* out, std::string* error);

}  // namespace bimprojd

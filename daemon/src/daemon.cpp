// SPDX-License-Identifier: Apache-2.0
// Construction and start: keys, GPIO (dark first), LCM, display, renderer, camera check, saved
// state, the loop's fds and the subscriptions. The service's parts are in daemon_*.cpp (daemon/README.md).
#include "daemon.hpp"

#include <systemd/sd-daemon.h>

#include <algorithm>
#include <cstring>

#include "log.hpp"

namespace bimprojd {

Daemon::Daemon(const Config& config, std::unique_ptr<Localizer> localizer)
    : cfg_(config),
      ch_(bimproj::channels::for_robot(config.lcm_robot_id)),
      limits_(limits_from_config(config)),
      loc_(std::move(localizer)),
      gate_(GateSettings{config.pose_max_age_s, config.odometry_timeout_s}),
      store_(config.state_dir),
      explorer_(config.explore),
      disamb_(limits_for_range(config.disambiguate, config.map_max_range_m), config.explore) {
  bimproj_transform_identity(T_bim_map_);
  bimproj_transform_identity(static_scan_.T_map_base);
  const double xyz[3] = {cfg_.T_base_projector_xyzrpy[0], cfg_.T_base_projector_xyzrpy[1],
                         cfg_.T_base_projector_xyzrpy[2]};
  const double rpy[3] = {cfg_.T_base_projector_xyzrpy[3], cfg_.T_base_projector_xyzrpy[4],
                         cfg_.T_base_projector_xyzrpy[5]};
  bimproj_transform_from_xyz_rpy(xyz, rpy, T_base_projector_);
  const auto& l = cfg_.T_base_lidar_xyzrpy;
  const double lxyz[3] = {l[0], l[1], l[2]}, lrpy[3] = {l[3], l[4], l[5]};
  bimproj_transform_from_xyz_rpy(lxyz, lrpy, T_base_lidar_);
}

Daemon::~Daemon() { bimproj_site_map_free(site_map_); }

bool Daemon::start(const std::string& key_file, std::string* error) {
  if (!keys_.load(key_file, error)) return false;
  auth_ = std::make_unique<CommandAuthenticator>(&keys_, cfg_.replay_window_s, 65536, cfg_.lcm_robot_id);
  // GPIO first: the outputs are requested dark, before anything could light them.
  gpio_ = make_gpio(cfg_, error);
  if (!gpio_) return false;
  lcm_ = std::make_unique<lcm::LCM>(cfg_.lcm_url);
  if (!lcm_->good()) {
    *error = "cannot open LCM at " + cfg_.lcm_url;
    return false;
  }
  out_ = std::make_unique<Publisher>(lcm_.get(), ch_);
  // After LCM: camera.backend = lcm subscribes CAMERA_FRAME on it.
  camera_ = make_camera(
      cfg_, lcm_.get(), [this](const std::string& ch, const std::string& why) { reject(ch, why); }, error);
  if (!camera_) return false;
  display_ = make_display(cfg_, lcm_.get(), error);
  if (!display_) return false;
  // The renderer at start, not at the first stand: a machine without EGL is a deployment
  // error to report now, not a projector that silently never lights.
  renderer_ = std::make_unique<LayoutRenderer>();
  if (!renderer_->open(cfg_, error)) {
    *error = "display: " + *error;
    return false;
  }
  if (cfg_.camera != "none") {
    check_ = std::make_unique<FrameCheck>();
    if (!check_->open(cfg_.check_max_error_mm, cfg_.check_search_px, cfg_.check_refine_max_mm,
                      cfg_.check_refine_max_deg, error))
      return false;
  }

  SavedAlignment saved;
  std::string e;
  const int r = store_.load(&saved, &e);
  if (r < 0) logf(SD_WARNING, "ignoring saved state: %s", e.c_str());
  if (r > 0) {
    site_id_ = saved.site_id;
    accept_alignment(saved.T_bim_map, saved.score, 0, 0, 0, AlignmentSource::kSaved);
  }
  std::string run_text;
  const int rr = store_.load_run(&run_text, &e);
  if (rr < 0) logf(SD_WARNING, "ignoring the saved run: %s", e.c_str());
  if (rr > 0) {
    if (RunBook::parse(run_text, &pending_run_, &e)) {
      have_pending_run_ = true;
      const std::string g = pending_run_.interrupted_goal();
      logf(SD_NOTICE, "run %lld of plan %s was interrupted%s%s: it resumes when the plan arrives again",
           (long long)pending_run_.run_id(), pending_run_.plan_id().c_str(), g.empty() ? "" : " at goal ", g.c_str());
    } else {
      // Left in place for inspection; a new run overwrites it.
      logf(SD_WARNING, "ignoring the saved run %s: %s", store_.run_path().c_str(), e.c_str());
    }
  }

  uint64_t wd_usec = 0;
  const bool watchdog = sd_watchdog_enabled(0, &wd_usec) > 0 && wd_usec > 0;
  // Three pings per watchdog period: one late loop iteration is not yet a missed ping.
  if (!fds_.open(cfg_.status_period_s, 1.0 / cfg_.display_frame_rate_hz, watchdog ? wd_usec * 1e-6 / 3 : 0, error))
    return false;
  if (!worker_.start(error)) return false;

  // Exact channel names, never a regex: another robot's channels ("B/...") are not even received.
  // Every message goes through the inbox (enqueue, handle_inputs). LCM's own queues only hold
  // what arrives while one loop iteration runs, or while the process is not scheduled at all:
  // when one is full LCM drops that channel's *newest* message, so the small, never-shed kinds
  // get room for seconds of a stalled process (odometry at 200 Hz: 5 s), and the sweeps (1.4 MB
  // each for an OS1-64) at least 16, so that after a stall of up to 0.4 s at 40 Hz it is still
  // the inbox's rule, oldest first, that sheds them.
  inbox_ = InputQueue(static_cast<size_t>(cfg_.max_queued_scans));
  lcm_->subscribe(ch_.LIDAR_SCAN, &Daemon::enqueue, this)
      ->setQueueCapacity(static_cast<int>(std::max<int64_t>(16, cfg_.max_queued_scans)));
  lcm_->subscribe(ch_.ODOMETRY, &Daemon::enqueue, this)->setQueueCapacity(1024);
  lcm_->subscribe(ch_.SITE_MAP, &Daemon::enqueue, this)->setQueueCapacity(2);
  lcm_->subscribe(ch_.PLAN, &Daemon::enqueue, this)->setQueueCapacity(2);
  lcm_->subscribe(ch_.COMMAND, &Daemon::enqueue, this)->setQueueCapacity(256);
  std::string ge;
  if (!gpio_->set_outputs(false, false, &ge)) {
    *error = ge;
    return false;
  }
  logf(SD_INFO,
       "started: lcm %s%s%s, display %s (%lldx%lld, renderer %s), gpio %s, camera %s, localizer %s, %zu key(s), state "
       "%s",
       cfg_.lcm_url.c_str(), ch_.robot_id.empty() ? "" : ", robot ", ch_.robot_id.c_str(), display_->name(),
       (long long)cfg_.display_width, (long long)cfg_.display_height, renderer_->gl_renderer(), gpio_->name(),
       camera_->name(), loc_->name(), keys_.size(), state_name(state_));
  if (!check_)
    logf(SD_NOTICE, "camera.backend none: lit frames are not checked by camera (STATUS.check_worst_error_mm stays -1)");
  else
    logf(SD_INFO, "camera check of lit frames: limit %.2f mm per outline, failed items %s", cfg_.check_max_error_mm,
         cfg_.check_blank_failed ? "blanked" : "only reported");
  return true;
}

}  // namespace bimprojd

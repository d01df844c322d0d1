// SPDX-License-Identifier: Apache-2.0
// The service loop: one poll() over every fd (loop_fds.hpp), then each part in a fixed order;
// the orderly shutdown, dark first.
#include "daemon.hpp"

#include <signal.h>
#include <systemd/sd-daemon.h>

#include <bimproj/run_summary_t.hpp>
#include <cerrno>
#include <cstring>

#include "log.hpp"

namespace bimprojd {

int Daemon::run() {
  sd_notify(0, "READY=1");
  show_frame();
  publish_status();
  while (!stop_ && loop_once()) {}
  shut_down();
  return 0;
}

bool Daemon::loop_once() {
  PollSet p;
  const int i_lcm = p.add(lcm_->getFileno());
  const int i_sig = p.add(fds_.signal_fd());
  const int i_status = p.add(fds_.status_fd());
  const int i_frame = p.add(fds_.frame_fd());
  const int i_job = p.add(worker_.fd());
  const int i_wd = p.add(fds_.watchdog_fd());
  const int i_gpio = p.add(gpio_->fd());
  const int i_cam = p.add(camera_->fd());
  const int i_disp = p.add(display_->fd());
  // Queued input is handled without sleeping; a pending on-change STATUS is rate limited to
  // 20 Hz; otherwise sleep until an fd.
  const int timeout_ms = !inbox_.empty() ? 0 : status_dirty_ ? 50 : -1;
  if (p.wait(timeout_ms) < 0) {
    if (errno == EINTR) return true;
    logf(SD_ERR, "poll failed: %s", std::strerror(errno));
    return false;
  }
  if (p.readable(i_sig)) on_signals();
  if (p.readable(i_lcm)) read_bus();
  handle_inputs();
  if (p.readable(i_job)) on_job_done();
  serve_devices(p.readable(i_gpio), p.readable(i_cam));
  // The gate is re-evaluated on every iteration, whatever woke us, against everything the bus
  // has delivered: a sweep can take the loop hundreds of ms to map on a loaded host, and the
  // odometry that arrived meanwhile is still in the socket, not in the inbox the gate looks at
  // (lab_faults.yaml under load: 2 frames lit with a pose 0.62 and 1.28 s behind the sim).
  read_bus();
  update_gate();
  step_run();
  if (p.readable(i_frame)) {
    LoopFds::drain(fds_.frame_fd());
    // Once more just before the light goes out: step_run and the render may have taken long too.
    read_bus();
    update_gate();
    show_frame();
  }
  maybe_check();
  // After show_frame: a flip that completed lets the newest frame (black, if the gate
  // just closed) go to the screen at the next vblank.
  if (p.readable(i_disp)) {
    std::string e;
    if (!display_->on_readable(&e)) set_error("display: " + e);
  }
  if (p.readable(i_status)) {
    LoopFds::drain(fds_.status_fd());
    publish_status();
  } else if (status_dirty_ && mono_us() - last_status_mono_us_ >= 50000) {
    publish_status();
  }
  if (p.readable(i_wd)) {
    LoopFds::drain(fds_.watchdog_fd());
    sd_notify(0, "WATCHDOG=1");
  }
  return true;
}

void Daemon::on_signals() {
  for (const uint32_t sig : fds_.read_signals()) {
    if (sig == SIGHUP) {
      logf(SD_NOTICE, "SIGHUP ignored: restart the service to reload the configuration");
    } else {
      logf(SD_NOTICE, "signal %u: shutting down", sig);
      stop_ = true;
    }
  }
}

void Daemon::serve_devices(bool gpio_readable, bool camera_readable) {
  std::string e, ce;
  if (gpio_readable && !gpio_->on_readable(&e)) set_error(e);
  if (camera_readable && !camera_->on_readable(&ce)) set_error(ce);
  // camera_->latest() is there for the closed-loop check; say once that frames arrive.
  if (!camera_seen_ && camera_->latest()) {
    camera_seen_ = true;
    const CameraFrame& f = *camera_->latest();
    logf(SD_INFO, "camera %s: first frame %dx%d%s", camera_->name(), f.width, f.height,
         f.has_intrinsics ? "" : " (no intrinsics: not calibrated)");
  }
}

void Daemon::shut_down() {
  // Dark first, then tell systemd and the bus.
  shutting_down_ = true;
  update_gate();
  show_frame();
  sd_notify(0, "STOPPING=1");
  // A job still running finishes (alignment is bounded by the map cap); its result is dropped.
  if (worker_.wait_idle()) job_ = Job::kNone;
  end_run(bimproj::run_summary_t::OUTCOME_STOPPED, "daemon shutting down");
  set_state(resting_state(), "shutting down");
  publish_status();
  logf(SD_INFO, "stopped");
}

}  // namespace bimprojd

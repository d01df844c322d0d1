// SPDX-License-Identifier: Apache-2.0
#include "daemon.hpp"

#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <systemd/sd-daemon.h>
#include <time.h>
#include <unistd.h>

#include <bimproj/alignment_t.hpp>
#include <bimproj/channels.hpp>
#include <bimproj/command_ack_t.hpp>
#include <bimproj/command_t.hpp>
#include <bimproj/layout_check_t.hpp>
#include <bimproj/lidar_scan_t.hpp>
#include <bimproj/nav_goal_t.hpp>
#include <bimproj/odometry_t.hpp>
#include <bimproj/relocalization_t.hpp>
#include <bimproj/run_summary_t.hpp>
#include <bimproj/site_map_t.hpp>
#include <bimproj/status_t.hpp>
#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <iterator>

#include "coverage.hpp"
#include "zone.hpp"
#include "validate.hpp"

namespace bimprojd {
namespace {

// The daemon's verdicts go on the wire as they are: each must equal its LCM constant (and, through
// localizer.hpp, the header's enum; tests/python/test_abi_drift.py checks the .lcm files against it).
using AlignMsg = bimproj::alignment_t;
using RelocMsg = bimproj::relocalization_t;
static_assert(AlignMsg::OUTCOME_ALIGNED == kAlignOk && AlignMsg::OUTCOME_AMBIGUOUS == kAlignAmbiguous &&
              AlignMsg::OUTCOME_REFUSED == kAlignRefused && AlignMsg::OUTCOME_INSUFFICIENT == kAlignInsufficient &&
              AlignMsg::OUTCOME_FAILED == kAlignFailed, "AlignOutcome drifted from alignment_t.OUTCOME_*");
static_assert(RelocMsg::OUTCOME_OK == kRelocOk && RelocMsg::OUTCOME_DEGENERATE == kRelocDegenerate &&
              RelocMsg::OUTCOME_POOR_FIT == kRelocPoorFit && RelocMsg::OUTCOME_NO_DATA == kRelocNoData &&
              RelocMsg::OUTCOME_FAILED == kRelocFailed, "RelocOutcome drifted from relocalization_t.OUTCOME_*");
static_assert(bimproj::status_t::STATE_IDLE == static_cast<int>(State::kIdle) &&
              bimproj::status_t::STATE_MAPPING == static_cast<int>(State::kMapping) &&
              bimproj::status_t::STATE_ALIGNED == static_cast<int>(State::kAligned) &&
              bimproj::status_t::STATE_NAVIGATING == static_cast<int>(State::kNavigating) &&
              bimproj::status_t::STATE_RELOCALIZING == static_cast<int>(State::kRelocalizing) &&
              bimproj::status_t::STATE_PROJECTING == static_cast<int>(State::kProjecting) &&
              bimproj::status_t::STATE_FAULT == static_cast<int>(State::kFault), "State drifted from status_t.STATE_*");

// Odometry kept for deskewing static-scan sweeps [us]: longer than reloc.sweeps sweeps take.
constexpr int64_t kOdomHistoryUs = 3000000;

// One line per event on stderr with a syslog level prefix that journald understands.
void logf(const char* level, const char* fmt, ...) __attribute__((format(printf, 2, 3)));
void logf(const char* level, const char* fmt, ...) {
  char msg[1024];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  // Log lines carry text from the bus (verbs, key ids, goal and site ids): a newline there would
  // start a new journal line with a priority prefix of the sender's choosing ("\n<0>..."), so
  // every control byte is written as \xNN and one call is always exactly one line.
  std::string out;
  out.reserve(std::strlen(msg) + 16);
  for (const char* p = msg; *p; ++p) {
    const unsigned char ch = static_cast<unsigned char>(*p);
    if (ch < 0x20 || ch == 0x7f) {
      char esc[5];
      std::snprintf(esc, sizeof esc, "\\x%02x", ch);
      out += esc;
    } else {
      out += static_cast<char>(ch);
    }
  }
  std::fprintf(stderr, "%sbimprojd: %s\n", level, out.c_str());
}

int64_t mono_us() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}
int64_t wall_us() {
  timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return int64_t(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

int make_timer(double period_s) {
  const int fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
  if (fd < 0) return -1;
  itimerspec its{};
  const int64_t ns = static_cast<int64_t>(period_s * 1e9);
  its.it_interval.tv_sec = ns / 1000000000;
  its.it_interval.tv_nsec = ns % 1000000000;
  its.it_value = its.it_interval;
  timerfd_settime(fd, 0, &its, nullptr);
  return fd;
}

void drain(int fd) {
  uint64_t n;
  while (::read(fd, &n, sizeof n) > 0) {
  }
}

double yaw_of(const double T[16]) { return std::atan2(T[4], T[0]); }
// Body pitch of R = Rz(yaw) · Ry(pitch) · (small roll): -R[2][0] = sin(pitch), about base y,
// positive = nose down; meaningful in a gravity-aligned parent (map, bim).
double pitch_of(const double T[16]) { return std::asin(std::clamp(-T[8], -1.0, 1.0)); }
double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// The paper's Table 1, which ALIGNMENT and RELOCALIZATION carry under the same field names.
template <class Result, class Msg>
void copy_table1(const Result& r, Msg* m) {
  m->planes_detected = r.planes_detected;
  m->planes_matched = r.planes_matched;
  m->matched_ratio = r.matched_ratio;
  m->distance_mean = r.distance_mean;
  m->distance_rmse = r.distance_rmse;
  m->distance_max = r.distance_max;
  m->normal_error_mean = r.normal_mean;
  m->normal_error_rmse = r.normal_rmse;
  m->normal_error_max = r.normal_max;
}

std::vector<bimproj::map_plane_t> wire_planes(const std::vector<MapPlane>& planes);
std::vector<bimproj::plane_match_t> wire_matches(const std::vector<PlaneMatch>& matches);

void to_pose(const double T[16], bimproj::pose3d_t* p) {
  if (bimproj_transform_to_quaternion(T, p->position, p->orientation) != BIMPROJ_OK) {
    p->position[0] = p->position[1] = p->position[2] = 0;
    p->orientation[0] = 1, p->orientation[1] = p->orientation[2] = p->orientation[3] = 0;
  }
}

void identity(double T[16]) { bimproj_transform_identity(T); }

}  // namespace

const char* state_name(State s) {
  switch (s) {
    case State::kIdle: return "IDLE";
    case State::kMapping: return "MAPPING";
    case State::kAligned: return "ALIGNED";
    case State::kNavigating: return "NAVIGATING";
    case State::kRelocalizing: return "RELOCALIZING";
    case State::kProjecting: return "PROJECTING";
    case State::kFault: return "FAULT";
  }
  return "?";
}

Daemon::Daemon(const Config& config, std::unique_ptr<Localizer> localizer)
    : cfg_(config),
      ch_(bimproj::channels::for_robot(config.lcm_robot_id)),
      limits_(limits_from_config(config)),
      loc_(std::move(localizer)),
      gate_(GateSettings{config.pose_max_age_s, config.odometry_timeout_s}),
      store_(config.state_dir),
      explorer_(config.explore),
      disamb_(limits_for_range(config.disambiguate, config.map_max_range_m), config.explore) {
  identity(T_map_base_);
  identity(T_bim_map_);
  identity(static_scan_.T_map_base);
  const double xyz[3] = {cfg_.T_base_projector_xyzrpy[0], cfg_.T_base_projector_xyzrpy[1], cfg_.T_base_projector_xyzrpy[2]};
  const double rpy[3] = {cfg_.T_base_projector_xyzrpy[3], cfg_.T_base_projector_xyzrpy[4], cfg_.T_base_projector_xyzrpy[5]};
  bimproj_transform_from_xyz_rpy(xyz, rpy, T_base_projector_);
  const auto& l = cfg_.T_base_lidar_xyzrpy;
  const double lxyz[3] = {l[0], l[1], l[2]}, lrpy[3] = {l[3], l[4], l[5]};
  bimproj_transform_from_xyz_rpy(lxyz, lrpy, T_base_lidar_);
}

Daemon::~Daemon() {
  for (int fd : {signal_fd_, status_fd_, frame_fd_, watchdog_fd_})
    if (fd >= 0) ::close(fd);
  bimproj_site_map_free(site_map_);
}

bool Daemon::start(const std::string& key_file, std::string* error) {
  if (!keys_.load(key_file, error)) return false;
  auth_ = std::make_unique<CommandAuthenticator>(&keys_, cfg_.replay_window_s, 65536, cfg_.lcm_robot_id);
  // GPIO first: the outputs are requested dark, before anything could light them.
  gpio_ = make_gpio(cfg_, error);
  if (!gpio_) return false;
  lcm_ = std::make_unique<lcm::LCM>(cfg_.lcm_url);
  if (!lcm_->good()) { *error = "cannot open LCM at " + cfg_.lcm_url; return false; }
  // After LCM: camera.backend = lcm subscribes CAMERA_FRAME on it.
  camera_ = make_camera(cfg_, lcm_.get(), [this](const std::string& ch, const std::string& why) { reject(ch, why); }, error);
  if (!camera_) return false;
  display_ = make_display(cfg_, lcm_.get(), error);
  if (!display_) return false;
  // The renderer at start, not at the first stand: a machine without EGL is a deployment
  // error to report now, not a projector that silently never lights.
  renderer_ = std::make_unique<LayoutRenderer>();
  if (!renderer_->open(cfg_, error)) { *error = "display: " + *error; return false; }
  if (cfg_.camera != "none") {
    check_ = std::make_unique<FrameCheck>();
    if (!check_->open(cfg_.check_max_error_mm, cfg_.check_search_px, cfg_.check_refine_max_mm, cfg_.check_refine_max_deg,
                      error))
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

  sigset_t mask;
  sigemptyset(&mask);
  sigaddset(&mask, SIGTERM);
  sigaddset(&mask, SIGINT);
  sigaddset(&mask, SIGHUP);
  sigprocmask(SIG_BLOCK, &mask, nullptr);
  signal(SIGPIPE, SIG_IGN);
  signal_fd_ = signalfd(-1, &mask, SFD_NONBLOCK | SFD_CLOEXEC);
  status_fd_ = make_timer(cfg_.status_period_s);
  frame_fd_ = make_timer(1.0 / cfg_.display_frame_rate_hz);
  uint64_t wd_usec = 0;
  if (sd_watchdog_enabled(0, &wd_usec) > 0 && wd_usec > 0) watchdog_fd_ = make_timer(wd_usec * 1e-6 / 3);
  if (signal_fd_ < 0 || status_fd_ < 0 || frame_fd_ < 0 || (wd_usec > 0 && watchdog_fd_ < 0)) {
    *error = std::string("cannot create signal/timer fds: ") + std::strerror(errno);
    return false;
  }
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
  if (!gpio_->set_outputs(false, false, &ge)) { *error = ge; return false; }
  logf(SD_INFO, "started: lcm %s%s%s, display %s (%lldx%lld, renderer %s), gpio %s, camera %s, localizer %s, %zu key(s), state %s",
       cfg_.lcm_url.c_str(), ch_.robot_id.empty() ? "" : ", robot ", ch_.robot_id.c_str(), display_->name(), (long long)cfg_.display_width, (long long)cfg_.display_height,
       renderer_->gl_renderer(), gpio_->name(), camera_->name(), loc_->name(), keys_.size(), state_name(state_));
  if (!check_)
    logf(SD_NOTICE, "camera.backend none: lit frames are not checked by camera (STATUS.check_worst_error_mm stays -1)");
  else
    logf(SD_INFO, "camera check of lit frames: limit %.2f mm per outline, failed items %s", cfg_.check_max_error_mm,
         cfg_.check_blank_failed ? "blanked" : "only reported");
  return true;
}

// ------------------------------------------------------------------------- loop ---

int Daemon::run() {
  sd_notify(0, "READY=1");
  show_frame();
  publish_status();
  while (!stop_) {
    pollfd fds[16];  // every fd below (9 at most) with room: an fd added later must not overrun it
    int n = 0;
    const int i_lcm = n;
    fds[n++] = {lcm_->getFileno(), POLLIN, 0};
    const int i_sig = n;
    fds[n++] = {signal_fd_, POLLIN, 0};
    const int i_status = n;
    fds[n++] = {status_fd_, POLLIN, 0};
    const int i_frame = n;
    fds[n++] = {frame_fd_, POLLIN, 0};
    const int i_job = n;
    fds[n++] = {worker_.fd(), POLLIN, 0};
    int i_wd = -1, i_gpio = -1, i_cam = -1, i_disp = -1;
    if (watchdog_fd_ >= 0) { i_wd = n; fds[n++] = {watchdog_fd_, POLLIN, 0}; }
    if (gpio_->fd() >= 0) { i_gpio = n; fds[n++] = {gpio_->fd(), POLLIN, 0}; }
    if (camera_->fd() >= 0) { i_cam = n; fds[n++] = {camera_->fd(), POLLIN, 0}; }
    if (display_->fd() >= 0) { i_disp = n; fds[n++] = {display_->fd(), POLLIN, 0}; }
    // Queued input is handled without sleeping; a pending on-change STATUS is rate limited to
    // 20 Hz; otherwise sleep until an fd.
    const int timeout_ms = !inbox_.empty() ? 0 : status_dirty_ ? 50 : -1;
    const int r = ::poll(fds, static_cast<nfds_t>(n), timeout_ms);
    if (r < 0) {
      if (errno == EINTR) continue;
      logf(SD_ERR, "poll failed: %s", std::strerror(errno));
      break;
    }
    if (fds[i_sig].revents & POLLIN) {
      signalfd_siginfo si;
      while (::read(signal_fd_, &si, sizeof si) == static_cast<ssize_t>(sizeof si)) {
        if (si.ssi_signo == SIGHUP) {
          logf(SD_NOTICE, "SIGHUP ignored: restart the service to reload the configuration");
        } else {
          logf(SD_NOTICE, "signal %u: shutting down", si.ssi_signo);
          stop_ = true;
        }
      }
    }
    if (fds[i_lcm].revents & POLLIN) {
      // Handle what is queued without blocking; one poll wake-up may carry many messages.
      for (int k = 0; k < 256 && lcm_->handleTimeout(0) > 0; ++k) {
      }
    }
    handle_inputs();
    if (fds[i_job].revents & POLLIN) on_job_done();
    if (i_gpio >= 0 && (fds[i_gpio].revents & POLLIN)) {
      std::string e;
      if (!gpio_->on_readable(&e)) set_error(e);
    }
    if (i_cam >= 0 && (fds[i_cam].revents & POLLIN)) {
      std::string e;
      if (!camera_->on_readable(&e)) set_error(e);
    }
    // camera_->latest() is there for the closed-loop check; say once that frames arrive.
    if (!camera_seen_ && camera_->latest()) {
      camera_seen_ = true;
      const CameraFrame& f = *camera_->latest();
      logf(SD_INFO, "camera %s: first frame %dx%d%s", camera_->name(), f.width, f.height,
           f.has_intrinsics ? "" : " (no intrinsics: not calibrated)");
    }
    // The gate is re-evaluated on every iteration, whatever woke us.
    update_gate();
    step_run();
    if (fds[i_frame].revents & POLLIN) {
      drain(frame_fd_);
      show_frame();
    }
    maybe_check();
    // After show_frame: a flip that completed lets the newest frame (black, if the gate
    // just closed) go to the screen at the next vblank.
    if (i_disp >= 0 && (fds[i_disp].revents & POLLIN)) {
      std::string e;
      if (!display_->on_readable(&e)) set_error("display: " + e);
    }
    const int64_t now = mono_us();
    if (fds[i_status].revents & POLLIN) {
      drain(status_fd_);
      publish_status();
    } else if (status_dirty_ && now - last_status_mono_us_ >= 50000) {
      publish_status();
    }
    if (i_wd >= 0 && (fds[i_wd].revents & POLLIN)) {
      drain(watchdog_fd_);
      sd_notify(0, "WATCHDOG=1");
    }
  }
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
  return 0;
}

// --------------------------------------------------------------------- inputs ---

void Daemon::reject(const std::string& channel, const std::string& why) {
  ++msgs_rejected_;
  set_error(channel + ": " + why);
  log_rejection("rejected " + channel + ": " + why);
}

// Every rejection of bus input (bad messages, unusable scans, commands failing authentication)
// logs through here: at most one line per second, so a flood cannot fill the journal, and the
// line says how many were not logged since.
void Daemon::log_rejection(const std::string& what) {
  const int64_t now = mono_us();
  if (now - rejects_logged_mono_us_ >= 1000000) {
    logf(SD_WARNING, "%s (%lld more rejections since the last report)", what.c_str(),
         static_cast<long long>(rejects_unlogged_));
    rejects_logged_mono_us_ = now;
    rejects_unlogged_ = 0;
  } else {
    ++rejects_unlogged_;
  }
}

void Daemon::enqueue(const lcm::ReceiveBuffer* rb, const std::string& channel) {
  Input kind = Input::kCommand;
  if (channel == ch_.LIDAR_SCAN) kind = Input::kScan;
  else if (channel == ch_.ODOMETRY) kind = Input::kOdometry;
  else if (channel == ch_.SITE_MAP) kind = Input::kSiteMap;
  else if (channel == ch_.PLAN) kind = Input::kPlan;
  InputQueue::Item shed;
  if (inbox_.push(kind, rb->data, rb->data_size, &shed)) count_shed_scan(&shed.bytes, "input.max_queued_scans");
}

void Daemon::handle_inputs() {
  InputQueue::Item it;
  while (inbox_.pop(&it)) {
    lcm::ReceiveBuffer rb{it.bytes.data(), static_cast<uint32_t>(it.bytes.size()), 0};
    switch (it.kind) {
      case Input::kScan:
        on_lidar(&rb, ch_.LIDAR_SCAN);
        // One sweep per loop iteration: the loop takes what LCM received meanwhile (and the gate,
        // STATUS and frames have their turn) before the next, and sheds by the rule if behind.
        return;
      case Input::kOdometry: on_odometry(&rb, ch_.ODOMETRY); break;
      case Input::kSiteMap: on_site_map(&rb, ch_.SITE_MAP); break;
      case Input::kPlan: on_plan(&rb, ch_.PLAN); break;
      case Input::kCommand: on_command(&rb, ch_.COMMAND); break;
    }
  }
}

// A sweep shed by a load rule: received, and dropped here on purpose (STATUS.scans_shed, also
// in msgs_dropped as status_t.lcm has it). `bytes` is the undecoded message when the inbox shed
// it (its seq, if it has one, is then no gap in the sensor's sequence), null when it was decoded.
void Daemon::count_shed_scan(const std::vector<uint8_t>* bytes, const char* rule) {
  ++scans_shed_;
  ++msgs_dropped_;
  if (bytes) {
    ++msgs_received_;  // on_lidar, which counts the others, never sees it
    int64_t seq = 0;
    if (peek_scan_seq(bytes->data(), bytes->size(), &seq)) {
      shed_seqs_.insert(seq);
      if (shed_seqs_.size() > 4096) shed_seqs_.erase(shed_seqs_.begin());  // bounded whatever the seqs say
    }
  }
  status_dirty_ = true;
  const int64_t now = mono_us();
  if (now - shed_logged_mono_us_ >= 5000000) {
    logf(SD_WARNING, "load: shedding the oldest LIDAR_SCAN sweeps (%s): %lld shed since the last report, %lld in all; "
         "commands and odometry are never shed", rule, static_cast<long long>(scans_shed_unlogged_ + 1),
         static_cast<long long>(scans_shed_));
    shed_logged_mono_us_ = now;
    scans_shed_unlogged_ = 0;
  } else {
    ++scans_shed_unlogged_;
  }
}

void Daemon::on_lidar(const lcm::ReceiveBuffer* rb, const std::string& channel) {
  ++msgs_received_;
  bimproj::lidar_scan_t m{};
  std::string why;
  if (!checked_decode(check_lidar_scan, rb->data, rb->data_size, limits_, &m, &why)) return reject(channel, why);
  std::vector<float> pts;
  std::vector<int32_t> toff;
  size_t dropped = 0;
  if (!finite_scan_points(m, &pts, &toff, &dropped, &why)) return reject(channel, why);
  points_dropped_ += static_cast<int64_t>(dropped);
  if (have_seq_) {
    if (m.seq == last_seq_) return reject(channel, "duplicate seq " + std::to_string(m.seq));
    // Gaps are drops; a backward or huge jump is a sensor restart, not a billion drops.
    const int64_t gap = m.seq > last_seq_ ? m.seq - last_seq_ - 1 : -1;
    if (gap >= 0 && gap <= 100000) {
      // The sweeps in the gap that the inbox shed were counted when it shed them.
      const auto own = std::distance(shed_seqs_.upper_bound(last_seq_), shed_seqs_.lower_bound(m.seq));
      msgs_dropped_ += gap - static_cast<int64_t>(own);
    } else {
      logf(SD_NOTICE, "lidar seq jumped from %lld to %lld: sensor restart?", (long long)last_seq_, (long long)m.seq);
      shed_seqs_.clear();
    }
  }
  shed_seqs_.erase(shed_seqs_.begin(), shed_seqs_.upper_bound(m.seq));
  have_seq_ = true;
  last_seq_ = m.seq;
  now_us_ = std::max(now_us_, m.utime);
  if (worker_.busy()) return defer_input(true, m.utime, &pts, &toff, nullptr);
  local_map_problem(loc_->add_scan(m.utime, pts.data(), pts.size() / 3, toff.empty() ? nullptr : toff.data()));
  if ((cfg_.explore.enable || cfg_.disambiguate.enable) && state_ == State::kMapping && have_odom_) {
    double T_map_lidar[16];
    bimproj_transform_compose(T_map_base_, T_base_lidar_, T_map_lidar);
    explorer_.set_scan(pts.data(), pts.size() / 3, T_map_lidar, T_map_base_);
  }
  maybe_auto_align();
  step_explore();
  step_disambiguate();
  if (!worker_.busy() && state_ == State::kRelocalizing && have_odom_ && stationary()) collect_static_sweep(m.utime, pts, toff);
}

void Daemon::on_odometry(const lcm::ReceiveBuffer* rb, const std::string& channel) {
  ++msgs_received_;
  bimproj::odometry_t m{};
  std::string why;
  if (!checked_decode(check_odometry, rb->data, rb->data_size, limits_, &m, &why)) return reject(channel, why);
  double T[16];
  if (!odometry_pose(m, T, &why)) return reject(channel, why);
  if (have_odom_ && m.utime <= odom_utime_) return reject(channel, "utime not increasing");
  have_odom_ = true;
  odom_utime_ = m.utime;
  odom_rx_mono_us_ = mono_us();
  std::copy(T, T + 16, T_map_base_);
  // A legged body sways while it stands: the static scan's points are deskewed with this.
  odom_hist_.emplace_back();
  odom_hist_.back().first = m.utime;
  std::copy(T, T + 16, odom_hist_.back().second.begin());
  while (odom_hist_.size() > 2 && odom_hist_.front().first < m.utime - kOdomHistoryUs) odom_hist_.pop_front();
  v_lin_ = std::sqrt(m.linear_velocity[0] * m.linear_velocity[0] + m.linear_velocity[1] * m.linear_velocity[1] +
                     m.linear_velocity[2] * m.linear_velocity[2]);
  v_ang_ = std::sqrt(m.angular_velocity[0] * m.angular_velocity[0] + m.angular_velocity[1] * m.angular_velocity[1] +
                     m.angular_velocity[2] * m.angular_velocity[2]);
  now_us_ = std::max(now_us_, m.utime);
  if (worker_.busy()) defer_input(false, m.utime, nullptr, nullptr, T);
  else local_map_problem(loc_->add_odometry(m.utime, T));
  step_motion();
}

void Daemon::on_site_map(const lcm::ReceiveBuffer* rb, const std::string& channel) {
  ++msgs_received_;
  if (worker_.busy()) {
    // The localizer is the job's: the newest site map is handled when it ends.
    if (rb->data_size <= static_cast<uint64_t>(cfg_.max_site_map_bytes)) {
      const auto* d = static_cast<const uint8_t*>(rb->data);
      deferred_site_map_.assign(d, d + rb->data_size);
    } else {
      reject(channel, "site map larger than input.max_site_map_bytes");
    }
    return;
  }
  bimproj::site_map_t m{};
  std::string why;
  if (!checked_decode(check_site_map, rb->data, rb->data_size, limits_, &m, &why)) return reject(channel, why);
  if (site_map_ && m.site_id == site_id_) return;  // a re-send of the map in use
  bimproj_site_map* map = nullptr;
  if (!build_site_map(m, &map, &why)) return reject(channel, why);
  if (aligned_ && m.site_id != site_id_) drop_alignment("site map changed from " + site_id_ + " to " + m.site_id);
  loc_->reset();
  loc_->set_site_map(map);
  if (cfg_.disambiguate.enable) {
    const std::string e = disamb_.set_site_map(map);
    if (!e.empty()) logf(SD_WARNING, "site map %s: disambiguation off: %s", m.site_id.c_str(), e.c_str());
  }
  bimproj_site_map_free(site_map_);
  site_map_ = map;
  site_id_ = m.site_id;
  have_frame_ = false;
  if (!renderer_->set_site_mesh(site_map_, &why)) {
    // Without the occluder a mark could land on the wrong wall around a corner: no frames.
    logf(SD_WARNING, "site map %s: %s; the projector stays dark", site_id_.c_str(), why.c_str());
    set_error("site map: " + why);
  }
  logf(SD_INFO, "site map %s from '%s': %d surfaces", site_id_.c_str(), m.source.c_str(), m.num_surfaces);
  if (state_ == State::kIdle) set_state(State::kMapping, "site map received");
  status_dirty_ = true;
}

void Daemon::on_plan(const lcm::ReceiveBuffer* rb, const std::string& channel) {
  ++msgs_received_;
  auto m = std::make_unique<bimproj::plan_t>();
  std::string why;
  if (!checked_decode(check_plan, rb->data, rb->data_size, limits_, m.get(), &why)) return reject(channel, why);
  if (!validate_plan(*m, &why)) return reject(channel, why);
  if (have_plan_ && m->plan_id == plan_.plan_id) return;
  // The run's goals are the old plan's: finish it with what it did rather than mix two plans.
  if (run_.active()) end_run(bimproj::run_summary_t::OUTCOME_ABORTED, "a new plan " + m->plan_id + " arrived");
  plan_ = std::move(*m);
  have_plan_ = true;
  items_tried_ = false;  // the goal's items come from the new plan
  have_frame_ = false;
  logf(SD_INFO, "plan %s for site %s: %d goals, %d items", plan_.plan_id.c_str(), plan_.site_id.c_str(), plan_.num_goals,
       plan_.num_items);
  if (have_pending_run_) {
    // The same plan id with other goals is not the plan the run was made from.
    bool same = pending_run_.plan_id() == plan_.plan_id && pending_run_.num_goals() == plan_.goals.size();
    for (size_t i = 0; same && i < plan_.goals.size(); ++i) same = pending_run_.goal(i).id == plan_.goals[i].id;
    if (same && state_ != State::kFault) {
      have_pending_run_ = false;
      run_ = std::move(pending_run_);
      pending_run_ = RunBook{};
      const std::string g = run_.interrupted_goal();
      run_.resume();
      run_phase_ = RunPhase::kAligning;
      auto_tried_ = false;
      logf(SD_NOTICE, "run %lld resumed after a restart (%d so far)%s%s", (long long)run_.run_id(), run_.restarts(),
           g.empty() ? "" : ": goal again: ", g.c_str());
      save_run();
    } else {
      resolve_pending_run(same ? "in FAULT when its plan arrived again (" + last_error_ + ")"
                               : "plan " + plan_.plan_id + " arrived instead of the interrupted run's plan " +
                                     pending_run_.plan_id());
    }
  }
  status_dirty_ = true;
}

void Daemon::resolve_pending_run(const std::string& why_not) {
  if (!have_pending_run_) return;
  have_pending_run_ = false;
  run_ = std::move(pending_run_);
  pending_run_ = RunBook{};
  run_.resume();  // the cut attempt is not counted in the summary either
  end_run(bimproj::run_summary_t::OUTCOME_ABORTED, "not resumed after a restart: " + why_not);
}

void Daemon::save_run() {
  std::string e;
  const bool ok = run_.active() ? store_.save_run(run_.serialize(), &e) : store_.remove_run(&e);
  if (!ok) logf(SD_WARNING, "run book: %s (a restart would not resume this run)", e.c_str());
}

void Daemon::on_command(const lcm::ReceiveBuffer* rb, const std::string& channel) {
  ++msgs_received_;
  bimproj::command_t m{};
  std::string why;
  if (!checked_decode(check_command, rb->data, rb->data_size, limits_, &m, &why)) return reject(channel, why);
  const AuthResult a = auth_->verify(m, wall_us(), &why);
  if (a != AuthResult::kOk) {
    ++cmds_rejected_auth_;
    set_error("command '" + m.verb.substr(0, 32) + "' rejected: " + why);
    log_rejection(last_error_);
    publish_ack(m, bimproj::command_ack_t::RESULT_REJECTED, why, 0);
    return;
  }
  handle_command(m);
}

// ------------------------------------------------------------------- commands ---

void Daemon::handle_command(const bimproj::command_t& c) {
  std::string why;
  bool ok = true;
  std::string goal = c.goal_id;
  if (goal.empty() && !c.args.empty() && c.args[0].find('=') == std::string::npos) goal = c.args[0];
  // During a run the daemon drives the robot: the manual steps would fight it. stop, blank and
  // reset end the run; next, status-like verbs and resend keep it going.
  const bool manual = c.verb == "align" || c.verb == "goto" || c.verb == "project" || c.verb == "relocalize";
  if (job_ == Job::kAlign && (manual || c.verb == "run")) {
    ok = false;
    why = "an alignment is running; try again when it has ended";
  } else if (run_.active() && manual) {
    ok = false;
    why = "run " + std::to_string(run_.run_id()) + " is in progress; send stop first";
  } else if (c.verb == "align") ok = cmd_align(c.args, &why);
  else if (c.verb == "goto") ok = cmd_goto(goal, &why);
  else if (c.verb == "project") ok = cmd_project(&why);
  else if (c.verb == "relocalize") ok = cmd_relocalize(&why);
  else if (c.verb == "run") ok = cmd_run(c.nonce, &why);
  else if (c.verb == "next") ok = cmd_next(&why);
  else if (c.verb == "reset") cmd_reset();
  else if (c.verb == "stop") {
    resolve_pending_run("stop command");
    if (run_.active()) end_run(bimproj::run_summary_t::OUTCOME_STOPPED, "stop command");
    cmd_stop();
  } else if (c.verb == "blank") {
    if (run_.active()) end_run(bimproj::run_summary_t::OUTCOME_STOPPED, "blank command");
    if (state_ == State::kProjecting || state_ == State::kRelocalizing) set_state(resting_state(), "blank command");
  } else if (c.verb == "resend") {
    if (state_ == State::kNavigating) publish_nav_goal(false);
    status_dirty_ = true;
  } else {
    ok = false;
    why = "unknown verb";
  }
  if (ok && c.verb == "align" && job_ == Job::kAlign) {
    // Answered when the alignment ends (finish_alignment), with its outcome.
    job_cmd_ = c;
    job_cmd_pending_ = true;
    status_dirty_ = true;
    return;
  }
  if (!ok) {
    set_error("command '" + c.verb.substr(0, 32) + (goal.empty() ? "" : " " + goal) + "' refused: " + why);
    logf(SD_WARNING, "%s", last_error_.c_str());
  } else {
    logf(SD_INFO, "command '%s%s%s' (key %s) accepted; state %s", c.verb.c_str(), goal.empty() ? "" : " ", goal.c_str(),
         c.key_id.c_str(), state_name(state_));
  }
  publish_ack(c, ok ? bimproj::command_ack_t::RESULT_ACCEPTED : bimproj::command_ack_t::RESULT_REFUSED, why,
              ok && c.verb == "run" ? run_.run_id() : 0);
  status_dirty_ = true;
}

void Daemon::publish_ack(const bimproj::command_t& c, int8_t result, const std::string& reason, int64_t run_id) {
  bimproj::command_ack_t a{};
  a.utime = now_us_;
  a.nonce = c.nonce;
  a.verb = c.verb.substr(0, 64);
  a.goal_id = c.goal_id.substr(0, 256);
  a.result = result;
  a.reason = reason.substr(0, 1000);
  a.state_name = state_name(state_);
  a.run_id = run_id;
  lcm_->publish(ch_.COMMAND_ACK, &a);
}

bool Daemon::cmd_align(const std::vector<std::string>& args, std::string* why) {
  AlignHint hint;
  if (!parse_align_hint(args, &hint, why)) return false;
  explorer_.rearm();  // an operator asking to align may let the robot explore again
  disamb_.rearm();
  if (!site_map_) { *why = "no site map received yet"; return false; }
  if (state_ == State::kNavigating || state_ == State::kRelocalizing || state_ == State::kProjecting) {
    *why = std::string("busy in ") + state_name(state_) + "; send stop first";
    return false;
  }
  if (worker_.busy()) { *why = job_ == Job::kCheck ? "a camera check is running" : "a re-localisation is running"; return false; }
  // The hint replaces any earlier one (an `align` without near= drops it) and stays for the
  // automatic attempts that follow, until an alignment is accepted.
  const AlignHint before = hint_;
  hint_ = hint;
  if (!start_alignment(bimproj::alignment_t::TRIGGER_COMMAND, why)) {
    hint_ = before;
    return false;
  }
  return true;
}

bool Daemon::start_alignment(int8_t trigger, std::string* why) {
  AlignZone zone;
  const bimproj::plan_t* plan = have_plan_ && plan_.site_id == site_id_ ? &plan_ : nullptr;
  if (!build_align_zone(cfg_.align_zone == "plan", plan, hint_, cfg_.align_hint_yaw_tolerance_rad, have_odom_, T_map_base_,
                        &zone, why))
    return false;
  loc_->set_zone(zone);
  job_zone_text_ = zone.text;
  job_ = Job::kAlign;
  job_trigger_ = trigger;
  job_start_us_ = now_us_;
  worker_.submit([this] {
    const int64_t t0 = mono_us();
    job_align_ = loc_->align();
    job_s_ = (mono_us() - t0) * 1e-6;
  });
  return true;
}

void Daemon::finish_alignment() {
  AlignmentResult r = std::move(job_align_);
  job_align_ = AlignmentResult{};
  const int8_t trigger = job_trigger_;
  ++align_attempts_;
  // Belt and braces: only a rigid transform is ever claimed.
  if (r.ok && bimproj_transform_validate(r.T_bim_map, 1e-6) != BIMPROJ_OK) {
    r.ok = false;
    r.outcome = kAlignFailed;
    r.message = "alignment returned a non-rigid T_bim_map";
  }
  const double took = job_s_;
  // The attempt saw the map as of its start: its coverage is the newest check.
  coverage_ = r.coverage;
  coverage_us_ = job_start_us_;
  disambiguate_verdict(&r);  // may hold back a claim the map cannot support (disambiguate.enable only)
  publish_alignment(r, trigger, r.ok);
  const char* how = trigger == bimproj::alignment_t::TRIGGER_AUTO ? "automatic alignment" : "alignment";
  const std::string zone = job_zone_text_.empty() ? "whole site" : job_zone_text_ + ", " + std::to_string(r.zone_discarded) + " hypotheses outside";
  if (r.ok) {
    accept_alignment(r.T_bim_map, r.score, r.runner_up, r.planes_detected, r.planes_matched, AlignmentSource::kAligned);
    hint_ = AlignHint{};  // served its purpose; a later `align` starts from the plan's zone again
    logf(SD_INFO, "%s #%lld: %d of %d planes matched, distance mean %.3f m, runner-up %.2f, %zu map points, %.3f s (%s)",
         how, (long long)align_attempts_, r.planes_matched, r.planes_detected, r.distance_mean, r.runner_up,
         (size_t)r.map_points, took, zone.c_str());
  } else {
    logf(SD_NOTICE, "%s #%lld %s: %s (%zu map points, %.3f s; %s; coverage %s)", how, (long long)align_attempts_,
         align_outcome_name(r.outcome), r.message.c_str(), (size_t)r.map_points, took, zone.c_str(),
         coverage_summary(r.coverage, cfg_).c_str());
    if (trigger == bimproj::alignment_t::TRIGGER_AUTO)
      set_error(std::string("automatic alignment ") + align_outcome_name(r.outcome) + ": " + r.message);
  }
  if (job_cmd_pending_) {
    job_cmd_pending_ = false;
    if (r.ok) {
      logf(SD_INFO, "command 'align' (key %s) accepted; state %s", job_cmd_.key_id.c_str(), state_name(state_));
      publish_ack(job_cmd_, bimproj::command_ack_t::RESULT_ACCEPTED, "", 0);
    } else {
      std::string why = std::string("alignment ") + align_outcome_name(r.outcome) + ": " + r.message;
      if (aligned_) why += " (the previous alignment is kept)";
      set_error("command 'align' refused: " + why);
      logf(SD_WARNING, "%s", last_error_.c_str());
      publish_ack(job_cmd_, bimproj::command_ack_t::RESULT_REFUSED, why, 0);
    }
  }
  status_dirty_ = true;
}

void Daemon::defer_input(bool scan, int64_t utime, const std::vector<float>* pts, const std::vector<int32_t>* toff,
                         const double T[16]) {
  // Bounded: beyond ~10 s of sweeps the oldest go (counted as dropped), as a full socket would.
  constexpr int64_t kMaxDeferredScans = 100;
  Deferred d{scan, utime, {}, {}, {}};
  if (scan) {
    d.pts = *pts;
    d.toff = *toff;
    if (++deferred_scans_ > kMaxDeferredScans) {
      for (auto it = deferred_.begin(); it != deferred_.end(); ++it)
        if (it->scan) {
          deferred_.erase(it);
          --deferred_scans_;
          count_shed_scan(nullptr, "more than 100 sweeps waiting for the worker");
          break;
        }
    }
  } else {
    std::copy(T, T + 16, d.T.begin());
  }
  deferred_.push_back(std::move(d));
}

void Daemon::on_job_done() {
  if (!worker_.collect()) return;
  const Job j = job_;
  job_ = Job::kNone;
  // The inputs that waited go to the localizer first, in their order; the result then takes
  // effect on the state machine.
  while (!deferred_.empty()) {
    Deferred& d = deferred_.front();
    if (d.scan) local_map_problem(loc_->add_scan(d.utime, d.pts.data(), d.pts.size() / 3, d.toff.empty() ? nullptr : d.toff.data()));
    else local_map_problem(loc_->add_odometry(d.utime, d.T.data()));
    deferred_.pop_front();
  }
  deferred_scans_ = 0;
  if (j == Job::kAlign) finish_alignment();
  else if (j == Job::kReloc) finish_relocalize();
  else if (j == Job::kCheck) finish_check();
  if (!deferred_site_map_.empty() && !worker_.busy()) {
    std::vector<uint8_t> bytes;
    bytes.swap(deferred_site_map_);
    lcm::ReceiveBuffer rb{bytes.data(), static_cast<uint32_t>(bytes.size()), 0};
    --msgs_received_;  // counted when it arrived
    on_site_map(&rb, ch_.SITE_MAP);
  }
  status_dirty_ = true;
}

// DESIGN.md §4.3 "automatically when the map covers enough of the site map": in MAPPING
// only, at most once per align.auto_retry_s of message time (segmenting costs O(map)).
// Issue 12 item 2: once the coverage rule has been lacking for explore.wait_s in MAPPING, the
// robot turns in place, then steps into seen free space (explore.hpp), each goal a NAV_GOAL; it
// ends as soon as the rule holds (an attempt is possible), on an alignment, a state change or
// COMMAND stop. The state stays MAPPING throughout, so the projector gate keeps it dark.
void Daemon::step_explore() {
  if (!cfg_.explore.enable) return;
  const bool mapping = state_ == State::kMapping && !aligned_ && site_map_ && have_odom_;
  if (!mapping || coverage_.ready) {
    if (explorer_.active()) end_explore(coverage_.ready ? "the coverage rule holds" : std::string("state ") + state_name(state_));
    if (!mapping || aligned_) lacking_since_us_ = 0;
    if (aligned_ && (explorer_.turns() || explorer_.moves())) explorer_.reset();
    return;
  }
  if (lacking_since_us_ == 0 || static_cast<double>(now_us_ - lacking_since_us_) < cfg_.explore.wait_s * 1e6) return;
  Explorer::Goal g;
  std::string note;
  const bool was_done = explorer_.done();
  if (explorer_.step(now_us_, T_map_base_, stationary(), &g, &note)) {
    bimproj::nav_goal_t m{};
    m.utime = now_us_;
    m.goal_id = g.id;
    double T[16];
    const double xyz[3] = {g.x, g.y, T_map_base_[11]}, rpy[3] = {0, 0, g.yaw};
    bimproj_transform_from_xyz_rpy(xyz, rpy, T);
    to_pose(T, &m.pose);
    m.position_tolerance = cfg_.nav_position_tolerance_m;
    m.yaw_tolerance = cfg_.nav_yaw_tolerance_rad;
    lcm_->publish(ch_.NAV_GOAL, &m);
    logf(SD_INFO, "exploring (%s): NAV_GOAL %s %s to map (%.2f, %.2f) yaw %.2f", coverage_.why.c_str(), g.id.c_str(),
         g.turn ? "turn in place" : "move", g.x, g.y, g.yaw);
  } else if (!note.empty() && (!was_done || !explorer_.done())) {
    logf(SD_NOTICE, "exploring: %s", note.c_str());
    if (explorer_.done()) set_error("exploration ended without enough coverage: " + note);
  }
}

void Daemon::end_explore(const std::string& why) {
  if (!explorer_.active()) return;
  bimproj::nav_goal_t m{};
  m.utime = now_us_;
  m.cancel = 1;
  to_pose(T_map_base_, &m.pose);
  lcm_->publish(ch_.NAV_GOAL, &m);
  logf(SD_INFO, "exploring ends (%s): NAV_GOAL %s cancelled after %d turns, %d moves", why.c_str(),
       explorer_.goal().id.c_str(), explorer_.turns(), explorer_.moves());
  explorer_.stop();
  if (why != "stop command") explorer_.rearm();
}

// Issue 12 point 4 (disambiguate.hpp): after an ambiguous attempt in MAPPING, drive to the
// viewpoint (in seen free space, within explore.* limits) where the hypotheses predict different
// observations, map there for disambiguate.settle_s, attempt again; the aligner's verified
// evidence decides. No distinguishing viewpoint, or disambiguate.max_moves used: stay ambiguous
// and say which hypotheses remain (log and STATUS last_error). The state stays MAPPING, so the
// projector gate keeps it dark; COMMAND stop ends it until `align` or `reset`.
void Daemon::step_disambiguate() {
  if (!cfg_.disambiguate.enable) return;
  if (state_ != State::kMapping || aligned_ || !site_map_ || !have_odom_) {
    end_disambiguate(aligned_ ? "aligned" : std::string("state ") + state_name(state_));
    if (aligned_) disamb_.reset();
    return;
  }
  double T_map_lidar[16], sx = 0, sy = 0;
  bimproj_transform_compose(T_map_base_, T_base_lidar_, T_map_lidar);
  const bool have_scan = explorer_.scan_at(&sx, &sy);
  Explorer::Goal g;
  std::string note;
  switch (disamb_.step(now_us_, T_map_base_, stationary(), explorer_.free_range(), have_scan, sx, sy, T_map_lidar[11], &g,
                       &note)) {
    case Disambiguator::Action::kNone:
      if (!note.empty()) logf(SD_NOTICE, "disambiguating: %s", note.c_str());
      return;
    case Disambiguator::Action::kGoal: {
      bimproj::nav_goal_t m{};
      m.utime = now_us_;
      m.goal_id = g.id;
      double T[16];
      const double xyz[3] = {g.x, g.y, T_map_base_[11]}, rpy[3] = {0, 0, g.yaw};
      bimproj_transform_from_xyz_rpy(xyz, rpy, T);
      to_pose(T, &m.pose);
      m.position_tolerance = cfg_.nav_position_tolerance_m;
      m.yaw_tolerance = cfg_.nav_yaw_tolerance_rad;
      lcm_->publish(ch_.NAV_GOAL, &m);
      logf(SD_INFO, "disambiguating %zu hypotheses: NAV_GOAL %s to map (%.2f, %.2f) yaw %.2f, where they differ (%s)",
           disamb_.hypotheses().size(), g.id.c_str(), g.x, g.y, g.yaw, note.c_str());
      return;
    }
    case Disambiguator::Action::kAttempt: {
      // The attempt must see the map made at the viewpoint: one already running started before.
      if (worker_.busy()) return disamb_.defer_attempt();
      std::string why;
      if (!start_alignment(bimproj::alignment_t::TRIGGER_AUTO, &why)) {
        logf(SD_WARNING, "disambiguating: attempt not started: %s", why.c_str());
        disamb_.defer_attempt();
      }
      return;
    }
    case Disambiguator::Action::kGaveUp: {
      const auto region = [this](double x, double y, double base_z) -> std::string {
        if (!have_plan_ || plan_.site_id != site_id_) return "";
        for (const auto& z : plan_.zone) {
          // On the region's floor, as libcore's zone test counts it (zone_floor_tolerance 0.5 m).
          if (std::fabs(base_z - z.floor_z) > 0.5) continue;
          std::vector<double> xy;
          for (const auto& v : z.xy) xy.insert(xy.end(), {v[0], v[1]});
          if (in_polygon(xy, x, y)) return z.name.empty() ? z.guid : z.name;
        }
        return "outside the plan's spaces";
      };
      const std::string which = describe_hypotheses(disamb_.hypotheses(), T_map_base_, region);
      logf(SD_WARNING, "disambiguation ends, still ambiguous (%s): %zu hypotheses remain: %s", note.c_str(),
           disamb_.hypotheses().size(), which.c_str());
      set_error("ambiguous: " + which);
      return;
    }
  }
}

void Daemon::disambiguate_verdict(AlignmentResult* rp) {
  if (!cfg_.disambiguate.enable) return;
  AlignmentResult& r = *rp;
  if (r.ok) {
    // After ambiguity, a claim must rest on a difference the robot could have seen: with every
    // viewpoint it mapped from predicting the same for the claim and a rival, the aligner's margin
    // is noise (sway, as-built deviations), and a wrong unit would put the layout on a wrong wall.
    double T_map_lidar[16];
    bimproj_transform_compose(T_map_base_, T_base_lidar_, T_map_lidar);
    AlignHypothesis ru;
    std::copy(r.T_bim_map_runner_up, r.T_bim_map_runner_up + 16, ru.T_bim_map);
    ru.score = r.runner_up;
    std::string why;
    if (!disamb_.vet_claim(r.T_bim_map, r.has_runner_up ? &ru : nullptr, T_map_base_, T_map_lidar[11], &why)) {
      logf(SD_NOTICE, "disambiguation: the aligner's claim is not taken: %s", why.c_str());
      r.ok = false;
      r.outcome = kAlignAmbiguous;
      r.message = "not claimed after ambiguity: " + why;
      AlignHypothesis claimed;
      std::copy(r.T_bim_map, r.T_bim_map + 16, claimed.T_bim_map);
      claimed.score = r.score;
      r.contenders = {claimed};
      if (r.has_runner_up) r.contenders.push_back(ru);
      disamb_.on_vetoed(r.contenders, T_map_base_);
      return;
    }
    if (disamb_.moves() > 0)
      logf(SD_INFO, "disambiguation: aligned after %d viewpoint(s), %zu hypotheses told apart", disamb_.moves(),
           disamb_.hypotheses().size());
    end_disambiguate("aligned");
    disamb_.reset();
    return;
  }
  disamb_.on_verdict(r.outcome == kAlignAmbiguous, r.contenders);
}

void Daemon::end_disambiguate(const std::string& why) {
  if (!disamb_.driving()) return;
  bimproj::nav_goal_t m{};
  m.utime = now_us_;
  m.cancel = 1;
  to_pose(T_map_base_, &m.pose);
  lcm_->publish(ch_.NAV_GOAL, &m);
  logf(SD_INFO, "disambiguation ends (%s): NAV_GOAL %s cancelled after %d viewpoint(s)", why.c_str(),
       disamb_.goal().id.c_str(), disamb_.moves());
  disamb_.stop();
  if (why != "stop command") disamb_.rearm();
}

// The coverage is checked at that pace even with align.auto = 0, so STATUS always says what
// the map has and what the rule still wants.
void Daemon::maybe_auto_align() {
  if (state_ != State::kMapping || aligned_ || !site_map_ || worker_.busy()) return;
  if (auto_tried_ && static_cast<double>(now_us_ - auto_tried_us_) < cfg_.align_auto_retry_s * 1e6) return;
  auto_tried_ = true;
  auto_tried_us_ = now_us_;
  coverage_ = loc_->coverage();
  coverage_us_ = now_us_;
  status_dirty_ = true;
  // A run aligns the same way even with align.auto = 0: it was asked to take the plan from here.
  const bool automatic = cfg_.align_auto || run_.active();
  if (!coverage_.ready && lacking_since_us_ == 0) lacking_since_us_ = now_us_;
  if (!coverage_.ready) {
    // Throttled (message time, so a replay logs the same lines): the first wait, then every 30 s.
    constexpr int64_t kLogEveryUs = 30'000'000;
    if (coverage_logged_us_ == 0 || now_us_ - coverage_logged_us_ >= kLogEveryUs) {
      coverage_logged_us_ = now_us_;
      logf(SD_INFO, "%s on coverage: %s", automatic ? "automatic alignment waits" : "coverage (align.auto = 0)",
           coverage_summary(coverage_, cfg_).c_str());
    }
    return;
  }
  if (!automatic) return;
  std::string why;
  if (!start_alignment(bimproj::alignment_t::TRIGGER_AUTO, &why)) {
    set_error("automatic alignment not started: " + why);
    logf(SD_WARNING, "%s", last_error_.c_str());
  }
}

void Daemon::local_map_problem(const std::string& problem) {
  if (problem.empty()) return;
  // Counted with the rejected messages: the input passed the wire checks but cannot be used.
  ++msgs_rejected_;
  set_error("local map: " + problem);
  log_rejection("local map: " + problem);
}

bool Daemon::cmd_goto(const std::string& goal_id, std::string* why) {
  if (goal_id.empty()) { *why = "no goal given"; return false; }
  if (!aligned_) { *why = std::string("not aligned to the BIM yet (state ") + state_name(state_) + "); send align first"; return false; }
  if (!have_plan_) { *why = "no plan received yet"; return false; }
  if (plan_.site_id != site_id_) { *why = "plan is for site " + plan_.site_id + ", aligned to " + site_id_; return false; }
  const bimproj::goal_t* g = nullptr;
  for (const auto& x : plan_.goals)
    if (x.id == goal_id) g = &x;
  if (!g) { *why = "plan " + plan_.plan_id + " has no goal '" + goal_id + "'"; return false; }
  // The plan's goal is in bim; the robot navigates in map: T_map_goal = T_map_bim * T_bim_goal.
  double T_bim_goal[16], T_map_bim[16], T_map_goal[16];
  const double xyz[3] = {g->x, g->y, 0}, rpy[3] = {0, 0, g->yaw};
  if (bimproj_transform_from_xyz_rpy(xyz, rpy, T_bim_goal) != BIMPROJ_OK ||
      bimproj_transform_inverse(T_bim_map_, T_map_bim) != BIMPROJ_OK ||
      bimproj_transform_compose(T_map_bim, T_bim_goal, T_map_goal) != BIMPROJ_OK) {
    *why = "goal transform failed";
    return false;
  }
  goal_id_ = goal_id;
  goal_map_x_ = T_map_goal[3];
  goal_map_y_ = T_map_goal[7];
  goal_map_yaw_ = yaw_of(T_map_goal);
  // The body pitch is against gravity: map and bim are both z up, so the plan's pitch holds in map.
  goal_pitch_ = g->pitch;
  // x, y, yaw and pitch bind the nav stack; keep the body height the robot has.
  goal_map_z_ = have_odom_ ? T_map_base_[11] : T_map_goal[11];
  arrival_since_us_ = -1;
  reloc_ok_ = false;
  set_state(State::kNavigating, "goto " + goal_id);
  publish_nav_goal(false);
  return true;
}

bool Daemon::cmd_project(std::string* why) {
  if (state_ == State::kProjecting || state_ == State::kRelocalizing) return true;
  if (!aligned_) { *why = "not aligned to the BIM yet"; return false; }
  if (state_ == State::kNavigating) { *why = "still navigating to " + goal_id_; return false; }
  if (goal_id_.empty()) { *why = "no goal reached yet; send goto first"; return false; }
  static_scan_ = StaticScan{};
  static_sweeps_ = 0;
  arrival_since_us_ = odom_utime_;
  set_state(State::kRelocalizing, "project command");
  return true;
}

void Daemon::cmd_stop() {
  if (state_ == State::kNavigating) publish_nav_goal(true);
  end_disambiguate("stop command");
  disamb_.stop();  // until an `align` or `reset` command
  if (explorer_.active() || cfg_.explore.enable) {
    end_explore("stop command");
    explorer_.stop();  // until an `align` or `reset` command
  }
  goal_id_.clear();
  reloc_ok_ = false;
  set_state(resting_state(), "stop command");
}

// A fresh static scan and registration at the stand the robot is at (after an as-built change
// or a bump), without navigating again.
bool Daemon::cmd_relocalize(std::string* why) {
  if (!aligned_) { *why = "not aligned to the BIM yet"; return false; }
  if (state_ != State::kProjecting && state_ != State::kRelocalizing) {
    *why = std::string("not at a stand (state ") + state_name(state_) + "); send goto first";
    return false;
  }
  static_scan_ = StaticScan{};
  static_sweeps_ = 0;
  arrival_since_us_ = odom_utime_;
  if (state_ == State::kProjecting) set_state(State::kRelocalizing, "relocalize command");
  stand_attempts_ = 0;
  ++reloc_epoch_;
  return true;
}

// Leaves FAULT (and any run or goal) for the resting state and clears the last error: what an
// operator does once the cause of a fault is dealt with.
void Daemon::cmd_reset() {
  explorer_.rearm();
  disamb_.rearm();
  resolve_pending_run("reset command");
  if (run_.active()) end_run(bimproj::run_summary_t::OUTCOME_STOPPED, "reset command");
  if (state_ == State::kNavigating) publish_nav_goal(true);
  goal_id_.clear();
  reloc_ok_ = false;
  set_state(resting_state(), "reset command");
  last_error_.clear();
  status_dirty_ = true;
}

bool Daemon::cmd_run(int64_t run_id, std::string* why) {
  if (run_.active()) { *why = "run " + std::to_string(run_.run_id()) + " is already in progress"; return false; }
  if (!have_plan_) { *why = "no plan received yet"; return false; }
  if (plan_.goals.empty()) { *why = "plan " + plan_.plan_id + " has no goals"; return false; }
  if (!site_map_ && !aligned_) { *why = "no site map received yet"; return false; }
  if (state_ == State::kFault) { *why = "in FAULT (" + last_error_ + "); send reset first"; return false; }
  if (state_ == State::kNavigating || state_ == State::kRelocalizing || state_ == State::kProjecting) {
    *why = std::string("busy in ") + state_name(state_) + "; send stop first";
    return false;
  }
  if (aligned_ && plan_.site_id != site_id_) { *why = "plan is for site " + plan_.site_id + ", aligned to " + site_id_; return false; }
  run_.start(run_id, plan_, now_us_);
  save_run();
  run_phase_ = RunPhase::kAligning;
  // A fresh automatic attempt now rather than after align.auto_retry_s.
  auto_tried_ = false;
  logf(SD_INFO, "run %lld: plan %s, %zu goals, hold %.1f s%s", (long long)run_id, plan_.plan_id.c_str(), plan_.goals.size(),
       cfg_.run_hold_s, aligned_ ? "" : ", aligning first");
  return true;
}

bool Daemon::cmd_next(std::string* why) {
  if (!run_.active()) { *why = "no run in progress"; return false; }
  if (run_phase_ != RunPhase::kAtGoal || !run_.current()) { *why = "the run is not at a goal yet"; return false; }
  const RunGoal* g = run_.current();
  if (g->lit_us) end_goal(bimproj::run_goal_t::OUTCOME_PROJECTED, "");
  else end_goal(bimproj::run_goal_t::OUTCOME_SKIPPED, "next command before the layout was lit");
  return true;
}

// Ends the current goal: the robot is stopped there (a failed stand also leaves FAULT: the run's
// reason says why) and the next goal is taken on the next step.
void Daemon::end_goal(int8_t outcome, const std::string& reason) {
  RunGoal* g = run_.current();
  if (!g) return;
  const std::string id = g->id;
  run_.end_current(outcome, reason, now_us_);
  logf(outcome == bimproj::run_goal_t::OUTCOME_PROJECTED ? SD_INFO : SD_NOTICE, "run %lld: goal %s %s%s%s",
       (long long)run_.run_id(), id.c_str(), run_goal_outcome_name(outcome), reason.empty() ? "" : ": ", reason.c_str());
  if (state_ == State::kNavigating) publish_nav_goal(true);
  goal_id_.clear();
  reloc_ok_ = false;
  set_state(resting_state(), "run: goal " + id + " " + run_goal_outcome_name(outcome));
  run_phase_ = RunPhase::kNextGoal;
  save_run();
}

void Daemon::end_run(int outcome, const std::string& reason) {
  if (!run_.active()) return;
  RunGoal* g = run_.current();
  if (g) {
    // The goal in hand when the run is cut short: lit = it was projected; otherwise not run.
    if (g->lit_us) run_.end_current(bimproj::run_goal_t::OUTCOME_PROJECTED, "", now_us_);
    else run_.end_current(bimproj::run_goal_t::OUTCOME_NOT_RUN, "run ended: " + reason, now_us_);
  }
  const bimproj::run_summary_t s = run_.finish(outcome, reason, site_id_, now_us_);
  for (const auto& x : s.goals)
    logf(SD_INFO, "run %lld: goal %s: %s%s%s (attempts %d, arrival to light %.3f s, computation %.3f s, lit %.1f s)",
         (long long)s.run_id, x.goal_id.c_str(), run_goal_outcome_name(x.outcome), x.reason.empty() ? "" : ": ",
         x.reason.c_str(), x.attempts, x.arrival_to_light_s, x.compute_s, x.lit_s);
  const std::string resumed = s.restarts ? "; resumed across " + std::to_string(s.restarts) + " restart(s)" : "";
  logf(SD_NOTICE, "run %lld %s: %d of %d goals projected%s%s%s", (long long)s.run_id, run_outcome_name(s.outcome),
       s.goals_projected, s.num_goals, s.reason.empty() ? "" : "; ", s.reason.c_str(), resumed.c_str());
  lcm_->publish(ch_.RUN_SUMMARY, &s);
  save_run();  // the run has ended: nothing to resume
  // The run's goal ends with it, whatever ended the run: no goal of a finished run is left
  // navigating or lit.
  if (state_ == State::kNavigating) publish_nav_goal(true);
  goal_id_.clear();
  reloc_ok_ = false;
  set_state(resting_state(), "run " + std::to_string(s.run_id) + " " + run_outcome_name(s.outcome));
  status_dirty_ = true;
}

void Daemon::step_run() {
  if (!run_.active()) return;
  using G = bimproj::run_goal_t;
  // Every run time is message time: until the robot's first message there is no clock to time
  // goals or the alignment against, so the run waits.
  if (now_us_ == 0) return;
  if (run_.start_us() == 0) run_.set_start(now_us_);
  if (run_phase_ == RunPhase::kAligning) {
    if (!aligned_) {
      if (static_cast<double>(now_us_ - run_.start_us()) > cfg_.run_align_timeout_s * 1e6)
        end_run(bimproj::run_summary_t::OUTCOME_ABORTED, "not aligned within run.align_timeout_s" +
                                                            (last_error_.empty() ? "" : " (last error: " + last_error_ + ")"));
      return;
    }
    if (plan_.site_id != site_id_) {
      end_run(bimproj::run_summary_t::OUTCOME_ABORTED, "plan is for site " + plan_.site_id + ", aligned to " + site_id_);
      return;
    }
    run_.set_aligned(now_us_);
    run_phase_ = RunPhase::kNextGoal;
  }
  // Goals whose goto is refused outright end at once; the loop takes the next one.
  while (run_phase_ == RunPhase::kNextGoal) {
    RunGoal* g = run_.begin_next(now_us_);
    if (!g) {
      end_run(-1, "");
      return;
    }
    std::string why;
    if (cmd_goto(g->id, &why)) {
      logf(SD_INFO, "run %lld: goal %s (attempt %d)", (long long)run_.run_id(), g->id.c_str(), g->attempts);
      run_phase_ = RunPhase::kAtGoal;
      save_run();
    } else {
      end_goal(G::OUTCOME_FAILED, "goto refused: " + why);
    }
  }
  RunGoal* g = run_.current();
  if (!g) return;
  if (state_ == State::kFault) {
    end_goal(G::OUTCOME_FAILED, last_error_.empty() ? "fault at the stand" : last_error_);
    return;
  }
  if (!g->lit_us && static_cast<double>(now_us_ - g->goto_us) > cfg_.run_goal_timeout_s * 1e6) {
    end_goal(G::OUTCOME_FAILED, std::string("not lit within run.goal_timeout_s (state ") + state_name(state_) + ")" +
                                    (last_error_.empty() ? "" : ": " + last_error_));
    return;
  }
  // run.hold_s counts from the first light at this stand; 0 = until `next`.
  if (g->lit_us && cfg_.run_hold_s > 0 && static_cast<double>(now_us_ - g->lit_us) >= cfg_.run_hold_s * 1e6)
    end_goal(G::OUTCOME_PROJECTED, "");
}

// -------------------------------------------------------------- state machine ---

State Daemon::resting_state() const {
  if (aligned_) return State::kAligned;
  return site_map_ ? State::kMapping : State::kIdle;
}

void Daemon::set_state(State s, const std::string& why) {
  if (s == state_) return;
  logf(SD_INFO, "state %s -> %s (%s)", state_name(state_), state_name(s), why.c_str());
  // A passed re-localisation belongs to the projecting stand only.
  if (s != State::kProjecting) reloc_ok_ = false;
  if (s == State::kRelocalizing) stand_attempts_ = 0;  // a new stand: fresh attempts
  if (s == State::kRelocalizing) ++reloc_epoch_;
  if (s == State::kRelocalizing && state_ == State::kNavigating && run_.active() && run_.current() &&
      !run_.current()->arrival_us)
    run_.current()->arrival_us = now_us_;
  state_ = s;
  status_dirty_ = true;
  update_gate();
}

void Daemon::set_error(const std::string& e) {
  last_error_ = e.substr(0, 300);
  status_dirty_ = true;
}

bool Daemon::stationary() const {
  return v_lin_ <= cfg_.stationary_linear_mps && v_ang_ <= cfg_.stationary_angular_rps;
}

void Daemon::step_motion() {
  if (state_ == State::kNavigating) {
    const double dx = T_map_base_[3] - goal_map_x_, dy = T_map_base_[7] - goal_map_y_;
    // The tilt is part of the stand pose: a goal is reached only with the body at its pitch.
    const bool within = std::hypot(dx, dy) <= cfg_.nav_position_tolerance_m &&
                        std::fabs(wrap(yaw_of(T_map_base_) - goal_map_yaw_)) <= cfg_.nav_yaw_tolerance_rad &&
                        std::fabs(pitch_of(T_map_base_) - goal_pitch_) <= cfg_.nav_yaw_tolerance_rad;
    if (!within || !stationary()) {
      arrival_since_us_ = -1;
    } else if (arrival_since_us_ < 0) {
      arrival_since_us_ = odom_utime_;
    } else if (static_cast<double>(odom_utime_ - arrival_since_us_) >= cfg_.nav_arrival_hold_s * 1e6) {
      static_scan_ = StaticScan{};
      static_sweeps_ = 0;
      set_state(State::kRelocalizing, "arrived at " + goal_id_);
    }
  } else if (state_ == State::kRelocalizing) {
    // The static scan must come from one stand: motion restarts the collection.
    if (!stationary() && static_sweeps_ > 0) {
      static_scan_ = StaticScan{};
      static_sweeps_ = 0;
    }
  } else if (state_ == State::kProjecting) {
    // Any motion voids the re-localisation of this stand; collect a new static scan. Motion is
    // what the twist says and also what the pose did: one fast message lost or rejected (out of
    // order) hides a push from the twist, and an odometry that jumps moves the pose the layout
    // is drawn for without any twist at all.
    double dist = 0, angle = 0;
    const bool moved = moved_since_reloc(&dist, &angle);
    if (!stationary() || moved) {
      reloc_ok_ = false;
      static_scan_ = StaticScan{};
      static_sweeps_ = 0;
      if (moved) {
        logf(SD_NOTICE, "odometry pose moved %.1f mm / %.3f deg since the re-localisation at %s: re-localising",
             dist * 1e3, angle * 180 / M_PI, goal_id_.c_str());
        set_state(State::kRelocalizing, "pose moved while projecting");
      } else {
        set_state(State::kRelocalizing, "robot moved while projecting");
      }
    }
  }
}

bool Daemon::moved_since_reloc(double* dist_m, double* angle_rad) const {
  double inv[16], D[16];
  bimproj_transform_inverse(T_map_base_reloc_, inv);
  bimproj_transform_compose(inv, T_map_base_, D);
  const double I[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  bimproj_transform_distance(I, D, angle_rad, dist_m);
  return *dist_m + *angle_rad > cfg_.reloc_max_creep_m;
}

// One sweep of the static scan. The loop only calls this while the odometry says stationary;
// a creep that the velocity thresholds miss still moves the pose, so the collection restarts
// when the body has drifted more than reloc.max_motion_m (or the same at 1 m of rotation)
// since its first sweep — the sweeps must all come from one stand.
void Daemon::collect_static_sweep(int64_t utime, const std::vector<float>& pts, const std::vector<int32_t>& toff) {
  if (static_sweeps_ > 0) {
    double T_first_inv[16], D[16];
    bimproj_transform_inverse(static_scan_.sweep_T_map_base.data(), T_first_inv);
    bimproj_transform_compose(T_first_inv, T_map_base_, D);
    double angle = 0, dist = 0;
    const double I[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    bimproj_transform_distance(I, D, &angle, &dist);
    if (dist + angle > cfg_.reloc_max_motion_m) {
      ++static_restarts_;
      logf(SD_NOTICE, "static scan restarted after %d sweeps: the robot moved %.1f mm / %.3f deg while collecting",
           static_sweeps_, dist * 1e3, angle * 180 / M_PI);
      set_error("static scan restarted: robot moved while collecting");
      static_scan_ = StaticScan{};
      static_sweeps_ = 0;
    }
  }
  if (static_sweeps_ == 0) collect_since_us_ = utime;
  static_scan_.sweep_start.push_back(static_scan_.points_lidar.size() / 3);
  static_scan_.sweep_utime.push_back(utime);
  static_scan_.points_lidar.insert(static_scan_.points_lidar.end(), pts.begin(), pts.end());
  if (toff.size() == pts.size() / 3) static_scan_.time_offset_us.insert(static_scan_.time_offset_us.end(), toff.begin(), toff.end());
  else static_scan_.time_offset_us.resize(static_scan_.points_lidar.size() / 3, 0);
  static_scan_.sweep_T_map_base.insert(static_scan_.sweep_T_map_base.end(), T_map_base_, T_map_base_ + 16);
  std::copy(T_map_base_, T_map_base_ + 16, static_scan_.T_map_base);
  if (++static_sweeps_ >= cfg_.reloc_sweeps) try_relocalize();
}

void Daemon::try_relocalize() {
  ++reloc_attempts_;
  ++stand_attempts_;
  for (const auto& [u, T] : odom_hist_) {
    static_scan_.odom_utime.push_back(u);
    static_scan_.odom_T_map_base.insert(static_scan_.odom_T_map_base.end(), T.begin(), T.end());
  }
  job_collect_s_ = static_scan_.sweep_utime.empty() ? 0.0 : double(now_us_ - (arrival_since_us_ >= 0 ? arrival_since_us_ : collect_since_us_)) * 1e-6;
  job_scan_ = std::move(static_scan_);
  static_scan_ = StaticScan{};
  static_sweeps_ = 0;
  std::copy(T_bim_map_, T_bim_map_ + 16, job_prior_);
  job_goal_ = goal_id_;
  job_epoch_ = reloc_epoch_;
  job_ = Job::kReloc;
  job_start_us_ = now_us_;
  worker_.submit([this] {
    const int64_t t0 = mono_us();
    job_reloc_ = loc_->relocalize(job_scan_, job_prior_);
    job_s_ = (mono_us() - t0) * 1e-6;
  });
}

void Daemon::finish_relocalize() {
  RelocResult r = std::move(job_reloc_);
  job_reloc_ = RelocResult{};
  job_scan_ = StaticScan{};
  if (state_ != State::kRelocalizing || goal_id_ != job_goal_ || reloc_epoch_ != job_epoch_) {
    // The stand changed while registering (stop, motion, a new goal): the result is not its.
    logf(SD_NOTICE, "re-localisation #%lld at %s dropped: the stand changed while it ran (state %s)",
         (long long)reloc_attempts_, job_goal_.c_str(), state_name(state_));
    return;
  }
  const double reloc_s = job_s_;
  RunGoal* rg = run_.active() ? run_.current() : nullptr;
  if (rg && !rg->lit_us) rg->compute_s += reloc_s;
  const double collect_s = job_collect_s_;
  reloc_rmse_ = r.rmse;
  reloc_inlier_ratio_ = r.inlier_ratio;
  if (r.ok && bimproj_transform_validate(r.T_bim_map, 1e-6) != BIMPROJ_OK) {
    r.ok = false;
    r.outcome = kRelocFailed;
    r.message = "re-localised T_bim_map is not a rigid transform";
  }
  publish_relocalization(r, collect_s, r.ok);
  if (!r.ok) {
    reloc_ok_ = false;
    logf(SD_NOTICE, "re-localisation #%lld at %s: %s: %s", (long long)reloc_attempts_, goal_id_.c_str(),
         reloc_outcome_name(r.outcome), r.message.c_str());
    set_error("re-localisation " + std::string(reloc_outcome_name(r.outcome)) + ": " + r.message);
    // A person walking through the scan spoils one attempt, not the stand: collect again. A
    // degenerate view or a missing site map stays what it is at this stand.
    const bool scan_dependent = r.outcome == kRelocPoorFit || r.outcome == kRelocNoData;
    if (scan_dependent && stand_attempts_ < cfg_.reloc_max_attempts) return;
    set_state(State::kFault, "re-localisation failed " + std::to_string(stand_attempts_) + " times at " + goal_id_);
    return;
  }
  logf(SD_INFO, "re-localised #%lld at %s: %d/%d points inliers, RMS %.1f mm, %.1f ms", (long long)reloc_attempts_,
       goal_id_.c_str(), r.inliers, r.points_used, r.rmse * 1e3, r.register_s * 1e3);
  for (const auto& x : r.surfaces)
    if (x.flagged)
      logf(SD_NOTICE, "as-built: surface %s is %+.1f mm off the BIM (%lld points)", x.surface_guid.c_str(), x.mean * 1e3,
           (long long)x.points);
  accept_alignment(r.T_bim_map, align_score_, align_runner_up_, planes_detected_, planes_matched_,
                   AlignmentSource::kRelocalized);
  reloc_ok_ = true;
  std::copy(T_map_base_, T_map_base_ + 16, T_map_base_reloc_);
  if (rg && !rg->lit_us) {
    rg->relocalized_us = now_us_;
    rg->relocalize_s = reloc_s;
    rg->reloc_rms = r.rmse;
    rg->reloc_inlier_ratio = r.inlier_ratio;
    rg->reloc_planes_matched = r.planes_matched;
    rg->reloc_planes_detected = r.planes_detected;
    rg->reloc_distance_mean = r.distance_mean;
    rg->reloc_distance_max = r.distance_max;
  }
  set_state(State::kProjecting, "re-localised at " + goal_id_);
}

void Daemon::publish_relocalization(const RelocResult& r, double collect_s, bool accepted) {
  bimproj::relocalization_t m{};
  m.utime = job_start_us_;  // the message time of the static scan it was computed from
  m.attempt = reloc_attempts_;
  m.site_id = site_id_;
  m.goal_id = goal_id_;
  m.outcome = static_cast<int8_t>(r.outcome);
  m.reason = r.message.substr(0, 1000);
  m.accepted = accepted ? 1 : 0;
  m.has_estimate = r.has_estimate ? 1 : 0;
  to_pose(r.T_bim_base_prior, &m.T_bim_base_prior);
  double I[16];
  identity(I);
  to_pose(r.has_estimate ? r.T_bim_base : I, &m.T_bim_base);
  double T_bp[16];
  bimproj_transform_compose(r.has_estimate ? r.T_bim_base : I, T_base_projector_, T_bp);
  to_pose(T_bp, &m.T_bim_projector);
  to_pose(r.has_estimate ? r.T_bim_map : I, &m.T_bim_map);
  // LCM doubles travel as IEEE 754: infinities (a singular Hessian) arrive as such.
  std::copy(r.covariance, r.covariance + 36, m.covariance);
  std::copy(r.eigenvalues, r.eigenvalues + 6, m.eigenvalues);
  for (size_t i = 0; i < r.degenerate_directions.size(); ++i) {
    m.degenerate_directions.push_back({r.degenerate_directions[i][0], r.degenerate_directions[i][1],
                                       r.degenerate_directions[i][2]});
    m.degenerate_kinds.push_back(r.degenerate_kinds[i]);
  }
  m.num_degenerate = static_cast<int32_t>(m.degenerate_kinds.size());
  m.sweeps = r.sweeps;
  m.points_in = r.points_in;
  m.points_used = r.points_used;
  m.inliers = r.inliers;
  m.inlier_ratio = r.inlier_ratio;
  m.rms = r.rmse;
  m.iterations = r.iterations;
  m.collect_time = collect_s;
  m.register_time = r.register_s;
  m.planes_time = r.planes_s;
  for (const auto& x : r.surfaces) {
    bimproj::surface_residual_t q{};
    q.surface_index = static_cast<int32_t>(x.surface_index);
    q.surface_guid = x.surface_guid;
    q.surface_label = static_cast<int8_t>(x.surface_label);
    q.num_points = static_cast<int32_t>(std::min<int64_t>(x.points, INT32_MAX));
    q.mean = x.mean;
    q.rms = x.rms;
    q.flagged = x.flagged ? 1 : 0;
    m.surfaces.push_back(std::move(q));
  }
  m.num_surfaces = static_cast<int32_t>(m.surfaces.size());
  m.planes = wire_planes(r.planes);
  m.num_planes = static_cast<int32_t>(m.planes.size());
  m.matches = wire_matches(r.matches);
  m.num_matches = static_cast<int32_t>(m.matches.size());
  copy_table1(r, &m);
  lcm_->publish(ch_.RELOCALIZATION, &m);
}

void Daemon::accept_alignment(const double T[16], double score, double runner_up, int detected, int matched,
                              AlignmentSource source) {
  const char* how = source == AlignmentSource::kSaved ? "resumed from saved state"
                    : source == AlignmentSource::kAligned ? "aligned"
                                                          : "re-localised";
  std::copy(T, T + 16, T_bim_map_);
  aligned_ = true;
  align_score_ = score;
  align_runner_up_ = runner_up;
  planes_detected_ = detected;
  planes_matched_ = matched;
  logf(SD_INFO, "%s: site %s, T_bim_map t = (%.3f, %.3f, %.3f), yaw %.4f rad, score %.2f", how, site_id_.c_str(), T[3],
       T[7], T[11], yaw_of(T), score);
  if (source != AlignmentSource::kSaved) {
    SavedAlignment s;
    s.site_id = site_id_;
    std::copy(T, T + 16, s.T_bim_map);
    s.score = score;
    s.utime = now_us_;
    std::string e;
    if (!store_.save(s, &e)) {
      set_error("saving state: " + e);
      logf(SD_ERR, "%s", e.c_str());
    }
  }
  if (state_ == State::kIdle || state_ == State::kMapping || state_ == State::kFault) set_state(State::kAligned, how);
  status_dirty_ = true;
}

void Daemon::drop_alignment(const std::string& why) {
  logf(SD_NOTICE, "alignment dropped: %s", why.c_str());
  end_run(bimproj::run_summary_t::OUTCOME_ABORTED, "alignment dropped: " + why);
  if (state_ == State::kNavigating) publish_nav_goal(true);
  aligned_ = false;
  reloc_ok_ = false;
  goal_id_.clear();
  set_state(site_map_ ? State::kMapping : State::kIdle, why);
}

// -------------------------------------------------------------------- outputs ---

void Daemon::update_gate() {
  GateInputs in;
  in.state_projecting = state_ == State::kProjecting;
  in.have_pose = have_odom_ && aligned_;
  in.now_us = now_us_;
  in.pose_utime_us = odom_utime_;
  in.mono_now_us = mono_us();
  in.mono_pose_rx_us = odom_rx_mono_us_;
  in.reloc_ok = reloc_ok_;
  in.stationary = stationary();
  in.interlock_clear = gpio_ ? gpio_->interlock_clear() : false;
  in.shutting_down = shutting_down_;
  // Render only when the frame is all that is missing: every other rule holds with
  // frame_available assumed, so a frame is never drawn for a pose that could not be shown.
  in.frame_available = true;
  in.frame_available = gate_.evaluate(in).lit && frame_for_current_pose();
  if (state_ != State::kProjecting) have_frame_ = false;  // each stand renders afresh
  const GateDecision d = gate_.evaluate(in);
  const bool was_lit = lit_;
  lit_ = d.lit;
  if (lit_ && !was_lit && run_.active() && run_.current() && !run_.current()->lit_us && goal_id_ == run_.current()->id) {
    RunGoal* g = run_.current();
    g->lit_us = now_us_;
    g->render_s = last_render_s_;
    g->compute_s += last_render_s_;
  }
  if (d.reason != dark_reason_) {
    // One line per kind of reason: "no odometry for 0.547 s" and "... 0.597 s" are one outage
    // (the figures change every iteration; logging each would flood the journal).
    auto kind = [](const std::string& r) { return r.substr(0, r.find_first_of("0123456789:")); };
    if (!d.lit && kind(d.reason) != kind(dark_reason_)) logf(SD_INFO, "projector dark: %s", d.reason.c_str());
    dark_reason_ = d.reason;
    status_dirty_ = true;
  }
  std::string e;
  // The lamp is powered only at a stand (warming up while re-localising), and never with the
  // interlock open: blank alone is one line between the light and a person (DESIGN.md §5).
  const bool power = !shutting_down_ && (state_ == State::kRelocalizing || state_ == State::kProjecting) &&
                     in.interlock_clear;
  if (gpio_ && !gpio_->set_outputs(power, lit_, &e)) {
    lit_ = false;
    set_error(e);
  }
  // Dark "at once": do not wait for the frame timer.
  if (was_lit && !lit_) show_frame();
  if (was_lit != lit_) status_dirty_ = true;
}

void Daemon::T_bim_base(double out[16]) const { bimproj_transform_compose(T_bim_map_, T_map_base_, out); }

// Paper eq. 1: T_bim_projector = T_bim_map * T_map_base * T_base_projector, with the
// re-localised T_bim_map of this stand and the newest odometry.
void Daemon::current_T_bim_projector(double out[16]) const {
  double T[16];
  T_bim_base(T);
  bimproj_transform_compose(T, T_base_projector_, out);
}

bool Daemon::frame_for_current_pose() {
  if (!renderer_ || !have_plan_ || goal_id_.empty()) return false;
  if (!renderer_->has_occluder()) {
    set_error("renderer: no site-map mesh to occlude the layout with");
    return false;
  }
  std::string e;
  if (!items_tried_ || items_plan_ != plan_.plan_id || items_goal_ != goal_id_) {
    have_frame_ = false;
    items_tried_ = true;
    size_t n = 0;
    auto outlines = std::make_shared<std::vector<CheckOutline>>();
    items_loaded_ = renderer_->set_goal_items(plan_, goal_id_, &n, &e, outlines.get());
    check_outlines_ = std::move(outlines);
    // Fresh items are all visible: what an earlier check blanked was of other items. So is the
    // projector correction an earlier check refined: it was fitted to other items.
    hidden_items_.clear();
    corr_.reset();
    ++items_epoch_;
    items_plan_ = plan_.plan_id;
    items_goal_ = goal_id_;
    if (!items_loaded_) {
      // Not retried until the plan or the goal changes: the same items fail the same way.
      set_error("renderer: " + e);
      logf(SD_ERR, "layout of goal %s: %s", goal_id_.c_str(), e.c_str());
      return false;
    }
    logf(SD_INFO, "layout of goal %s: %zu item(s) of plan %s", goal_id_.c_str(), n, plan_.plan_id.c_str());
  }
  if (!items_loaded_) return false;
  double T[16];
  current_T_bim_projector(T);
  if (corr_.phase() != ProjectorCorrection::Phase::kNone) {
    // The camera check's refinement of this goal (refinement.hpp): the projector where the
    // check found it, relative to where its mount says.
    double Tc[16];
    bimproj_transform_compose(T, corr_.C(), Tc);
    std::memcpy(T, Tc, sizeof T);
  }
  // Exactly this pose: any change of odometry or T_bim_map is a new frame, so what is lit
  // is always what the current pose says.
  if ((have_frame_ || render_failed_) && std::memcmp(T, frame_T_, sizeof T) == 0) {
    // The same image is the frame of the newest pose too: stamped with it, so that a frame's
    // utime always says how old the pose behind it is (a robot standing still for seconds does
    // not publish a lit frame that looks seconds old).
    if (have_frame_) frame_.utime = odom_utime_;
    return have_frame_;
  }
  std::memcpy(frame_T_, T, sizeof T);
  have_frame_ = false;
  const int64_t t0 = mono_us();
  render_failed_ = !renderer_->render(T, &frame_.gray, &e);
  last_render_s_ = (mono_us() - t0) * 1e-6;
  if (render_failed_) {
    set_error("renderer: " + e);
    const int64_t now = mono_us();
    if (now - render_logged_mono_us_ >= 1000000) {  // one line per second at most
      logf(SD_ERR, "layout frame for goal %s: %s", goal_id_.c_str(), e.c_str());
      render_logged_mono_us_ = now;
    }
    return false;
  }
  frame_.utime = odom_utime_;
  frame_.goal_id = goal_id_;
  std::memcpy(frame_.T_bim_projector, T, sizeof T);
  have_frame_ = true;
  return true;
}

void Daemon::show_frame() {
  if (!display_) return;
  std::string e;
  // Lit only with the frame of the current pose (the gate checked it this iteration).
  if (lit_ && have_frame_) {
    frame_.lit = true;
    if (!display_->show(frame_, &e)) { set_error("display: " + e); return; }
    LitFrame* back = lit_frames_.empty() ? nullptr : &lit_frames_.back();
    if (!back || back->until_us != INT64_MAX || back->utime != frame_.utime || back->epoch != items_epoch_ ||
        back->hidden != hidden_items_ || back->corr_epoch != corr_.epoch() ||
        std::memcmp(back->T, frame_.T_bim_projector, sizeof back->T) != 0) {
      if (back && back->until_us == INT64_MAX) back->until_us = now_us_;
      LitFrame lf;
      lf.utime = frame_.utime;
      lf.until_us = INT64_MAX;
      std::memcpy(lf.T, frame_.T_bim_projector, sizeof lf.T);
      lf.goal = goal_id_;
      lf.epoch = items_epoch_;
      lf.outlines = check_outlines_;
      lf.hidden = hidden_items_;
      lf.corrected = corr_.phase() != ProjectorCorrection::Phase::kNone;
      std::memcpy(lf.C, corr_.C(), sizeof lf.C);
      lf.corr_epoch = corr_.epoch();
      lit_frames_.push_back(std::move(lf));
      if (lit_frames_.size() > 256) lit_frames_.pop_front();  // seconds of re-renders at the odometry rate
    }
    return;
  }
  // Dark from now (message time): an image exposed later shows none of the frames before.
  if (!lit_frames_.empty() && lit_frames_.back().until_us == INT64_MAX) lit_frames_.back().until_us = now_us_;
  Frame f;
  f.lit = false;
  f.utime = odom_utime_;
  f.goal_id = goal_id_;
  if (aligned_ && have_odom_) current_T_bim_projector(f.T_bim_projector);
  if (!display_->show(f, &e)) set_error("display: " + e);
}

void Daemon::maybe_check() {
  if (!check_) {
    if (lit_ && !check_none_logged_) {
      check_none_logged_ = true;
      logf(SD_NOTICE, "projecting goal %s without a camera check: camera.backend none", goal_id_.c_str());
    }
    return;
  }
  const CameraFrame* f = camera_->latest();
  if (!f || worker_.busy() || lit_frames_.empty()) return;
  if (f->utime == cam_seen_utime_ && f->seq == cam_seen_seq_) return;  // this one was considered
  cam_seen_utime_ = f->utime;
  cam_seen_seq_ = f->seq;
  // The frame on the projector at the exposure: lit from its pose time until replaced or dark
  // (with the sim's camera, stamped with the pose time of the frame it cast, exactly that frame;
  // a real camera's display latency is not modelled). None: the image shows no layout.
  const LitFrame* lf = nullptr;
  for (auto it = lit_frames_.rbegin(); it != lit_frames_.rend(); ++it)
    if (it->utime <= f->utime && f->utime <= it->until_us) { lf = &*it; break; }
  if (!lf || !lf->outlines) return;
  bool any_visible = false;
  for (const CheckOutline& o : *lf->outlines) any_visible = any_visible || !lf->hidden.count(o.item);
  if (!any_visible) return;  // every item was blanked: no light to look for
  // The first image of a frame at a freshly applied correction is checked at once: what stays
  // lit at the refined pose waits for it.
  const bool verify = corr_.phase() == ProjectorCorrection::Phase::kApplied && lf->corrected &&
                      lf->corr_epoch == corr_.epoch() && lf->epoch == items_epoch_;
  if (!verify && lf->goal == last_check_goal_ &&
      static_cast<double>(f->utime - last_check_exposure_us_) < cfg_.check_min_interval_s * 1e6)
    return;
  if (!f->has_intrinsics || !f->has_T_projector_camera) {
    if (!check_unusable_logged_) {
      check_unusable_logged_ = true;
      logf(SD_WARNING, "camera %s: %s: lit frames are not checked", camera_->name(),
           !f->has_intrinsics ? "no intrinsics (set camera.intrinsics)" : "mount unknown (set camera.T_projector_camera)");
    }
    // Once per change: every frame of a 30 Hz camera would otherwise mark STATUS dirty.
    const std::string why = std::string("camera check: ") + (!f->has_intrinsics ? "camera not calibrated" : "camera mount unknown");
    if (last_error_ != why) set_error(why);
    return;
  }
  last_check_goal_ = lf->goal;
  last_check_exposure_us_ = f->utime;
  job_cam_ = *f;
  std::memcpy(job_check_T_, lf->T, sizeof job_check_T_);
  job_frame_utime_ = lf->utime;
  job_outlines_ = lf->outlines;
  job_hidden_ = lf->hidden;
  job_goal_ = lf->goal;
  job_items_epoch_ = lf->epoch;
  job_corrected_ = lf->corrected;
  std::memcpy(job_C_, lf->C, sizeof job_C_);
  job_corr_epoch_ = lf->corr_epoch;
  job_check_ = bimproj::layout_check_t{};
  job_ = Job::kCheck;
  job_start_us_ = now_us_;
  // On the worker: a check of a 1280x720 frame takes 1-2 ms median but tens of ms at p90 on
  // a loaded machine (docs/camera-check.md), more than the poll loop should be held.
  worker_.submit([this] {
    job_check_ok_ = check_->run(job_cam_, job_check_T_, job_corrected_ ? job_C_ : nullptr, *job_outlines_, job_hidden_,
                                &job_check_, &job_check_error_);
  });
}

void Daemon::finish_check() {
  ++checks_run_;
  bimproj::layout_check_t m = std::move(job_check_);
  job_check_ = bimproj::layout_check_t{};
  job_outlines_.reset();
  if (!job_check_ok_) {
    set_error("camera check: " + job_check_error_);
    logf(SD_WARNING, "camera check at %s: %s", job_goal_.c_str(), job_check_error_.c_str());
    return;
  }
  // Blanking acts on the items loaded in the renderer now: only if they are still those the image
  // showed (a `stop` since leaves them loaded; serving the goal again shows them without the
  // blanked ones, another goal loads others).
  const bool same_items = items_epoch_ == job_items_epoch_;
  // Acting on a check needs it to be of the goal's current rendering: the same items and the same
  // projector correction (an image of the frame before a correction says nothing of the one after).
  const bool current = same_items && job_corr_epoch_ == corr_.epoch();
  m.utime = job_cam_.utime;
  m.camera_seq = job_cam_.seq;
  m.frame_utime = job_frame_utime_;
  m.site_id = site_id_;
  m.plan_id = have_plan_ ? plan_.plan_id : "";
  m.goal_id = job_goal_;
  // The refinement, applied once per goal (refinement.hpp): failed items the refined pose is
  // predicted to put right are drawn again at it instead of being blanked, and the first check
  // of that frame decides what stays lit. Everything else that failed is blanked as ever.
  std::set<uint32_t> reshow;
  bool verifying = false;
  if (current && cfg_.check_refine_apply) {
    if (corr_.phase() == ProjectorCorrection::Phase::kNone && !job_corrected_ && m.failed > 0) {
      const ProjectorCorrection::Decision d = ProjectorCorrection::decide(m, cfg_.check_max_error_mm);
      m.refinement_note = d.note.substr(0, 500);
      if (d.apply) {
        corr_.apply(job_check_T_, check_->refined_T());
        m.refinement_applied = 1;
        reshow = d.reshow;
        have_frame_ = false;  // the next frame is rendered at the refined pose
        render_failed_ = false;
        logf(SD_NOTICE, "camera check at %s: refinement %s; %zu failed item(s) drawn at the refined pose and checked again",
             job_goal_.c_str(), d.note.c_str(), reshow.size());
      } else {
        logf(SD_WARNING, "camera check at %s: refinement not applied: %s", job_goal_.c_str(), d.note.c_str());
      }
    } else if (corr_.phase() == ProjectorCorrection::Phase::kApplied && job_corrected_) {
      corr_.verified();
      verifying = true;
      m.refinement_note = m.failed ? "checked at the refined pose: what failed is blanked" : "checked at the refined pose";
    }
  }
  std::string blanked;
  std::set<uint32_t> now_hidden;
  for (auto& it : m.items) {
    if (it.outcome != bimproj::layout_check_item_t::OUTCOME_FAILED) continue;
    const uint32_t item = static_cast<uint32_t>(it.item_index);
    if (verifying) it.reason = ("failed at the refined pose: " + it.reason).substr(0, 500);
    logf(SD_WARNING, "camera check at %s: item %s outline %d failed: %s", job_goal_.c_str(), it.guid.c_str(),
         it.outline_index, it.reason.c_str());
    if (!cfg_.check_blank_failed || !current || reshow.count(item)) continue;
    it.blanked = 1;
    if (hidden_items_.count(item) || now_hidden.count(item)) continue;
    std::string e;
    if (!renderer_->set_item_visible(item, false, &e)) {
      // Not hidden: darken the whole projector rather than show what failed.
      set_error("camera check: cannot blank " + it.guid + ": " + e);
      logf(SD_ERR, "camera check: cannot blank item %s (%s): projector dark", it.guid.c_str(), e.c_str());
      set_state(State::kFault, "camera check could not blank a failed item");
      return;
    }
    now_hidden.insert(item);
    blanked += (blanked.empty() ? "" : ", ") + it.guid + " (" + it.reason + ")";
  }
  m.items_blanked = static_cast<int32_t>(now_hidden.size());
  if (!now_hidden.empty()) {
    hidden_items_.insert(now_hidden.begin(), now_hidden.end());
    // The next frame is rendered without them (frame_for_current_pose renders afresh).
    have_frame_ = false;
    render_failed_ = false;
    set_error("camera check blanked " + blanked);
    logf(SD_WARNING, "camera check at %s blanked %zu item(s): %s", job_goal_.c_str(), now_hidden.size(), blanked.c_str());
  }
  check_goal_ = job_goal_;
  check_worst_mm_ = m.worst_error_mm;
  logf(SD_INFO, "camera check #%lld at %s: %d passed, %d failed, %d not found/in view, worst %.2f mm, %.1f ms%s%s",
       (long long)checks_run_, job_goal_.c_str(), m.passed, m.failed, m.not_found, m.worst_error_mm, m.check_time * 1e3,
       m.refined ? "" : ", not refined",
       current ? "" : same_items ? " (the goal's projector correction changed since: nothing blanked)"
                                 : " (the goal's items changed since: nothing blanked)");
  lcm_->publish(ch_.LAYOUT_CHECK, &m);
  status_dirty_ = true;
}

void Daemon::publish_nav_goal(bool cancel) {
  bimproj::nav_goal_t m{};
  m.utime = now_us_;
  m.goal_id = cancel ? "" : goal_id_;
  m.cancel = cancel ? 1 : 0;
  double T[16];
  // from_xyz_rpy composes Rz(yaw) · Ry(pitch) · Rx(roll): the stand pose's convention.
  const double xyz[3] = {goal_map_x_, goal_map_y_, goal_map_z_}, rpy[3] = {0, goal_pitch_, goal_map_yaw_};
  bimproj_transform_from_xyz_rpy(xyz, rpy, T);
  to_pose(T, &m.pose);
  m.position_tolerance = cfg_.nav_position_tolerance_m;
  m.yaw_tolerance = cfg_.nav_yaw_tolerance_rad;
  m.pitch_tolerance = cfg_.nav_yaw_tolerance_rad;  // the stand's one angular tolerance
  lcm_->publish(ch_.NAV_GOAL, &m);
  logf(SD_INFO, "NAV_GOAL %s: map (%.3f, %.3f) yaw %.4f pitch %.4f", cancel ? "cancel" : goal_id_.c_str(), goal_map_x_,
       goal_map_y_, goal_map_yaw_, goal_pitch_);
}

namespace {

std::vector<bimproj::map_plane_t> wire_planes(const std::vector<MapPlane>& planes) {
  std::vector<bimproj::map_plane_t> out;
  out.reserve(planes.size());
  for (const MapPlane& p : planes) {
    bimproj::map_plane_t q{};
    std::copy(p.centroid, p.centroid + 3, q.centroid);
    std::copy(p.normal, p.normal + 3, q.normal);
    q.offset = p.offset;
    q.orientation = static_cast<int8_t>(p.orientation);
    q.label = static_cast<int8_t>(p.label);
    q.num_inliers = static_cast<int32_t>(std::min<uint64_t>(p.num_inliers, INT32_MAX));
    q.rms = p.rms;
    q.area = p.area;
    for (size_t k = 0; k + 2 < p.hull.size(); k += 3) q.hull.push_back({p.hull[k], p.hull[k + 1], p.hull[k + 2]});
    q.num_hull = static_cast<int32_t>(q.hull.size());
    for (const auto& o : p.openings) {
      bimproj::plane_opening_t w{};
      w.type = static_cast<int8_t>(o.type);
      std::copy(o.corner_min, o.corner_min + 3, w.corner_min);
      std::copy(o.corner_max, o.corner_max + 3, w.corner_max);
      w.width = o.width;
      w.height = o.height;
      w.sill = o.sill;
      q.openings.push_back(w);
    }
    q.num_openings = static_cast<int32_t>(q.openings.size());
    out.push_back(std::move(q));
  }
  return out;
}

std::vector<bimproj::plane_match_t> wire_matches(const std::vector<PlaneMatch>& matches) {
  std::vector<bimproj::plane_match_t> out;
  for (const PlaneMatch& x : matches) {
    bimproj::plane_match_t q{};
    q.plane_index = static_cast<int32_t>(x.plane_index);
    q.surface_index = static_cast<int32_t>(x.surface_index);
    q.surface_guid = x.surface_guid;
    q.surface_label = static_cast<int8_t>(x.surface_label);
    q.distance = x.distance;
    q.angle = x.angle;
    q.semantic = x.semantic ? 1 : 0;
    out.push_back(std::move(q));
  }
  return out;
}

}  // namespace

void Daemon::publish_alignment(const AlignmentResult& r, int8_t trigger, bool accepted) {
  bimproj::alignment_t m{};
  m.utime = job_start_us_;  // the message time of the map it was computed from
  m.attempt = align_attempts_;
  m.trigger = trigger;
  m.site_id = site_id_;
  m.outcome = static_cast<int8_t>(r.outcome);
  m.reason = r.message.substr(0, 1000);
  m.accepted = accepted ? 1 : 0;
  m.has_best = r.has_best ? 1 : 0;
  double I[16];
  identity(I);
  to_pose(r.has_best ? r.T_bim_map : I, &m.T_bim_map);
  m.score = r.score;
  m.n_geom = r.n_geom;
  m.n_sem = r.n_sem;
  m.has_runner_up = r.has_runner_up ? 1 : 0;
  to_pose(r.has_runner_up ? r.T_bim_map_runner_up : I, &m.T_bim_map_runner_up);
  m.runner_up_score = r.runner_up;
  m.hypotheses = r.hypotheses;
  m.map_points = r.map_points;
  m.segment_time = r.segment_s;
  m.align_time = r.align_s;
  m.planes = wire_planes(r.planes);
  m.num_planes = static_cast<int32_t>(m.planes.size());
  m.matches = wire_matches(r.matches);
  m.num_matches = static_cast<int32_t>(m.matches.size());
  copy_table1(r, &m);
  m.coverage = coverage_to_wire(r.coverage, cfg_, job_start_us_);
  m.zone = job_zone_text_.substr(0, 300);
  m.zone_discarded = r.zone_discarded;
  lcm_->publish(ch_.ALIGNMENT, &m);
}

void Daemon::publish_status() {
  bimproj::status_t s{};
  // "Processed up to": while a job runs, its result (due at the job's start) is not out yet.
  s.utime = worker_.busy() ? std::min(now_us_, job_start_us_ - 1) : now_us_;
  s.state = static_cast<int8_t>(state_);
  s.state_name = state_name(state_);
  s.site_id = site_id_;
  s.plan_id = have_plan_ ? plan_.plan_id : "";
  s.goal_id = goal_id_;
  // The pose is only as valid as the odometry under it: once no odometry has been accepted for
  // the gate's limit (stopped, or every message rejected) STATUS must not claim one.
  const bool odom_fresh = have_odom_ && gate_.odometry_fresh(mono_us(), odom_rx_mono_us_);
  s.pose_valid = aligned_ && odom_fresh ? 1 : 0;
  double T[16];
  if (s.pose_valid) T_bim_base(T); else identity(T);
  to_pose(T, &s.T_bim_base);
  to_pose(T_bim_map_, &s.T_bim_map);
  s.alignment_score = align_score_;
  s.alignment_runner_up = align_runner_up_;
  s.planes_detected = planes_detected_;
  s.planes_matched = planes_matched_;
  s.reloc_ok = reloc_ok_ ? 1 : 0;
  s.reloc_rmse = reloc_rmse_;
  s.reloc_inlier_ratio = reloc_inlier_ratio_;
  s.projector_lit = lit_ ? 1 : 0;
  s.interlock_clear = gpio_ && gpio_->interlock_clear() ? 1 : 0;
  s.msgs_received = msgs_received_;
  s.msgs_dropped = msgs_dropped_;
  s.scans_shed = scans_shed_;
  s.msgs_rejected = msgs_rejected_;
  s.cmds_rejected_auth = cmds_rejected_auth_;
  s.last_error = last_error_;
  s.check_worst_error_mm = !goal_id_.empty() && check_goal_ == goal_id_ ? check_worst_mm_ : -1;
  s.coverage = coverage_to_wire(coverage_, cfg_, coverage_us_);
  lcm_->publish(ch_.STATUS, &s);
  status_dirty_ = false;
  last_status_mono_us_ = mono_us();
}

}  // namespace bimprojd

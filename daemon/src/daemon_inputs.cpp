// SPDX-License-Identifier: Apache-2.0
// Inputs: every LCM message goes through the inbox (input_queue.hpp), is decoded and checked
// (validate.hpp) and handed to the localizer or the state machine; what fails is counted and logged.
#include "daemon.hpp"

#include <systemd/sd-daemon.h>

#include <bimproj/command_ack_t.hpp>
#include <bimproj/lidar_scan_t.hpp>
#include <bimproj/odometry_t.hpp>
#include <bimproj/run_summary_t.hpp>
#include <bimproj/site_map_t.hpp>
#include <algorithm>
#include <iterator>

#include "log.hpp"
#include "validate.hpp"

namespace bimprojd {

void Daemon::reject(const std::string& channel, const std::string& why) {
  ++msgs_rejected_;
  set_error(channel + ": " + why);
  log_rejection("rejected " + channel + ": " + why);
}

// Every rejection of bus input (bad messages, unusable scans, commands failing authentication)
// logs through here: at most one line per second, so a flood cannot fill the journal, and the
// line says how many were not logged since.
void Daemon::log_rejection(const std::string& what) {
  int64_t unlogged = 0;
  if (rejections_log_.due(mono_us(), &unlogged))
    logf(SD_WARNING, "%s (%lld more rejections since the last report)", what.c_str(), static_cast<long long>(unlogged));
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

void Daemon::read_bus() {
  // Bounded: a bus flooding faster than the loop copies must not keep it here forever.
  for (int k = 0; k < 256 && lcm_->handleTimeout(0) > 0; ++k) {}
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
    if (peek_scan_seq(bytes->data(), bytes->size(), &seq)) scan_seq_.shed(seq);
  }
  status_dirty_ = true;
  int64_t unlogged = 0;
  if (shed_log_.due(mono_us(), &unlogged))
    logf(SD_WARNING,
         "load: shedding the oldest LIDAR_SCAN sweeps (%s): %lld shed since the last report, %lld in all; "
         "commands and odometry are never shed",
         rule, static_cast<long long>(unlogged + 1), static_cast<long long>(scans_shed_));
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
  const int64_t prev_seq = scan_seq_.last();
  int64_t lost = 0;
  switch (scan_seq_.take(m.seq, &lost)) {
    case ScanSequence::Step::kDuplicate: return reject(channel, "duplicate seq " + std::to_string(m.seq));
    case ScanSequence::Step::kRestart:
      // Throttled like the rejections: a bus that alternates seqs must not flood the journal.
      if (int64_t unlogged = 0; seq_jump_log_.due(mono_us(), &unlogged))
        logf(SD_NOTICE, "lidar seq jumped from %lld to %lld: sensor restart? (%lld more jumps since the last report)",
             (long long)prev_seq, (long long)m.seq, static_cast<long long>(unlogged));
      break;
    case ScanSequence::Step::kFirst:
    case ScanSequence::Step::kNext: msgs_dropped_ += lost; break;
  }
  now_us_ = std::max(now_us_, m.utime);
  if (worker_.busy()) return defer_input(true, m.utime, &pts, &toff, nullptr);
  local_map_problem(loc_->add_scan(m.utime, pts.data(), pts.size() / 3, toff.empty() ? nullptr : toff.data()));
  if ((cfg_.explore.enable || cfg_.disambiguate.enable) && state_ == State::kMapping && odom_.have()) {
    double T_map_lidar[16];
    bimproj_transform_compose(odom_.T_map_base(), T_base_lidar_, T_map_lidar);
    explorer_.set_scan(pts.data(), pts.size() / 3, T_map_lidar, odom_.T_map_base());
  }
  maybe_auto_align();
  step_explore();
  step_disambiguate();
  if (!worker_.busy() && state_ == State::kRelocalizing && odom_.have() && stationary())
    collect_static_sweep(m.utime, pts, toff);
}

void Daemon::on_odometry(const lcm::ReceiveBuffer* rb, const std::string& channel) {
  ++msgs_received_;
  bimproj::odometry_t m{};
  std::string why;
  if (!checked_decode(check_odometry, rb->data, rb->data_size, limits_, &m, &why)) return reject(channel, why);
  double T[16];
  if (!odometry_pose(m, T, &why)) return reject(channel, why);
  if (!odom_.take(m, T, mono_us(), &why)) return reject(channel, why);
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
  if (cfg_.disambiguate.enable || cfg_.disambiguate.guard) {
    // The claim guard predicts with it too: without a mesh no claim after ambiguity stands.
    const std::string e = disamb_.set_site_map(map);
    if (!e.empty())
      logf(SD_WARNING, "site map %s: disambiguation and the claim guard cannot predict: %s", m.site_id.c_str(),
           e.c_str());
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
  logf(SD_INFO, "plan %s for site %s: %d goals, %d items", plan_.plan_id.c_str(), plan_.site_id.c_str(),
       plan_.num_goals, plan_.num_items);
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

void Daemon::local_map_problem(const std::string& problem) {
  if (problem.empty()) return;
  // Counted with the rejected messages: the input passed the wire checks but cannot be used.
  ++msgs_rejected_;
  set_error("local map: " + problem);
  log_rejection("local map: " + problem);
}

}  // namespace bimprojd

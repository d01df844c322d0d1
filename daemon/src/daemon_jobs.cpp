// SPDX-License-Identifier: Apache-2.0
// The worker jobs that own the localizer while they run: alignment (on command, automatic, with
// exploration while the coverage is lacking) and re-localisation at a stand.
#include "daemon.hpp"

#include <systemd/sd-daemon.h>

#include <bimproj/alignment_t.hpp>
#include <bimproj/command_ack_t.hpp>
#include <algorithm>
#include <cmath>

#include "coverage.hpp"
#include "log.hpp"
#include "zone.hpp"

namespace bimprojd {

bool Daemon::start_alignment(int8_t trigger, std::string* why) {
  AlignZone zone;
  const bimproj::plan_t* plan = have_plan_ && plan_.site_id == site_id_ ? &plan_ : nullptr;
  if (!build_align_zone(cfg_.align_zone == "plan", plan, hint_, cfg_.align_hint_yaw_tolerance_rad, odom_.have(),
                        odom_.T_map_base(), &zone, why))
    return false;
  loc_->set_zone(zone);
  job_zone_text_ = zone.text;
  job_ = Job::kAlign;
  job_trigger_ = trigger;
  job_start_us_ = now_us_;
  std::copy(odom_.T_map_base(), odom_.T_map_base() + 16, job_T_map_base_);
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
  disambiguate_verdict(&r);  // may hold back a claim the map cannot support (align.claim_guard, disambiguate.enable)
  publish_alignment(r, trigger, r.ok);
  const char* how = trigger == bimproj::alignment_t::TRIGGER_AUTO ? "automatic alignment" : "alignment";
  const std::string zone = job_zone_text_.empty()
                               ? "whole site"
                               : job_zone_text_ + ", " + std::to_string(r.zone_discarded) + " hypotheses outside";
  if (r.ok) {
    accept_alignment(r.T_bim_map, r.score, r.runner_up, r.planes_detected, r.planes_matched, AlignmentSource::kAligned);
    hint_ = AlignHint{};  // served its purpose; a later `align` starts from the plan's zone again
    logf(SD_INFO,
         "%s #%lld: %d of %d planes matched, distance mean %.3f m, runner-up %.2f, %zu map points, %.3f s (%s)", how,
         (long long)align_attempts_, r.planes_matched, r.planes_detected, r.distance_mean, r.runner_up,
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

void Daemon::on_job_done() {
  if (!worker_.collect()) return;
  const Job j = job_;
  job_ = Job::kNone;
  // The inputs that waited go to the localizer first, in their order; the result then takes
  // effect on the state machine.
  while (!deferred_.empty()) {
    Deferred& d = deferred_.front();
    if (d.scan)
      local_map_problem(
          loc_->add_scan(d.utime, d.pts.data(), d.pts.size() / 3, d.toff.empty() ? nullptr : d.toff.data()));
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
  const bool mapping = state_ == State::kMapping && !aligned_ && site_map_ && odom_.have();
  if (!mapping || coverage_.ready) {
    if (explorer_.active())
      end_explore(coverage_.ready ? "the coverage rule holds" : std::string("state ") + state_name(state_),
                  ExploreEnd::kMayResume);
    if (!mapping || aligned_) lacking_since_us_ = 0;
    if (aligned_ && (explorer_.turns() || explorer_.moves())) explorer_.reset();
    return;
  }
  if (lacking_since_us_ == 0 || static_cast<double>(now_us_ - lacking_since_us_) < cfg_.explore.wait_s * 1e6) return;
  Explorer::Goal g;
  std::string note;
  const bool was_done = explorer_.done();
  if (explorer_.step(now_us_, odom_.T_map_base(), stationary(), &g, &note)) {
    send_map_goal(g);
    logf(SD_INFO, "exploring (%s): NAV_GOAL %s %s to map (%.2f, %.2f) yaw %.2f", coverage_.why.c_str(), g.id.c_str(),
         g.turn ? "turn in place" : "move", g.x, g.y, g.yaw);
  } else if (!note.empty() && (!was_done || !explorer_.done())) {
    logf(SD_NOTICE, "exploring: %s", note.c_str());
    if (explorer_.done()) set_error("exploration ended without enough coverage: " + note);
  }
}

// Exploration's and disambiguation's goals: a pose in the map frame at the robot's own height,
// with the nav tolerances; cancelled at the robot's current pose.
void Daemon::send_map_goal(const Explorer::Goal& g) {
  NavGoal m;
  m.utime = now_us_;
  m.goal_id = g.id;
  const double xyz[3] = {g.x, g.y, odom_.T_map_base()[11]}, rpy[3] = {0, 0, g.yaw};
  bimproj_transform_from_xyz_rpy(xyz, rpy, m.T_map_goal);
  m.position_tolerance = cfg_.nav_position_tolerance_m;
  m.yaw_tolerance = cfg_.nav_yaw_tolerance_rad;
  out_->nav_goal(m);
}

void Daemon::cancel_map_goal() {
  NavGoal m;
  m.utime = now_us_;
  m.cancel = true;
  std::copy(odom_.T_map_base(), odom_.T_map_base() + 16, m.T_map_goal);
  out_->nav_goal(m);
}

void Daemon::end_explore(const std::string& why, ExploreEnd how) {
  if (!explorer_.active()) return;
  cancel_map_goal();
  logf(SD_INFO, "exploring ends (%s): NAV_GOAL %s cancelled after %d turns, %d moves", why.c_str(),
       explorer_.goal().id.c_str(), explorer_.turns(), explorer_.moves());
  explorer_.stop();
  if (how == ExploreEnd::kMayResume) explorer_.rearm();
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
    // Throttled in message time (coverage_log_), so a replay logs the same lines.
    if (coverage_log_.due(now_us_)) {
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

void Daemon::try_relocalize() {
  ++reloc_attempts_;
  ++stand_attempts_;
  for (const auto& [u, T] : odom_.history()) {
    static_scan_.odom_utime.push_back(u);
    static_scan_.odom_T_map_base.insert(static_scan_.odom_T_map_base.end(), T.begin(), T.end());
  }
  job_collect_s_ = static_scan_.sweep_utime.empty()
                       ? 0.0
                       : double(now_us_ - (arrival_since_us_ >= 0 ? arrival_since_us_ : collect_since_us_)) * 1e-6;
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
  // The odometry pose of the stand the scan was registered at (its last sweep's): what "moved since
  // the re-localisation" is measured from. The pose now may already differ: odometry goes on while
  // the job runs, and a push or an odometry jump meanwhile, taken as the reference, would be
  // composed with a T_bim_map that does not account for it and lit (lab_faults: 304 mm off).
  double T_stand[16];
  std::copy(job_scan_.T_map_base, job_scan_.T_map_base + 16, T_stand);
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
      logf(SD_NOTICE, "as-built: surface %s is %+.1f mm off the BIM (%lld points)", x.surface_guid.c_str(),
           x.mean * 1e3, (long long)x.points);
  accept_alignment(r.T_bim_map, align_score_, align_runner_up_, planes_detected_, planes_matched_,
                   AlignmentSource::kRelocalized);
  std::copy(T_stand, T_stand + 16, T_map_base_reloc_);
  double dist = 0, angle = 0;
  if (moved_since_reloc(&dist, &angle)) {
    // Never lit, not even for the one iteration before the next odometry's motion check.
    logf(SD_NOTICE, "re-localisation #%lld at %s not used: the odometry pose moved %.1f mm / %.3f deg since its scan",
         (long long)reloc_attempts_, goal_id_.c_str(), dist * 1e3, angle * 180 / M_PI);
    set_error("re-localisation not used: robot moved while registering");
    reloc_ok_ = false;
    return;  // still RELOCALIZING: the next static scan starts from here
  }
  reloc_ok_ = true;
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

}  // namespace bimprojd

// SPDX-License-Identifier: Apache-2.0
// Outputs: the projector gate and GPIO, the frames on the display, and the messages the daemon
// publishes (publisher.hpp builds them).
#include "daemon.hpp"

#include <systemd/sd-daemon.h>

#include <algorithm>
#include <climits>
#include <cstring>

#include "coverage.hpp"
#include "log.hpp"

namespace bimprojd {

void Daemon::update_gate() {
  GateInputs in;
  in.state_projecting = state_ == State::kProjecting;
  in.have_pose = odom_.have() && aligned_;
  in.now_us = now_us_;
  in.pose_utime_us = odom_.utime();
  in.mono_now_us = mono_us();
  in.mono_pose_rx_us = odom_.rx_mono_us();
  in.odometry_waiting = inbox_.newest_waiting_odometry(&in.waiting_odometry_utime_us);
  in.scan_waiting = inbox_.newest_waiting_scan(&in.waiting_scan_utime_us);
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
  if (lit_ && !was_lit && run_.active() && run_.current() && !run_.current()->lit_us &&
      goal_id_ == run_.current()->id) {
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
  const bool power =
      !shutting_down_ && (state_ == State::kRelocalizing || state_ == State::kProjecting) && in.interlock_clear;
  if (gpio_ && !gpio_->set_outputs(power, lit_, &e)) {
    lit_ = false;
    set_error(e);
  }
  // Dark "at once": do not wait for the frame timer.
  if (was_lit && !lit_) show_frame();
  if (was_lit != lit_) status_dirty_ = true;
}

void Daemon::T_bim_base(double out[16]) const { bimproj_transform_compose(T_bim_map_, odom_.T_map_base(), out); }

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
    if (have_frame_) frame_.utime = odom_.utime();
    return have_frame_;
  }
  std::memcpy(frame_T_, T, sizeof T);
  have_frame_ = false;
  const int64_t t0 = mono_us();
  render_failed_ = !renderer_->render(T, &frame_.gray, &e);
  last_render_s_ = (mono_us() - t0) * 1e-6;
  if (render_failed_) {
    set_error("renderer: " + e);
    int64_t unlogged = 0;
    if (render_log_.due(mono_us(), &unlogged))
      logf(SD_ERR, "layout frame for goal %s: %s (%lld more failed renders since the last report)", goal_id_.c_str(),
           e.c_str(), static_cast<long long>(unlogged));
    return false;
  }
  frame_.utime = odom_.utime();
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
    if (!display_->show(frame_, &e)) {
      set_error("display: " + e);
      return;
    }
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
  f.utime = odom_.utime();
  f.goal_id = goal_id_;
  if (aligned_ && odom_.have()) current_T_bim_projector(f.T_bim_projector);
  if (!display_->show(f, &e)) set_error("display: " + e);
}

void Daemon::publish_ack(const bimproj::command_t& c, int8_t result, const std::string& reason, int64_t run_id) {
  out_->ack(ack_message(c, now_us_, result, reason, state_name(state_), run_id));
}

void Daemon::publish_nav_goal(bool cancel) {
  NavGoal g;
  g.utime = now_us_;
  g.goal_id = cancel ? "" : goal_id_;
  g.cancel = cancel;
  // from_xyz_rpy composes Rz(yaw) · Ry(pitch) · Rx(roll): the stand pose's convention.
  const double xyz[3] = {goal_map_x_, goal_map_y_, goal_map_z_}, rpy[3] = {0, goal_pitch_, goal_map_yaw_};
  bimproj_transform_from_xyz_rpy(xyz, rpy, g.T_map_goal);
  g.position_tolerance = cfg_.nav_position_tolerance_m;
  g.yaw_tolerance = cfg_.nav_yaw_tolerance_rad;
  g.pitch_tolerance = cfg_.nav_yaw_tolerance_rad;  // the stand's one angular tolerance
  out_->nav_goal(g);
  logf(SD_INFO, "NAV_GOAL %s: map (%.3f, %.3f) yaw %.4f pitch %.4f", cancel ? "cancel" : goal_id_.c_str(), goal_map_x_,
       goal_map_y_, goal_map_yaw_, goal_pitch_);
}

void Daemon::publish_alignment(const AlignmentResult& r, int8_t trigger, bool accepted) {
  AlignmentContext c;
  c.utime = job_start_us_;  // the message time of the map it was computed from
  c.attempt = align_attempts_;
  c.trigger = trigger;
  c.site_id = site_id_;
  c.accepted = accepted;
  c.zone = job_zone_text_;
  out_->alignment(alignment_message(r, c, cfg_));
}

void Daemon::publish_relocalization(const RelocResult& r, double collect_s, bool accepted) {
  RelocContext c;
  c.utime = job_start_us_;  // the message time of the static scan it was computed from
  c.attempt = reloc_attempts_;
  c.site_id = site_id_;
  c.goal_id = goal_id_;
  c.accepted = accepted;
  c.collect_s = collect_s;
  c.T_base_projector = T_base_projector_;
  out_->relocalization(relocalization_message(r, c));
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
  const bool odom_fresh = odom_.have() && gate_.odometry_fresh(mono_us(), odom_.rx_mono_us());
  s.pose_valid = aligned_ && odom_fresh ? 1 : 0;
  double T[16];
  if (s.pose_valid) T_bim_base(T);
  else bimproj_transform_identity(T);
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
  out_->status(s);
  status_dirty_ = false;
  last_status_mono_us_ = mono_us();
}

}  // namespace bimprojd

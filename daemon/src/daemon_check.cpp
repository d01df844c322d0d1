// SPDX-License-Identifier: Apache-2.0
// The closed-loop camera check (docs/camera-check.md): which lit frame a camera image shows,
// the check on the worker, and acting on its result (blanking, the refinement).
#include "daemon.hpp"

#include <systemd/sd-daemon.h>

#include <bimproj/layout_check_t.hpp>
#include <climits>
#include <cstring>

#include "log.hpp"

namespace bimprojd {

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
    if (it->utime <= f->utime && f->utime <= it->until_us) {
      lf = &*it;
      break;
    }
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
           !f->has_intrinsics ? "no intrinsics (set camera.intrinsics)"
                              : "mount unknown (set camera.T_projector_camera)");
    }
    // Once per change: every frame of a 30 Hz camera would otherwise mark STATUS dirty.
    const std::string why =
        std::string("camera check: ") + (!f->has_intrinsics ? "camera not calibrated" : "camera mount unknown");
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
        logf(SD_NOTICE,
             "camera check at %s: refinement %s; %zu failed item(s) drawn at the refined pose and checked again",
             job_goal_.c_str(), d.note.c_str(), reshow.size());
      } else {
        logf(SD_WARNING, "camera check at %s: refinement not applied: %s", job_goal_.c_str(), d.note.c_str());
      }
    } else if (corr_.phase() == ProjectorCorrection::Phase::kApplied && job_corrected_) {
      corr_.verified();
      verifying = true;
      m.refinement_note =
          m.failed ? "checked at the refined pose: what failed is blanked" : "checked at the refined pose";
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
    logf(SD_WARNING, "camera check at %s blanked %zu item(s): %s", job_goal_.c_str(), now_hidden.size(),
         blanked.c_str());
  }
  check_goal_ = job_goal_;
  check_worst_mm_ = m.worst_error_mm;
  logf(SD_INFO, "camera check #%lld at %s: %d passed, %d failed, %d not found/in view, worst %.2f mm, %.1f ms%s%s",
       (long long)checks_run_, job_goal_.c_str(), m.passed, m.failed, m.not_found, m.worst_error_mm, m.check_time * 1e3,
       m.refined ? "" : ", not refined",
       current      ? ""
       : same_items ? " (the goal's projector correction changed since: nothing blanked)"
                    : " (the goal's items changed since: nothing blanked)");
  out_->layout_check(m);
  status_dirty_ = true;
}

}  // namespace bimprojd

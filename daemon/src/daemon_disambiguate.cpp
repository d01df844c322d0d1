// SPDX-License-Identifier: Apache-2.0
// Active disambiguation's hooks into the daemon (the logic is disambiguate.{hpp,cpp}; issue 12
// point 4): after an ambiguous attempt in MAPPING, drive to the viewpoint (in seen free space,
// within explore.* limits) where the hypotheses predict different observations, map there for
// disambiguate.settle_s, attempt again; the aligner's verified evidence decides. No
// distinguishing viewpoint, or disambiguate.max_moves used: stay ambiguous and say which
// hypotheses remain (log and STATUS last_error). The state stays MAPPING, so the projector gate
// keeps it dark; COMMAND stop ends it until `align` or `reset`.
#include "daemon.hpp"

#include <systemd/sd-daemon.h>

#include <algorithm>
#include <cmath>

#include "log.hpp"

namespace bimprojd {

void Daemon::step_disambiguate() {
  // The claim guard (align.claim_guard) needs where the robot has been since an ambiguous attempt,
  // whoever drives it; an accepted alignment ends what it holds.
  if (aligned_ && !cfg_.disambiguate.enable) disamb_.reset();
  else if (state_ == State::kMapping && odom_.have()) disamb_.observe(odom_.T_map_base());
  if (!cfg_.disambiguate.enable) return;
  if (state_ != State::kMapping || aligned_ || !site_map_ || !odom_.have()) {
    end_disambiguate(aligned_ ? "aligned" : std::string("state ") + state_name(state_), ExploreEnd::kMayResume);
    if (aligned_) disamb_.reset();
    return;
  }
  double T_map_lidar[16], sx = 0, sy = 0;
  bimproj_transform_compose(odom_.T_map_base(), T_base_lidar_, T_map_lidar);
  const bool have_scan = explorer_.scan_at(&sx, &sy);
  Explorer::Goal g;
  std::string note;
  switch (disamb_.step(now_us_, odom_.T_map_base(), stationary(), explorer_.free_range(), have_scan, sx, sy,
                       T_map_lidar[11], &g, &note)) {
    case Disambiguator::Action::kNone:
      if (!note.empty()) logf(SD_NOTICE, "disambiguating: %s", note.c_str());
      return;
    case Disambiguator::Action::kGoal: {
      send_map_goal(g);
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
      const std::string which = remaining_hypotheses();
      logf(SD_WARNING, "disambiguation ends, still ambiguous (%s): %zu hypotheses remain: %s", note.c_str(),
           disamb_.hypotheses().size(), which.c_str());
      set_error("ambiguous: " + which);
      return;
    }
  }
}

std::string Daemon::remaining_hypotheses() const {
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
  return describe_hypotheses(disamb_.hypotheses(), odom_.T_map_base(), region);
}

void Daemon::disambiguate_verdict(AlignmentResult* rp) {
  if (!cfg_.disambiguate.enable && !cfg_.disambiguate.guard) return;
  AlignmentResult& r = *rp;
  if (!r.ok) {
    if (r.outcome == kAlignAmbiguous) guard_zone_text_ = job_zone_text_;
    return disamb_.on_verdict(r.outcome == kAlignAmbiguous, r.contenders, job_T_map_base_);
  }
  if (disamb_.holds_ambiguity() && job_zone_text_ != guard_zone_text_ &&
      job_zone_text_.find("hint near") != std::string::npos) {
    // An operator's `align --near` hint the ambiguous attempt did not have is evidence of its own:
    // the aligner discarded the rivals it rules out. (A plan's zone arriving later is not: it may
    // hold the rival too, and the margin would rest on the same map.)
    logf(SD_INFO, "claim guard: the claim is held to a new zone (%s; the ambiguous attempt: %s): taken",
         job_zone_text_.empty() ? "whole site" : job_zone_text_.c_str(),
         guard_zone_text_.empty() ? "whole site" : guard_zone_text_.c_str());
  } else if (!vet_claim_or_hold(&r)) {
    return;
  }
  if (disamb_.moves() > 0)
    logf(SD_INFO, "disambiguation: aligned after %d viewpoint(s), %zu hypotheses told apart", disamb_.moves(),
         disamb_.hypotheses().size());
  end_disambiguate("aligned", ExploreEnd::kMayResume);
  disamb_.reset();
}

bool Daemon::vet_claim_or_hold(AlignmentResult* rp) {
  AlignmentResult& r = *rp;
  // After ambiguity, a claim must rest on a difference the robot could have seen: with every
  // viewpoint it mapped from predicting the same for the claim and a rival, the aligner's margin
  // is noise (sway, as-built deviations), and a wrong unit would put the layout on a wrong wall.
  double T_map_lidar[16];
  bimproj_transform_compose(odom_.T_map_base(), T_base_lidar_, T_map_lidar);
  AlignHypothesis ru;
  std::copy(r.T_bim_map_runner_up, r.T_bim_map_runner_up + 16, ru.T_bim_map);
  ru.score = r.runner_up;
  std::string why;
  if (disamb_.vet_claim(r.T_bim_map, r.has_runner_up ? &ru : nullptr, odom_.T_map_base(), T_map_lidar[11], &why))
    return true;
  r.ok = false;
  r.outcome = kAlignAmbiguous;
  AlignHypothesis claimed;
  std::copy(r.T_bim_map, r.T_bim_map + 16, claimed.T_bim_map);
  claimed.score = r.score;
  r.contenders = {claimed};
  if (r.has_runner_up) r.contenders.push_back(ru);
  disamb_.on_vetoed(r.contenders, job_T_map_base_);
  // STATUS last_error (automatic attempts) and the log say which hypotheses remain.
  r.message = "not claimed after ambiguity: " + why + "; hypotheses remaining: " + remaining_hypotheses();
  logf(SD_NOTICE, "claim guard: the aligner's claim is not taken: %s", why.c_str());
  return false;
}

void Daemon::end_disambiguate(const std::string& why, ExploreEnd how) {
  if (!disamb_.driving()) return;
  cancel_map_goal();
  logf(SD_INFO, "disambiguation ends (%s): NAV_GOAL %s cancelled after %d viewpoint(s)", why.c_str(),
       disamb_.goal().id.c_str(), disamb_.moves());
  disamb_.stop();
  if (how == ExploreEnd::kMayResume) disamb_.rearm();
}

}  // namespace bimprojd

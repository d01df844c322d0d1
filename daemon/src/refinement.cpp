// SPDX-License-Identifier: Apache-2.0
#include "refinement.hpp"

#include <cstdio>
#include <cstring>

#include "bimproj/bimproj.h"

namespace bimprojd {

void ProjectorCorrection::reset() {
  if (phase_ != Phase::kNone) ++epoch_;
  phase_ = Phase::kNone;
  bimproj_transform_identity(C_);
}

ProjectorCorrection::Decision ProjectorCorrection::decide(const bimproj::layout_check_t& m, double max_error_mm) {
  Decision d;
  char buf[240];
  if (!m.refined) {
    d.note = "no refined pose (" + (m.refine_reason.empty() ? std::string("not refined") : m.refine_reason) + ")";
    return d;
  }
  // The pose model must explain what the camera saw: a residual the refined pose leaves is light
  // it cannot move (a wrong plane, a bent wall, a display fault), and a correction fitted to it
  // would only spread that error.
  const double fit_limit = 0.5 * max_error_mm;
  if (!(m.worst_after_mm <= fit_limit)) {
    std::snprintf(buf, sizeof buf, "the refined pose leaves a sample %.2f mm off (more than %.2f mm): not a pose error",
                  m.worst_after_mm, fit_limit);
    d.note = buf;
    return d;
  }
  for (const auto& it : m.items)
    if (it.outcome == bimproj::layout_check_item_t::OUTCOME_FAILED && it.predicted_mm >= 0 &&
        it.predicted_mm <= fit_limit)
      d.reshow.insert(static_cast<uint32_t>(it.item_index));
  if (d.reshow.empty()) {
    std::snprintf(buf, sizeof buf, "the refined pose puts no failed item within %.2f mm", fit_limit);
    d.note = buf;
    return d;
  }
  std::snprintf(buf, sizeof buf, "applied: %.1f mm / %.3f deg, worst residual %.2f mm at the refined pose%s",
                1e3 * m.correction_m, m.correction_deg, m.worst_after_mm,
                m.observable ? "" : " (pose directions these items do not constrain left as they were)");
  d.note = buf;
  d.apply = true;
  return d;
}

void ProjectorCorrection::apply(const double T_frame[16], const double T_refined[16]) {
  double inv[16];
  bimproj_transform_inverse(T_frame, inv);
  bimproj_transform_compose(inv, T_refined, C_);
  phase_ = Phase::kApplied;
  ++epoch_;
}

}  // namespace bimprojd

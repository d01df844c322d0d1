// SPDX-License-Identifier: Apache-2.0
// The work-zone prior of an alignment attempt (DESIGN.md §4.3 "Work zone"): the plan's zone
// (align.zone = plan) and an operator's hint from the signed `align` command
// (`near=SPACE|x,y[,yaw_deg]`, `radius=R`), as the AlignZone libcore holds hypotheses to.
#pragma once

#include <string>
#include <vector>

#include <bimproj/plan_t.hpp>

#include "localizer.hpp"

namespace bimprojd {

/// An operator's hint, parsed from the align command's key=value arguments.
struct AlignHint {
  bool set = false;
  std::string near;       ///< as given (for the log)
  bool at_point = false;  ///< x,y given (else a zone region named by guid or name)
  double x = 0, y = 0;    ///< [m, bim]
  bool has_yaw = false;
  double yaw = 0;       ///< [rad, bim]
  double radius = 2.0;  ///< [m]
  std::string region;   ///< guid or name of a plan zone region
};

/// Parses `near=...` and `radius=...` (other keys are refused: a typo must not widen the search).
/// No `near` = no hint (`set` false). Returns false with a one-line reason on bad input.
bool parse_align_hint(const std::vector<std::string>& args, AlignHint* out, std::string* why);

/// The zone of one attempt. `plan` may be null (none received, or for another site); `use_plan`
/// is align.zone = plan. A hint naming a region the plan has not is an error (false, `why`).
bool build_align_zone(bool use_plan, const bimproj::plan_t* plan, const AlignHint& hint, double yaw_tolerance,
                      bool have_robot, const double T_map_base[16], AlignZone* out, std::string* why);

/// Convex hull of x y pairs grown by `margin` (>= 0) [m], counter-clockwise, as x y pairs.
std::vector<double> grown_convex_hull(const std::vector<double>& xy, double margin);

}  // namespace bimprojd

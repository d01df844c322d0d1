// SPDX-License-Identifier: Apache-2.0
// Navigation goals (paper §3.1.2): stand poses on the floor from which the projector sees
// the targets' outlines, collision-free, with a clear line of sight, scored by distance and
// obliqueness; split into several goals when one pose cannot serve every object.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/error.hpp"
#include "planning/bases.hpp"
#include "planning/reason.hpp"
#include "planning/scene.hpp"
#include "planning/settings.hpp"

namespace bimproj::planning {

/// Overall result of a goal search. Values equal BIMPROJ_GOALS_*.
enum Outcome : int32_t {
  kOutcomeComplete = 0,      ///< every object with a base is served by a goal
  kOutcomePartial = 1,       ///< some objects are served, others are not (see their reasons)
  kOutcomeNoneServed = 2,    ///< free samples exist but none serves any object
  kOutcomeNoFreeSample = 3,  ///< the robot footprint collides at every sample and yaw
  kOutcomeNoTargets = 4,     ///< no projection object has a base surface
};

struct Goal {
  double x = 0, y = 0, yaw = 0;  ///< bim frame [m, rad] (base frame on the floor)
  /// Body pitch about the base y axis [rad] (right-handed: positive = nose down), within
  /// [pitch_min, pitch_max]: T_bim_base = Trans(x, y, floor) · Rz(yaw) · Ry(pitch).
  double pitch = 0;
  double score = 0;  ///< 0.5 mean distance / max_distance + 0.5 mean incidence / max_incidence; lower is better
  std::vector<uint32_t> objects;  ///< indices into the base-search object list
  size_t sample = 0;              ///< the sample it came from
};

struct Sample {
  double x = 0, y = 0;         ///< bim [m]
  double yaw = 0;              ///< most central collision-free yaw serving its objects, NaN if none [rad]
  int32_t status = kReasonOk;  ///< OK if it serves at least one object on its own
  int32_t goal = -1;           ///< goal index when this sample became a goal
};

struct GoalPlan {
  int32_t outcome = kOutcomeNoTargets;
  std::string message;
  double floor_z = 0;             ///< bim [m]
  std::vector<double> region_xy;  ///< feasible region rings, bim xy [m]
  std::vector<uint32_t> region_rings;
  std::vector<Goal> goals;  ///< in travel order
  std::vector<Sample> samples;
  std::vector<int32_t> sample_object;  ///< samples x objects reasons, row-major
  std::vector<int32_t> object_reason;  ///< per object: OK if served, else the furthest stage it reached
  std::vector<int32_t> object_goal;    ///< per object: goal index or -1
  /// per object: 1 when served only at the exact goal pose (no stand keeps it in the frame over
  /// the stopping tolerance: a real stop may clip it), else 0
  std::vector<uint8_t> object_at_edge;
};

/// Plans goals for `objects` (from find_bases on the same scene). Errors: OUT_OF_RANGE when
/// the grid would exceed max_samples; STATE when the floor cannot be found (set floor_z).
Error plan_goals(const Scene& scene, const std::vector<ObjectBases>& objects, const GoalSettings& settings,
                 GoalPlan* out);

}  // namespace bimproj::planning

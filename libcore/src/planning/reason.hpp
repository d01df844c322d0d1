// SPDX-License-Identifier: Apache-2.0
// Why the goal search rejected a sample or an object (goals.hpp), shared by its stages.
#pragma once

#include <cstdint>

namespace bimproj::planning {

/// Why a sample or an object was rejected. Values equal BIMPROJ_REASON_*.
enum Reason : int32_t {
  kReasonOk = 0,
  kReasonColliding = 1,   ///< robot footprint hits an obstacle (at every yaw that would view it)
  kReasonOutOfView = 2,   ///< no yaw puts the whole outline inside the projector's field of view
  kReasonOccluded = 3,    ///< an element blocks the line of sight
  kReasonTooOblique = 4,  ///< incidence above max_incidence, or the projector behind the surface
  kReasonTooFar = 5,      ///< projector-to-target distance above max_distance
  kReasonNoBase = 6,      ///< the object has no base surface (objects only)
};
constexpr int kReasonCount = 7;

}  // namespace bimproj::planning

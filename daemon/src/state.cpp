// SPDX-License-Identifier: Apache-2.0
#include "state.hpp"

#include <bimproj/status_t.hpp>

namespace bimprojd {

// STATUS carries the state as it is: each value must equal its LCM constant.
static_assert(bimproj::status_t::STATE_IDLE == static_cast<int>(State::kIdle) &&
                  bimproj::status_t::STATE_MAPPING == static_cast<int>(State::kMapping) &&
                  bimproj::status_t::STATE_ALIGNED == static_cast<int>(State::kAligned) &&
                  bimproj::status_t::STATE_NAVIGATING == static_cast<int>(State::kNavigating) &&
                  bimproj::status_t::STATE_RELOCALIZING == static_cast<int>(State::kRelocalizing) &&
                  bimproj::status_t::STATE_PROJECTING == static_cast<int>(State::kProjecting) &&
                  bimproj::status_t::STATE_FAULT == static_cast<int>(State::kFault),
              "State drifted from status_t.STATE_*");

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

State resting_state(bool aligned, bool have_site_map) {
  if (aligned) return State::kAligned;
  return have_site_map ? State::kMapping : State::kIdle;
}

}  // namespace bimprojd

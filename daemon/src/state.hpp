// SPDX-License-Identifier: Apache-2.0
// The daemon's states (lcmtypes/status_t.lcm STATE_*; static_asserts in state.cpp) and the
// rules that need nothing but the state and a few facts, so that they can be tested alone.
#pragma once

#include <cstdint>

namespace bimprojd {

enum class State : int8_t {
  kIdle = 0,
  kMapping = 1,
  kAligned = 2,
  kNavigating = 3,
  kRelocalizing = 4,
  kProjecting = 5,
  kFault = 6
};
const char* state_name(State s);

/// Where stop, blank, the end of a goal and faults return to: ALIGNED with an alignment,
/// else MAPPING with a site map, else IDLE.
State resting_state(bool aligned, bool have_site_map);

/// At a stand: the robot has arrived and the projector may be powered (re-localising or projecting).
inline bool at_stand(State s) { return s == State::kRelocalizing || s == State::kProjecting; }
/// Moving to or working at a stand: the manual `align` and the `run` command must wait for a `stop`.
inline bool busy_at_goal(State s) { return s == State::kNavigating || at_stand(s); }

}  // namespace bimprojd

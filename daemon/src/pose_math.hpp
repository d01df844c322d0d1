// SPDX-License-Identifier: Apache-2.0
// Angles of a rigid 4x4 transform (row-major, as bimproj.h), for the stand-pose checks of the state
// machine and the commands.
#pragma once

#include <algorithm>
#include <cmath>

namespace bimprojd {

inline double yaw_of(const double T[16]) { return std::atan2(T[4], T[0]); }
// Body pitch of R = Rz(yaw) · Ry(pitch) · (small roll): -R[2][0] = sin(pitch), about base y,
// positive = nose down; meaningful in a gravity-aligned parent (map, bim).
inline double pitch_of(const double T[16]) { return std::asin(std::clamp(-T[8], -1.0, 1.0)); }
inline double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

}  // namespace bimprojd

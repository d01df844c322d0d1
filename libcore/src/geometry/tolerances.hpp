// SPDX-License-Identifier: Apache-2.0
// Tolerances and input limits shared by several components (one value each, one reason).
#pragma once

#include <cstddef>

namespace bimproj {

/// Rigidity tolerance of a transform passed in through the C API (max |R^T R - I| and last-row
/// deviation, see transform_from_array): tolerates float round-off from other tools, refuses a
/// scaled or sheared matrix.
constexpr double kRigidTol = 1e-6;

/// An in-plane basis takes z as its helper axis when the normal's |z| is below this, else x:
/// the helper is then never within 25 deg of the normal (|helper x n| >= 0.43).
constexpr double kHelperAxisMaxAbsZ = 0.9;

/// Most vertices an outline passed to the renderer or the camera check may have (a guard on
/// input sizes; the messages say "too many outline vertices").
constexpr size_t kMaxOutlineVertices = size_t{1} << 24;

}  // namespace bimproj

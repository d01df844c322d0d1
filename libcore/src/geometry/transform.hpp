// SPDX-License-Identifier: Apache-2.0
// Rigid transforms at the edge of the C API: row-major double[16] <-> Eigen::Isometry3d.
#pragma once

#include <Eigen/Geometry>

#include "core/error.hpp"

namespace bimproj {

/// Row-major 4x4 array to Eigen; checks finiteness and rigidity within `tol`.
Error transform_from_array(const double* T, double tol, Eigen::Isometry3d* out);

/// Eigen to row-major 4x4 array (exact last row 0 0 0 1).
void transform_to_array(const Eigen::Isometry3d& T, double* out);

/// Re-orthonormalise a nearly rigid rotation (after composing many transforms).
Eigen::Isometry3d orthonormalized(const Eigen::Isometry3d& T);

/// Angle [rad] of the relative rotation and distance [m] of the relative translation.
void transform_distance(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B, double* angle, double* dist);

}  // namespace bimproj

// SPDX-License-Identifier: Apache-2.0
// C API of rigid transforms: thin checks around geometry/transform.
#include <cmath>

#include "bimproj/bimproj.h"
#include "geometry/tolerances.hpp"
#include "geometry/transform.hpp"

using bimproj::kRigidTol;  // composing inputs: tolerate float round-off from other tools
using bimproj::transform_from_array;
using bimproj::transform_to_array;

namespace {
// A quaternion shorter than this has no rotation to normalise to.
constexpr double kMinQuaternionNorm = 1e-9;
}  // namespace

extern "C" {

bimproj_status bimproj_transform_identity(double T[16]) {
  if (!T) return BIMPROJ_E_INVALID_ARGUMENT;
  transform_to_array(Eigen::Isometry3d::Identity(), T);
  return BIMPROJ_OK;
}

bimproj_status bimproj_transform_from_quaternion(const double t[3], const double q[4], double T[16]) {
  if (!t || !q || !T) return BIMPROJ_E_INVALID_ARGUMENT;
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(t[i])) return BIMPROJ_E_NOT_FINITE;
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(q[i])) return BIMPROJ_E_NOT_FINITE;
  Eigen::Quaterniond qq(q[0], q[1], q[2], q[3]);
  if (qq.norm() < kMinQuaternionNorm) return BIMPROJ_E_GEOMETRY;
  Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  I.linear() = qq.normalized().toRotationMatrix();
  I.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  transform_to_array(I, T);
  return BIMPROJ_OK;
}

bimproj_status bimproj_transform_to_quaternion(const double T[16], double t[3], double q[4]) {
  if (!T || !t || !q) return BIMPROJ_E_INVALID_ARGUMENT;
  Eigen::Isometry3d I;
  if (auto e = transform_from_array(T, kRigidTol, &I)) return e.status;
  Eigen::Quaterniond qq(I.linear());
  qq.normalize();
  if (qq.w() < 0) qq.coeffs() *= -1.0;  // one canonical sign: w >= 0
  q[0] = qq.w();
  q[1] = qq.x();
  q[2] = qq.y();
  q[3] = qq.z();
  for (int i = 0; i < 3; ++i) t[i] = I.translation()[i];
  return BIMPROJ_OK;
}

bimproj_status bimproj_transform_from_xyz_rpy(const double xyz[3], const double rpy[3], double T[16]) {
  if (!xyz || !rpy || !T) return BIMPROJ_E_INVALID_ARGUMENT;
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(xyz[i]) || !std::isfinite(rpy[i])) return BIMPROJ_E_NOT_FINITE;
  Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  I.linear() =
      (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  I.translation() = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
  transform_to_array(I, T);
  return BIMPROJ_OK;
}

bimproj_status bimproj_transform_validate(const double T[16], double tol) {
  if (!T || !(tol >= 0.0) || !std::isfinite(tol)) return BIMPROJ_E_INVALID_ARGUMENT;
  Eigen::Isometry3d I;
  return transform_from_array(T, tol, &I).status;
}

bimproj_status bimproj_transform_compose(const double T_a_b[16], const double T_b_c[16], double T_a_c[16]) {
  if (!T_a_b || !T_b_c || !T_a_c) return BIMPROJ_E_INVALID_ARGUMENT;
  Eigen::Isometry3d A, B;
  if (auto e = transform_from_array(T_a_b, kRigidTol, &A)) return e.status;
  if (auto e = transform_from_array(T_b_c, kRigidTol, &B)) return e.status;
  transform_to_array(bimproj::orthonormalized(A * B), T_a_c);
  return BIMPROJ_OK;
}

bimproj_status bimproj_transform_inverse(const double T_a_b[16], double T_b_a[16]) {
  if (!T_a_b || !T_b_a) return BIMPROJ_E_INVALID_ARGUMENT;
  Eigen::Isometry3d A;
  if (auto e = transform_from_array(T_a_b, kRigidTol, &A)) return e.status;
  transform_to_array(A.inverse(Eigen::Isometry), T_b_a);
  return BIMPROJ_OK;
}

bimproj_status bimproj_transform_apply(const double T_a_b[16], const double* p_b, size_t n, double* p_a) {
  if (!T_a_b || (n > 0 && (!p_b || !p_a))) return BIMPROJ_E_INVALID_ARGUMENT;
  Eigen::Isometry3d A;
  if (auto e = transform_from_array(T_a_b, kRigidTol, &A)) return e.status;
  for (size_t i = 0; i < 3 * n; ++i)
    if (!std::isfinite(p_b[i])) return BIMPROJ_E_NOT_FINITE;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d q = A * Eigen::Vector3d(p_b[3 * i], p_b[3 * i + 1], p_b[3 * i + 2]);
    p_a[3 * i] = q.x();
    p_a[3 * i + 1] = q.y();
    p_a[3 * i + 2] = q.z();
  }
  return BIMPROJ_OK;
}

bimproj_status bimproj_transform_distance(const double T1[16], const double T2[16], double* angle_rad,
                                          double* translation_m) {
  if (!T1 || !T2 || !angle_rad || !translation_m) return BIMPROJ_E_INVALID_ARGUMENT;
  Eigen::Isometry3d A, B;
  if (auto e = transform_from_array(T1, kRigidTol, &A)) return e.status;
  if (auto e = transform_from_array(T2, kRigidTol, &B)) return e.status;
  bimproj::transform_distance(A, B, angle_rad, translation_m);
  return BIMPROJ_OK;
}

}  // extern "C"

// SPDX-License-Identifier: Apache-2.0
#include "geometry/transform.hpp"

#include <cmath>
#include <string>

namespace bimproj {

Error transform_from_array(const double* T, double tol, Eigen::Isometry3d* out) {
  for (int i = 0; i < 16; ++i) {
    if (!std::isfinite(T[i]))
      return make_error(BIMPROJ_E_NOT_FINITE, "transform element " + std::to_string(i) + " is not finite");
  }
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = T[4 * r + c];
  if (std::abs(M(3, 0)) > tol || std::abs(M(3, 1)) > tol || std::abs(M(3, 2)) > tol || std::abs(M(3, 3) - 1.0) > tol)
    return make_error(BIMPROJ_E_GEOMETRY, "transform's last row is not (0, 0, 0, 1)");
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho > tol)
    return make_error(BIMPROJ_E_GEOMETRY,
                      "transform's rotation is not orthonormal (error " + std::to_string(ortho) + ")");
  if (R.determinant() < 0) return make_error(BIMPROJ_E_GEOMETRY, "transform's rotation is a reflection (det < 0)");
  Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  I.linear() = R;
  I.translation() = M.topRightCorner<3, 1>();
  *out = I;
  return Error::ok();
}

void transform_to_array(const Eigen::Isometry3d& T, double* out) {
  const Eigen::Matrix4d M = T.matrix();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) out[4 * r + c] = M(r, c);
  out[12] = out[13] = out[14] = 0.0;
  out[15] = 1.0;
}

Eigen::Isometry3d orthonormalized(const Eigen::Isometry3d& T) {
  Eigen::Isometry3d out = T;
  out.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
  return out;
}

void transform_distance(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B, double* angle, double* dist) {
  const Eigen::Isometry3d D = A.inverse() * B;
  const Eigen::AngleAxisd aa(D.linear());
  if (angle) *angle = std::abs(aa.angle());
  if (dist) *dist = (A.translation() - B.translation()).norm();
}

}  // namespace bimproj

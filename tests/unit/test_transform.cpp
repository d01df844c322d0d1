// SPDX-License-Identifier: Apache-2.0
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "geometry/transform.hpp"

namespace {

Eigen::Isometry3d random_pose(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
  T.translation() = 1e5 * Eigen::Vector3d(u(rng), u(rng), u(rng));  // georeferenced magnitudes
  return T;
}

}  // namespace

TEST(Transform, ArrayRoundTripIsExact) {
  std::mt19937 rng(7);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Isometry3d T = random_pose(rng);
    double a[16];
    bimproj::transform_to_array(T, a);
    Eigen::Isometry3d back;
    ASSERT_FALSE(bimproj::transform_from_array(a, 1e-9, &back));
    EXPECT_TRUE(back.isApprox(T, 1e-15));
  }
}

TEST(Transform, RejectsNonRigid) {
  double a[16];
  bimproj::transform_to_array(Eigen::Isometry3d::Identity(), a);
  a[0] = 2.0;  // scale
  Eigen::Isometry3d T;
  EXPECT_EQ(bimproj::transform_from_array(a, 1e-6, &T).status, BIMPROJ_E_GEOMETRY);
  bimproj::transform_to_array(Eigen::Isometry3d::Identity(), a);
  a[0] = -1.0;
  a[5] = -1.0;
  a[10] = -1.0;  // orthonormal but a reflection
  EXPECT_EQ(bimproj::transform_from_array(a, 1e-6, &T).status, BIMPROJ_E_GEOMETRY);
  bimproj::transform_to_array(Eigen::Isometry3d::Identity(), a);
  a[3] = NAN;
  EXPECT_EQ(bimproj::transform_from_array(a, 1e-6, &T).status, BIMPROJ_E_NOT_FINITE);
  bimproj::transform_to_array(Eigen::Isometry3d::Identity(), a);
  a[12] = 0.5;
  EXPECT_EQ(bimproj::transform_from_array(a, 1e-6, &T).status, BIMPROJ_E_GEOMETRY);
}

TEST(Transform, DistanceOfKnownOffset) {
  Eigen::Isometry3d A = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d B = A;
  B.rotate(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  B.translation() = Eigen::Vector3d(3, 4, 0);
  double ang, d;
  bimproj::transform_distance(A, B, &ang, &d);
  EXPECT_NEAR(ang, 0.3, 1e-12);
  EXPECT_NEAR(d, 5.0, 1e-12);
}

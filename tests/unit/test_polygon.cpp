// SPDX-License-Identifier: Apache-2.0
#include <gtest/gtest.h>

#include "geometry/polygon.hpp"

using bimproj::Plane;
using bimproj::Polygon3;

namespace {

Polygon3 square(double s, const Eigen::Vector3d& o = Eigen::Vector3d::Zero()) {
  Polygon3 p;
  p.vertices = {o, o + Eigen::Vector3d(s, 0, 0), o + Eigen::Vector3d(s, s, 0), o + Eigen::Vector3d(0, s, 0)};
  return p;
}

}  // namespace

TEST(Polygon, FitsPlaneAndAreaFarFromOrigin) {
  // 5e5 m east: the Newell sum relative to the first vertex keeps full precision.
  const Eigen::Vector3d o(5e5, -3e5, 12.0);
  Polygon3 p = square(2.0, o);
  Plane pl;
  double area = 0;
  ASSERT_FALSE(bimproj::fit_polygon_plane(p, 1e-6, &pl, &area));
  EXPECT_NEAR(area, 4.0, 1e-9);
  EXPECT_NEAR(pl.normal.z(), 1.0, 1e-12);
  EXPECT_NEAR(pl.offset, 12.0, 1e-9);
}

TEST(Polygon, NormalFollowsWinding) {
  Polygon3 p = square(1.0);
  std::reverse(p.vertices.begin(), p.vertices.end());
  Plane pl;
  ASSERT_FALSE(bimproj::fit_polygon_plane(p, 1e-6, &pl, nullptr));
  EXPECT_NEAR(pl.normal.z(), -1.0, 1e-12);
}

TEST(Polygon, RejectsDegenerateAndNonPlanar) {
  Polygon3 line;
  line.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  Plane pl;
  EXPECT_EQ(bimproj::fit_polygon_plane(line, 1e-3, &pl, nullptr).status, BIMPROJ_E_GEOMETRY);
  Polygon3 bent = square(1.0);
  bent.vertices[2].z() = 0.1;
  EXPECT_EQ(bimproj::fit_polygon_plane(bent, 0.01, &pl, nullptr).status, BIMPROJ_E_GEOMETRY);
  Polygon3 two;
  two.vertices = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_EQ(bimproj::fit_polygon_plane(two, 0.01, &pl, nullptr).status, BIMPROJ_E_INVALID_ARGUMENT);
  Polygon3 nan = square(1.0);
  nan.vertices[1].x() = NAN;
  EXPECT_EQ(bimproj::fit_polygon_plane(nan, 0.01, &pl, nullptr).status, BIMPROJ_E_NOT_FINITE);
  Polygon3 badring = square(1.0);
  badring.ring_start = {0, 2};  // second ring of 2 vertices
  EXPECT_EQ(bimproj::fit_polygon_plane(badring, 0.01, &pl, nullptr).status, BIMPROJ_E_INVALID_ARGUMENT);
}

TEST(Polygon, DistanceInsideOutsideAndInHole) {
  Polygon3 p = square(4.0);
  // hole [1,3]^2
  for (auto v :
       {Eigen::Vector3d(1, 1, 0), Eigen::Vector3d(1, 3, 0), Eigen::Vector3d(3, 3, 0), Eigen::Vector3d(3, 1, 0)})
    p.vertices.push_back(v);
  p.ring_start = {0, 4};
  Plane pl;
  ASSERT_FALSE(bimproj::fit_polygon_plane(p, 1e-6, &pl, nullptr));
  EXPECT_NEAR(bimproj::distance_to_polygon(p, pl, {0.5, 0.5, 2.0}), 2.0, 1e-12);  // above solid part
  EXPECT_NEAR(bimproj::distance_to_polygon(p, pl, {2.0, 2.0, 0.0}), 1.0, 1e-12);  // centre of hole
  EXPECT_NEAR(bimproj::distance_to_polygon(p, pl, {7.0, 0.0, 4.0}), 5.0, 1e-12);  // outside corner
}

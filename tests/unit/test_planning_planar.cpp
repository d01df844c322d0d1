// SPDX-License-Identifier: Apache-2.0
// 2-D unions and areas behind the layout outlines.
#include <gtest/gtest.h>

#include "planning/planar.hpp"

using bimproj::planning::intersection_area;
using bimproj::planning::Region2;
using bimproj::planning::union_polygons;
using bimproj::planning::union_triangles;
using V = Eigen::Vector2d;

TEST(PlanningPlanar, TwoTrianglesMakeOneSquare) {
  // Opposite orientations on purpose: the union must not depend on winding.
  const Region2 r = union_triangles({V(0, 0), V(1, 0), V(1, 1), V(0, 0), V(0, 1), V(1, 1)});
  ASSERT_EQ(r.ring_count(), 1u);
  EXPECT_EQ(r.points.size(), 4u);  // the diagonal is gone
  EXPECT_FALSE(r.is_hole[0]);
  EXPECT_NEAR(r.area(), 1.0, 1e-9);
  EXPECT_NEAR((r.centroid() - V(0.5, 0.5)).norm(), 0.0, 1e-9);
}

TEST(PlanningPlanar, DegenerateTrianglesVanish) {
  const Region2 r = union_triangles({V(0, 0), V(1, 0), V(2, 0)});
  EXPECT_TRUE(r.empty());
  EXPECT_EQ(r.area(), 0.0);
}

TEST(PlanningPlanar, FrameAroundAHoleKeepsTheHole) {
  // Four bars around the unit square [1,2]^2.
  const Region2 r = union_polygons({{V(0, 0), V(3, 0), V(3, 1), V(0, 1)},
                                    {V(0, 2), V(3, 2), V(3, 3), V(0, 3)},
                                    {V(0, 0), V(1, 0), V(1, 3), V(0, 3)},
                                    {V(2, 0), V(3, 0), V(3, 3), V(2, 3)}});
  ASSERT_EQ(r.ring_count(), 2u);
  EXPECT_FALSE(r.is_hole[0]);
  EXPECT_TRUE(r.is_hole[1]);
  EXPECT_NEAR(r.area(), 8.0, 1e-9);
  EXPECT_TRUE(r.contains(V(0.5, 0.5)));
  EXPECT_FALSE(r.contains(V(1.5, 1.5)));  // in the hole
  EXPECT_TRUE(r.contains(V(1.0, 1.5)));   // on the hole's edge counts as inside
  EXPECT_FALSE(r.contains(V(4, 4)));
  EXPECT_NEAR((r.centroid() - V(1.5, 1.5)).norm(), 0.0, 1e-9);
}

TEST(PlanningPlanar, IntersectionArea) {
  const Region2 a = union_polygons({{V(0, 0), V(2, 0), V(2, 2), V(0, 2)}});
  const Region2 b = union_polygons({{V(1, 1), V(3, 1), V(3, 3), V(1, 3)}});
  EXPECT_NEAR(intersection_area(a, b), 1.0, 1e-9);
  const Region2 c = union_polygons({{V(5, 5), V(6, 5), V(6, 6)}});
  EXPECT_EQ(intersection_area(a, c), 0.0);
}

TEST(PlanningPlanar, ManyTouchingTrianglesUniteWithoutCracks) {
  // A 20 x 20 fan-triangulated grid: the union is exactly the square, one ring.
  std::vector<V> tris;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) {
      const double x = 0.013 * i, y = 0.017 * j;
      tris.insert(tris.end(), {V(x, y), V(x + 0.013, y), V(x + 0.013, y + 0.017)});
      tris.insert(tris.end(), {V(x, y), V(x + 0.013, y + 0.017), V(x, y + 0.017)});
    }
  const Region2 r = union_triangles(tris);
  ASSERT_EQ(r.ring_count(), 1u);
  EXPECT_EQ(r.points.size(), 4u);
  EXPECT_NEAR(r.area(), 0.26 * 0.34, 1e-9);
}

// SPDX-License-Identifier: Apache-2.0
// The planning scene's ray casts (line of sight, floor search) are the simulator's BVH casts:
// the planner and the sim's light must give the same answer for every ray, grazing ones included.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "planning/scene.hpp"
#include "planning_scenes.hpp"
#include "sim/bvh.hpp"

namespace pl = bimproj::planning;
using bimproj::sim::RayHit;
using bimproj::sim::TriangleBvh;
using Eigen::Vector3d;
using planning_test::MeshData;

namespace {

// The sim's view of the same elements: one BVH over their triangles in the bim frame, the
// element index per triangle, exactly as the light and the LiDAR build it.
TriangleBvh sim_bvh(const std::vector<MeshData>& meshes, uint32_t role_mask) {
  std::vector<double> v;
  std::vector<uint32_t> t, elem;
  for (uint32_t i = 0; i < meshes.size(); ++i) {
    const MeshData& m = meshes[i];
    if (!(m.role & role_mask) || (m.role & planning_test::kProj)) continue;
    const auto base = static_cast<uint32_t>(v.size() / 3);
    v.insert(v.end(), m.v.begin(), m.v.end());
    for (size_t k = 0; k < m.t.size(); ++k) t.push_back(base + m.t[k]);
    for (size_t k = 0; k < m.t.size() / 3; ++k) elem.push_back(i);
  }
  TriangleBvh bvh;
  EXPECT_FALSE(TriangleBvh::build(v.data(), v.size() / 3, t.data(), elem.size(), elem.data(), &bvh));
  return bvh;
}

void add_all(pl::Scene* scene, const std::vector<MeshData>& meshes) {
  for (const auto& m : meshes) {
    const auto e =
        scene->add_element(m.guid, m.label, m.role, m.v.data(), m.v.size() / 3, m.t.data(), m.t.size() / 3, nullptr);
    ASSERT_FALSE(e) << e.message;
  }
}

}  // namespace

// A ray skimming a floor triangle at 1e-15 rad crosses it at t = 1. The planner's former
// Möller–Trumbore called any ray with |det| < 1e-14 |e1| |e2| |d| parallel and let it through,
// while the light's exact test (det == 0 only) stops it: the line of sight saw through a surface
// that shadows the light. Both now cast on the one BVH.
TEST(PlanningRays, GrazingRayIsBlockedAsTheLightSeesIt) {
  const std::vector<MeshData> meshes = {
      {"floor", "IfcSlab", planning_test::kCand | planning_test::kObst, {0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2}}};
  pl::Scene scene;
  add_all(&scene, meshes);
  const Vector3d a(-0.5, 0.25, 1e-15), b(1.5, 0.25, -1e-15);  // bim frame
  const Vector3d dir = (b - a).normalized();

  // The case lies in the old gap: not exactly parallel, but under the old relative epsilon.
  const Vector3d e1(1, 0, 0), e2(0, 1, 0);
  const double det = e1.dot(dir.cross(e2));
  ASSERT_NE(det, 0.0);
  ASSERT_LT(std::abs(det), 1e-14 * e1.norm() * e2.norm() * dir.norm());

  const TriangleBvh bvh = sim_bvh(meshes, 3u);
  RayHit light;
  ASSERT_TRUE(bvh.intersect(a, dir, 0.0, (b - a).norm(), &light));  // the light's shadow ray stops here
  EXPECT_NEAR(light.t, 1.0, 1e-12);
  size_t hit = 99;
  EXPECT_TRUE(scene.segment_blocked(a - scene.origin(), b - scene.origin(), 3u, &hit));
  EXPECT_EQ(hit, 0u);
  double t = 0;
  ASSERT_TRUE(scene.raycast(a - scene.origin(), dir, 2.0, 3u, &t, nullptr));
  EXPECT_NEAR(t, light.t, 1e-12);
  // Exactly in the plane (det == 0) neither sees the triangle.
  const Vector3d a0(-0.5, 0.25, 0.0), b0(1.5, 0.25, 0.0);
  EXPECT_FALSE(bvh.intersect(a0, (b0 - a0).normalized(), 0.0, 2.0, &light));
  EXPECT_FALSE(scene.segment_blocked(a0 - scene.origin(), b0 - scene.origin(), 3u, nullptr));
}

// Random segments in the lab room, a third of them starting 1e-12..1e-3 m above the floor or off
// the south wall and skimming it: the planner's answer is the sim's, per role mask. The room sits
// near the origin so that 1e-12 m is still far above the coordinates' rounding in either frame
// (the planner's scene-local one, the sim's bim one); georeferenced precision is
// SimBvh.GeoreferencedCoordinatesKeepPrecision and PlanningGoals.TranslationDoesNotChangeTheGoal.
TEST(PlanningRays, LineOfSightAgreesWithTheSimsBvh) {
  const std::array<double, 3> shift = {0.5, -0.25, 0.0};
  std::vector<MeshData> meshes = planning_test::lab_room(shift);
  meshes.push_back(
      planning_test::box("column", "IfcColumn", planning_test::kObst, {1.8, 1.3, 0.0}, {2.2, 1.7, 2.7}, shift));
  pl::Scene scene;
  add_all(&scene, meshes);
  const Vector3d s(shift[0], shift[1], shift[2]);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ux(0.05, 3.95), uy(0.05, 2.95), uz(0.05, 2.65), ue(-12, -3), un(-1, 1);
  for (uint32_t mask : {3u, 1u, 2u}) {
    const TriangleBvh bvh = sim_bvh(meshes, mask);
    int blocked = 0;
    for (int i = 0; i < 3000; ++i) {
      Vector3d a(ux(rng), uy(rng), uz(rng)), b(ux(rng), uy(rng), uz(rng));
      if (i % 3 == 0) {  // skim the floor (z = 0) or the south wall face (y = 0) from just above it
        const double eps = std::pow(10.0, ue(rng)), len = 2.0 + un(rng);
        if (i % 2) {
          a = Vector3d(ux(rng), uy(rng), eps);
          b = a + len * Vector3d(un(rng), un(rng), -eps).normalized();
        } else {
          a = Vector3d(ux(rng), eps, uz(rng));
          b = a + len * Vector3d(un(rng), -eps, un(rng)).normalized();
        }
      }
      a += s;
      b += s;
      const double len = (b - a).norm();
      RayHit h;
      const bool sim = bvh.intersect(a, (b - a) / len, 0.0, len, &h);
      size_t el = 999;
      const Vector3d al = a - scene.origin(), bl = b - scene.origin();
      const bool plan = scene.segment_blocked(al, bl, mask, &el);
      ASSERT_EQ(plan, sim) << "mask " << mask << " ray " << i;
      if (!sim) continue;
      ++blocked;
      EXPECT_EQ(el, h.element);
      double t = 0;  // the floor search's cast: the same hit along the same ray
      const double ll = (bl - al).norm();
      ASSERT_TRUE(scene.raycast(al, (bl - al) / ll, ll, mask, &t, nullptr)) << "mask " << mask << " ray " << i;
      // Where a grazing ray meets the surface is ill-conditioned (a rounding of 1e-16 m across
      // the surface moves it by 1e-16 / angle along the ray): compare t on the others.
      if (i % 3 != 0) { EXPECT_NEAR(t, h.t, 1e-9) << "mask " << mask << " ray " << i; }
    }
    EXPECT_GT(blocked, 300) << "mask " << mask;  // the test must exercise hits, not only misses
  }
}

// The BVH is built once per scene revision: an element added after a cast is seen by the next one.
TEST(PlanningRays, AddedElementIsSeenByTheNextCast) {
  pl::Scene scene;
  add_all(&scene, {planning_test::box("floor", "IfcSlab", planning_test::kCand, {0, 0, -0.2}, {4, 3, 0})});
  const Vector3d a(1, 1.5, 1), b(3, 1.5, 1);
  EXPECT_FALSE(scene.segment_blocked(a - scene.origin(), b - scene.origin(), 3u, nullptr));
  add_all(&scene, {planning_test::box("column", "IfcColumn", planning_test::kObst, {1.9, 1.4, 0}, {2.1, 1.6, 2.7})});
  size_t hit = 0;
  EXPECT_TRUE(scene.segment_blocked(a - scene.origin(), b - scene.origin(), 3u, &hit));
  EXPECT_EQ(hit, 1u);
  EXPECT_FALSE(scene.segment_blocked(a - scene.origin(), b - scene.origin(), 1u, nullptr));  // candidates only
}

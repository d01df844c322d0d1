// SPDX-License-Identifier: Apache-2.0
// The goal search's stage units on their own (planning/targets.hpp, planning/stands.hpp):
// the targets of the lab room's objects, the candidate stands around them, the pitch ladder,
// the robot body's collision shapes (planning/body.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "planning/bases.hpp"
#include "planning/body.hpp"
#include "planning/scene.hpp"
#include "planning/stands.hpp"
#include "planning/targets.hpp"
#include "planning_room.hpp"
#include "planning_scenes.hpp"

namespace pl = bimproj::planning;

namespace {

using planning_test::Room;

}  // namespace

TEST(PlanningStages, TargetsOfTheLabRoom) {
  Room room(planning_test::lab_room());
  ASSERT_EQ(room.objects.size(), 3u);
  // A floating box touches nothing: it has no base and no target.
  auto meshes = planning_test::lab_room();
  meshes.push_back(planning_test::box("float", "IfcOutlet", planning_test::kProj, {2.0, 1.5, 1.0}, {2.1, 1.6, 1.1}));
  Room with_float(meshes);
  ASSERT_EQ(with_float.objects.size(), 4u);
  ASSERT_TRUE(with_float.objects[3].bases.empty());

  for (double los : {16.0, 2.0, 1.0}) {
    const std::vector<pl::Target> ts = pl::make_targets(with_float.objects, los);
    ASSERT_EQ(ts.size(), 3u);  // the floating box left out, the order kept
    for (uint32_t k = 0; k < 3; ++k) {
      const pl::Target& t = ts[k];
      EXPECT_EQ(t.object, k);
      const pl::ObjectBases& ob = with_float.objects[k];
      ASSERT_EQ(t.bases.size(), ob.bases.size());
      size_t npoints = 0;
      for (size_t bi = 0; bi < ob.bases.size(); ++bi) {
        const pl::Base& b = ob.bases[bi];
        const pl::TargetBase& tb = t.bases[bi];
        const size_t n = b.outline.points.size();
        npoints += n;
        EXPECT_TRUE(tb.normal.isApprox(b.face.normal));
        EXPECT_FALSE(tb.floor);  // wall faces: the normal is horizontal
        ASSERT_FALSE(tb.los_points.empty());
        EXPECT_TRUE(tb.los_points[0].isApprox(b.face.to3(b.outline.centroid())));
        // the centroid and every stride-th outline point, stride = ceil(n / los)
        const size_t stride = std::max<size_t>(1, (n + size_t(los) - 1) / size_t(los));
        EXPECT_EQ(tb.los_points.size(), 1 + (n + stride - 1) / stride) << "los " << los << " n " << n;
        EXPECT_LE(tb.los_points.size(), 1 + size_t(los) + 1);
        for (size_t i = 1; i < tb.los_points.size(); ++i)
          EXPECT_TRUE(tb.los_points[i].isApprox(b.face.to3(b.outline.points[(i - 1) * stride])));
      }
      EXPECT_EQ(t.points.size(), npoints);
    }
  }
  // An object on the floor: its base faces up.
  meshes = planning_test::lab_room();
  meshes.push_back(planning_test::box("mark", "IfcFurniture", planning_test::kProj, {2.0, 1.5, 0.0}, {2.5, 2.0, 0.4}));
  Room floor_room(meshes);
  const auto ft = pl::make_targets(floor_room.objects, 16);
  ASSERT_EQ(ft.size(), 4u);
  bool up = false;
  for (const auto& tb : ft[3].bases) up = up || tb.floor;
  EXPECT_TRUE(up);
}

TEST(PlanningStages, StandsAroundTheTargets) {
  Room room(planning_test::lab_room());
  const auto targets = pl::make_targets(room.objects, 16);
  ASSERT_EQ(targets.size(), 3u);
  pl::Stands st;
  ASSERT_FALSE(pl::stand_samples(room.scene, room.objects, targets, 1.0, 0.25, 1e6, &st));
  // The union of the three objects' boxes grown by 1 m, scene-local.
  Eigen::AlignedBox2d expect;
  for (const auto& t : targets) {
    const auto& b = room.scene.element(room.objects[t.object].element).box;
    expect.extend(Eigen::Vector2d(b.min().x() - 1.0, b.min().y() - 1.0));
    expect.extend(Eigen::Vector2d(b.max().x() + 1.0, b.max().y() + 1.0));
  }
  Eigen::AlignedBox2d got;
  for (const auto& p : st.region.points) got.extend(p);
  EXPECT_TRUE(got.min().isApprox(expect.min(), 1e-5)) << got.min().transpose();
  EXPECT_TRUE(got.max().isApprox(expect.max(), 1e-5)) << got.max().transpose();
  ASSERT_FALSE(st.samples.empty());
  for (size_t i = 0; i < st.samples.size(); ++i) {
    EXPECT_TRUE(st.region.contains(st.samples[i]));
    // cell centres on the 0.25 m grid from the region's corner, row by row
    const Eigen::Vector2d c = (st.samples[i] - got.min()) / 0.25 - Eigen::Vector2d(0.5, 0.5);
    EXPECT_NEAR(c.x(), std::round(c.x()), 1e-6);
    EXPECT_NEAR(c.y(), std::round(c.y()), 1e-6);
    if (i) { EXPECT_TRUE(st.samples[i].y() > st.samples[i - 1].y() || st.samples[i].x() > st.samples[i - 1].x()); }
  }
  // Too fine a grid for max_samples: OUT_OF_RANGE, nothing written.
  pl::Stands none;
  const auto e = pl::stand_samples(room.scene, room.objects, targets, 1.0, 0.01, 1000, &none);
  EXPECT_EQ(e.status, BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_TRUE(none.samples.empty() && none.region.empty());
}

TEST(PlanningStages, PitchCandidatesNearestToLevelFirst) {
  constexpr double d = 3.14159265358979323846 / 180.0;
  const auto p = pl::pitch_candidates(-10 * d, 10 * d, 5 * d);
  ASSERT_EQ(p.size(), 5u);
  // level first, then by |pitch| (of -5° and 5° the rounding of -10° + 20° / 4 decides)
  EXPECT_NEAR(p[0], 0.0, 1e-12);
  for (size_t i = 1; i < 5; ++i) EXPECT_LE(std::abs(p[i - 1]), std::abs(p[i])) << i;
  std::vector<double> sorted = p;
  std::sort(sorted.begin(), sorted.end());
  const double want[] = {-10 * d, -5 * d, 0, 5 * d, 10 * d};
  for (size_t i = 0; i < 5; ++i) EXPECT_NEAR(sorted[i], want[i], 1e-12) << i;
  const auto one = pl::pitch_candidates(3 * d, 3 * d, 5 * d);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0], 3 * d);
  // 12° in steps of at most 5°: three equal steps of 4°, both ends included
  const auto q = pl::pitch_candidates(0, 12 * d, 5 * d);
  ASSERT_EQ(q.size(), 4u);
  for (size_t i = 0; i < 4; ++i) EXPECT_NEAR(q[i], 4.0 * double(i) * d, 1e-12);
}

TEST(PlanningStages, BodyShapesOfAFootprint) {
  // 0.6 x 0.4 m, counter-clockwise, origin in the middle; the band 0.05-0.5 m above the floor
  const std::vector<Eigen::Vector2d> fp = {{-0.3, -0.2}, {0.3, -0.2}, {0.3, 0.2}, {-0.3, 0.2}};
  const pl::BodyShapes b = pl::make_body_shapes(fp, 0.05, 0.5);
  EXPECT_NEAR(b.r_out, std::hypot(0.3, 0.2), 1e-12);
  EXPECT_NEAR(b.r_in, 0.2, 1e-12);
  ASSERT_TRUE(b.prism && b.outer && b.inner);
  const fcl::AABBd& pa = b.prism->getAABB();
  EXPECT_NEAR(pa.min_.z(), 0.05, 1e-12);
  EXPECT_NEAR(pa.max_.z(), 0.5, 1e-12);
  EXPECT_NEAR(pa.min_.x(), -0.3, 1e-12);
  EXPECT_NEAR(pa.max_.y(), 0.2, 1e-12);
  const fcl::AABBd& oa = b.outer->getAABB();  // a cylinder about the origin, the band's height
  EXPECT_NEAR(oa.max_.x(), b.r_out, 1e-9);
  EXPECT_NEAR(oa.max_.z() - oa.min_.z(), 0.45, 1e-9);
  EXPECT_NEAR(b.inner->getAABB().max_.x(), 0.2 * 0.999, 1e-9);
  // The origin outside the footprint: no inner disc, the outer one still reaches every corner.
  std::vector<Eigen::Vector2d> off = fp;
  for (auto& p : off) p.x() += 0.5;
  const pl::BodyShapes o = pl::make_body_shapes(off, 0.05, 0.5);
  EXPECT_FALSE(o.inner);
  EXPECT_NEAR(o.r_out, std::hypot(0.8, 0.2), 1e-12);
}

// SPDX-License-Identifier: Apache-2.0
// Navigation goals (paper §3.1.2) on the analytic lab room.
#include <gtest/gtest.h>

#include <cmath>

#include <fcl/geometry/shape/convex.h>
#include <fcl/narrowphase/collision_object.h>

#include "planning/bases.hpp"
#include "planning/goals.hpp"
#include "planning/scene.hpp"
#include "planning_scenes.hpp"

namespace pl = bimproj::planning;
using planning_test::box;
using planning_test::MeshData;

namespace {

struct Lab {
  pl::Scene scene;
  std::vector<pl::ObjectBases> objects;
  pl::GoalSettings settings;

  explicit Lab(std::vector<MeshData> meshes) {
    for (const auto& m : meshes) {
      const auto e =
          scene.add_element(m.guid, m.label, m.role, m.v.data(), m.v.size() / 3, m.t.data(), m.t.size() / 3, nullptr);
      EXPECT_FALSE(e) << e.message;
    }
    EXPECT_FALSE(pl::find_bases(scene, pl::ContactSettings{}, &objects));
    // A short-throw projector (92° x 69°) so that one pose can hold both walls.
    EXPECT_FALSE(pl::set_fov(&settings, 1.6, 1.2));
  }
  pl::GoalPlan plan() {
    pl::GoalPlan p;
    const auto e = pl::plan_goals(scene, objects, settings, &p);
    EXPECT_FALSE(e) << e.message;
    return p;
  }
};

// Independent re-check of a goal: every outline point of every served object is inside the
// FOV (projector pose from the goal), and the footprint prism is collision-free.
void verify_goal(const Lab& lab, const pl::Goal& g, const Eigen::Vector3d& shift) {
  Eigen::Isometry3d T_bim_base = Eigen::Isometry3d::Identity();
  T_bim_base.linear() = Eigen::AngleAxisd(g.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T_bim_base.translation() = Eigen::Vector3d(g.x, g.y, shift.z());
  const Eigen::Isometry3d T_proj_bim = (T_bim_base * lab.settings.T_base_projector).inverse();
  for (uint32_t k : g.objects)
    for (const auto& b : lab.objects[k].bases)
      for (size_t i = 0; i < b.outline_bim.size(); i += 3) {
        const Eigen::Vector3d p =
            T_proj_bim * Eigen::Vector3d(b.outline_bim[i], b.outline_bim[i + 1], b.outline_bim[i + 2]);
        ASSERT_GT(p.z(), 0.0);
        EXPECT_LE(p.x() / p.z(), lab.settings.tan_x_max + 1e-9);
        EXPECT_GE(p.x() / p.z(), lab.settings.tan_x_min - 1e-9);
        EXPECT_LE(p.y() / p.z(), lab.settings.tan_y_max + 1e-9);
        EXPECT_GE(p.y() / p.z(), lab.settings.tan_y_min - 1e-9);
      }
  // The footprint lies inside the room interior (x [0,4], y [0,3]) at the goal yaw.
  for (const auto& c : lab.settings.footprint) {
    const Eigen::Vector3d w = T_bim_base * Eigen::Vector3d(c.x(), c.y(), 0) - shift;
    EXPECT_GT(w.x(), 0.0);
    EXPECT_LT(w.x(), 4.0);
    EXPECT_GT(w.y(), 0.0);
    EXPECT_LT(w.y(), 3.0);
  }
}

}  // namespace

TEST(PlanningGoals, LabRoomOneGoalServesAllThree) {
  for (const Eigen::Vector3d& shift : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(5e5, -3e5, 100)}) {
    Lab lab(planning_test::lab_room({shift.x(), shift.y(), shift.z()}));
    const pl::GoalPlan p = lab.plan();
    EXPECT_EQ(p.outcome, pl::kOutcomeComplete) << p.message;
    ASSERT_EQ(p.goals.size(), 1u) << p.message;
    EXPECT_EQ(p.goals[0].objects.size(), 3u);
    EXPECT_NEAR(p.floor_z, shift.z(), 1e-9);
    verify_goal(lab, p.goals[0], shift);
    EXPECT_GT(p.goals[0].score, 0.0);
    EXPECT_LT(p.goals[0].score, 1.0);
    for (int32_t r : p.object_reason) EXPECT_EQ(r, pl::kReasonOk);
    // Samples behind the walls (outside the room) see the surfaces from behind.
    bool saw_back = false, saw_ok = false;
    for (const auto& s : p.samples) {
      const double x = s.x - shift.x();
      if (x < -0.5 && s.status == pl::kReasonTooOblique) saw_back = true;
      if (s.status == pl::kReasonOk) saw_ok = true;
    }
    EXPECT_TRUE(saw_back);
    EXPECT_TRUE(saw_ok);
    EXPECT_EQ(p.samples[p.goals[0].sample].goal, 0);
  }
}

TEST(PlanningGoals, TranslationDoesNotChangeTheGoal) {
  Lab a(planning_test::lab_room());
  Lab b(planning_test::lab_room({5e5, -3e5, 100}));
  const auto pa = a.plan(), pb = b.plan();
  ASSERT_EQ(pa.goals.size(), 1u);
  ASSERT_EQ(pb.goals.size(), 1u);
  EXPECT_NEAR(pa.goals[0].x, pb.goals[0].x - 5e5, 1e-6);
  EXPECT_NEAR(pa.goals[0].y, pb.goals[0].y + 3e5, 1e-6);
  EXPECT_NEAR(pa.goals[0].yaw, pb.goals[0].yaw, 1e-9);
  EXPECT_EQ(pa.samples.size(), pb.samples.size());
}

TEST(PlanningGoals, FootprintTooBigFitsNowhere) {
  Lab lab(planning_test::lab_room());
  ASSERT_FALSE(pl::set_footprint(&lab.settings, {{3.0, 2.0}, {-3.0, 2.0}, {-3.0, -2.0}, {3.0, -2.0}}));
  const auto p = lab.plan();
  EXPECT_EQ(p.outcome, pl::kOutcomeNoFreeSample) << p.message;
  EXPECT_TRUE(p.goals.empty());
  ASSERT_FALSE(p.samples.empty());
  for (const auto& s : p.samples) EXPECT_EQ(s.status, pl::kReasonColliding);
  for (int32_t r : p.object_reason) EXPECT_EQ(r, pl::kReasonColliding);
}

TEST(PlanningGoals, ColumnBlocksLineOfSight) {
  // A column in front of the grille, standing free in the room: samples looking past it at
  // the grille are occluded, and the chosen goal is not one of them.
  auto meshes = planning_test::lab_room();
  meshes.push_back(
      box("column", "IfcColumn", planning_test::kCand | planning_test::kObst, {0.6, 1.0, 0.0}, {0.9, 1.6, 2.7}));
  Lab lab(meshes);
  const auto p = lab.plan();
  size_t occluded = 0;
  const uint32_t grille = 2;
  for (size_t i = 0; i < p.samples.size(); ++i)
    if (p.sample_object[i * lab.objects.size() + grille] == pl::kReasonOccluded) ++occluded;
  EXPECT_GT(occluded, 0u);
  for (const auto& g : p.goals) {
    for (uint32_t k : g.objects)
      if (k == grille) {
        // From the goal the segment to the grille centre is clear.
        const Eigen::Vector3d c = lab.objects[grille].bases[0].marks.centre - lab.scene.origin();
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        T.linear() = Eigen::AngleAxisd(g.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        T.translation() = Eigen::Vector3d(g.x, g.y, 0) - lab.scene.origin();
        const Eigen::Vector3d P = (T * lab.settings.T_base_projector).translation();
        EXPECT_FALSE(lab.scene.segment_blocked(P, c + (P - c).normalized() * 0.02, 3u, nullptr));
      }
  }
}

TEST(PlanningGoals, NarrowFovSplitsIntoTwoGoalsOrderedFromStart) {
  Lab lab(planning_test::lab_room());
  ASSERT_FALSE(pl::set_fov(&lab.settings, 0.5, 1.2));  // ~29° wide: cannot hold two walls
  lab.settings.start_x = 3.5;
  lab.settings.start_y = 2.5;
  const auto p = lab.plan();
  EXPECT_EQ(p.outcome, pl::kOutcomeComplete) << p.message;
  ASSERT_EQ(p.goals.size(), 2u);
  size_t served = 0;
  for (const auto& g : p.goals) {
    served += g.objects.size();
    verify_goal(lab, g, Eigen::Vector3d::Zero());
  }
  EXPECT_EQ(served, 3u);
  // Travel order: the first goal is the nearer one to the start.
  const Eigen::Vector2d start(3.5, 2.5);
  const double d0 = (Eigen::Vector2d(p.goals[0].x, p.goals[0].y) - start).norm();
  const double d1 = (Eigen::Vector2d(p.goals[1].x, p.goals[1].y) - start).norm();
  const double via0 = d0 + (Eigen::Vector2d(p.goals[1].x - p.goals[0].x, p.goals[1].y - p.goals[0].y)).norm();
  const double via1 = d1 + (Eigen::Vector2d(p.goals[1].x - p.goals[0].x, p.goals[1].y - p.goals[0].y)).norm();
  EXPECT_LE(via0, via1 + 1e-9);
}

TEST(PlanningGoals, TooFarAndTooObliqueAreReported) {
  Lab lab(planning_test::lab_room());
  lab.settings.max_distance = 0.4;  // nothing is that close to the projector
  auto p = lab.plan();
  EXPECT_EQ(p.outcome, pl::kOutcomeNoneServed) << p.message;
  for (int32_t r : p.object_reason) EXPECT_EQ(r, pl::kReasonTooFar);

  Lab lab2(planning_test::lab_room());
  lab2.settings.max_incidence = 0.02;  // ~1°: only dead-ahead poses, which the grid misses
  p = lab2.plan();
  EXPECT_NE(p.outcome, pl::kOutcomeComplete);
  bool oblique = false;
  for (int32_t r : p.object_reason) oblique |= r == pl::kReasonTooOblique;
  EXPECT_TRUE(oblique);
}

TEST(PlanningGoals, NoTargetsAndNoFloor) {
  auto meshes = planning_test::lab_room();
  meshes.resize(6);
  meshes.push_back(box("lamp", "IfcLamp", planning_test::kProj, {2.0, 1.5, 1.5}, {2.2, 1.7, 1.6}));
  Lab lab(meshes);
  auto p = lab.plan();
  EXPECT_EQ(p.outcome, pl::kOutcomeNoTargets);
  EXPECT_EQ(p.object_reason[0], pl::kReasonNoBase);

  // A wall alone with a socket: nothing below it to stand on.
  Lab lonely({box("wall", "IfcWall", 3u, {0, -0.2, 0}, {4, 0, 2.7}),
              box("socket", "IfcOutlet", 4u, {1.0, 0.0, 0.3}, {1.08, 0.05, 0.38})});
  pl::GoalPlan q;
  EXPECT_EQ(pl::plan_goals(lonely.scene, lonely.objects, lonely.settings, &q).status, BIMPROJ_E_STATE);
  lonely.settings.floor_z = 0.0;
  EXPECT_FALSE(pl::plan_goals(lonely.scene, lonely.objects, lonely.settings, &q));
  EXPECT_EQ(q.outcome, pl::kOutcomeComplete) << q.message;

  lonely.settings.grid_resolution = 0.01;
  lonely.settings.max_samples = 1000;
  EXPECT_EQ(pl::plan_goals(lonely.scene, lonely.objects, lonely.settings, &q).status, BIMPROJ_E_OUT_OF_RANGE);
}

TEST(PlanningSettings, NamedAccessAndValidation) {
  pl::PlanningSettings s;
  double v = 0;
  ASSERT_FALSE(pl::get_setting(s, "grid_resolution", &v));
  EXPECT_EQ(v, 0.5);
  EXPECT_FALSE(pl::set_setting(&s, "grid_resolution", 0.25));
  EXPECT_EQ(s.goals.grid_resolution, 0.25);
  EXPECT_EQ(pl::set_setting(&s, "grid_resolutio", 1.0).status, BIMPROJ_E_NOT_FOUND);
  EXPECT_EQ(pl::set_setting(&s, "grid_resolution", NAN).status, BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(pl::set_setting(&s, "grid_resolution", -1).status, BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(pl::set_setting(&s, "robot_clearance", 0.7).status, BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_FALSE(pl::set_setting(&s, "floor_z", NAN));
  EXPECT_EQ(s.goals.grid_resolution, 0.25);
  EXPECT_EQ(pl::set_footprint(&s.goals, {{0, 0}, {1, 0}, {0.5, 0.1}, {1, 1}, {0, 1}}).status, BIMPROJ_E_GEOMETRY);
  EXPECT_EQ(pl::set_footprint(&s.goals, {{0, 0}, {1, 0}}).status, BIMPROJ_E_INVALID_ARGUMENT);
  ASSERT_FALSE(pl::set_footprint(&s.goals, {{0, 0}, {0, 1}, {1, 1}, {1, 0}}));  // clockwise in, CCW stored
  EXPECT_EQ(s.goals.footprint[0], Eigen::Vector2d(1, 0));
  EXPECT_EQ(s.goals.footprint[1], Eigen::Vector2d(1, 1));
  ASSERT_FALSE(pl::set_intrinsics(&s.goals, 1000, 1000, 960, 540, 1920, 1080));
  EXPECT_NEAR(s.goals.tan_x_max, 0.96, 1e-12);
  EXPECT_NEAR(s.goals.tan_y_min, -0.54, 1e-12);
  EXPECT_EQ(pl::set_intrinsics(&s.goals, 1000, 1000, 2000, 540, 1920, 1080).status, BIMPROJ_E_OUT_OF_RANGE);
}

// The stand pose's body pitch (docs/plan.md "Tilt"): a 0.6 m ceiling light in the middle of the
// 4 x 3 x 2.7 m room is above the level projector's image from every stand in the room (its top
// edge is 15° + 25.8° up: the light's near edge needs >= 2.4 m of floor distance), and in it
// once the body may pitch 20° nose up.
TEST(PlanningGoals, CeilingLightNeedsTheBodyPitch) {
  std::vector<MeshData> room;
  for (auto& m : planning_test::lab_room())
    if (m.role != planning_test::kProj) room.push_back(std::move(m));
  room.push_back(box("light", "IfcLightFixture", planning_test::kProj, {1.7, 1.2, 2.64}, {2.3, 1.8, 2.7}));
  Lab level(room);
  EXPECT_FALSE(pl::set_fov(&level.settings, 1.2, 0.9));
  const pl::GoalPlan p0 = level.plan();
  EXPECT_EQ(p0.outcome, pl::kOutcomeNoneServed) << p0.message;
  EXPECT_EQ(p0.object_reason[0], pl::kReasonOutOfView);

  Lab tilt(room);
  EXPECT_FALSE(pl::set_fov(&tilt.settings, 1.2, 0.9));
  tilt.settings.pitch_min = -20 * pl::kDeg;
  tilt.settings.pitch_max = 20 * pl::kDeg;
  const pl::GoalPlan p = tilt.plan();
  ASSERT_EQ(p.outcome, pl::kOutcomeComplete) << p.message;
  ASSERT_EQ(p.goals.size(), 1u);
  const pl::Goal& g = p.goals[0];
  EXPECT_LT(g.pitch, -1 * pl::kDeg);  // nose up
  EXPECT_GE(g.pitch, -20 * pl::kDeg - 1e-12);
  // Independently: the light's outline is in the image at Trans · Rz(yaw) · Ry(pitch) · mount.
  Eigen::Isometry3d T_bim_base = Eigen::Isometry3d::Identity();
  T_bim_base.linear() =
      (Eigen::AngleAxisd(g.yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(g.pitch, Eigen::Vector3d::UnitY()))
          .toRotationMatrix();
  T_bim_base.translation() = Eigen::Vector3d(g.x, g.y, 0.0);
  const Eigen::Isometry3d T_proj_bim = (T_bim_base * tilt.settings.T_base_projector).inverse();
  size_t n = 0;
  for (const auto& b : tilt.objects[0].bases)
    for (size_t i = 0; i < b.outline_bim.size(); i += 3, ++n) {
      const Eigen::Vector3d q =
          T_proj_bim * Eigen::Vector3d(b.outline_bim[i], b.outline_bim[i + 1], b.outline_bim[i + 2]);
      ASSERT_GT(q.z(), 0.0);
      EXPECT_LE(std::abs(q.x() / q.z()), tilt.settings.tan_x_max + 1e-9);
      EXPECT_LE(std::abs(q.y() / q.z()), tilt.settings.tan_y_max + 1e-9);
    }
  EXPECT_GE(n, 4u);

  // The two ends are checked when the search runs (they are set one after the other).
  tilt.settings.pitch_min = 0.2;
  tilt.settings.pitch_max = 0.1;
  pl::GoalPlan bad;
  const auto e = pl::plan_goals(tilt.scene, tilt.objects, tilt.settings, &bad);
  EXPECT_EQ(e.status, BIMPROJ_E_OUT_OF_RANGE) << e.message;
}

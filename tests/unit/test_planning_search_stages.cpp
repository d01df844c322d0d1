// SPDX-License-Identifier: Apache-2.0
// The goal search's later stage units on their own: stand poses (planning/poses.hpp), the
// collision cache (collision.hpp), view costs (view_cost.hpp), distance / incidence / sight
// (sight.hpp), each target alone (visibility.hpp), the set cover (set_cover.hpp), the travel
// order (travel.hpp) and the read-outs (readout.hpp), mostly in the lab room.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <set>
#include <utility>
#include <vector>

#include "planning/bases.hpp"
#include "planning/body.hpp"
#include "planning/collision.hpp"
#include "planning/poses.hpp"
#include "planning/readout.hpp"
#include "planning/scene.hpp"
#include "planning/search.hpp"
#include "planning/set_cover.hpp"
#include "planning/sight.hpp"
#include "planning/stands.hpp"
#include "planning/targets.hpp"
#include "planning/travel.hpp"
#include "planning/view_cost.hpp"
#include "planning/visibility.hpp"
#include "planning_room.hpp"
#include "planning_scenes.hpp"

namespace pl = bimproj::planning;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Room : planning_test::Room {
  std::vector<pl::Target> targets;

  explicit Room(std::vector<planning_test::MeshData> meshes) : planning_test::Room(std::move(meshes)) {
    targets = pl::make_targets(objects, 16);
  }
  // bim xy -> scene-local xy
  Eigen::Vector2d local(double x, double y) const { return Eigen::Vector2d(x, y) - scene.origin().head<2>(); }
};

// The lab room's stands (the default region and grid) with the default settings' poses.
struct LabSearch {
  Room room{planning_test::lab_room()};
  pl::GoalSettings s;
  pl::StandPoses poses;
  std::unique_ptr<pl::StandCollisions> collisions;
  std::unique_ptr<pl::ViewCosts> costs;

  explicit LabSearch(const pl::GoalSettings& settings = {}) : s(settings) {
    pl::Stands st;
    EXPECT_FALSE(pl::stand_samples(room.scene, room.objects, room.targets, s.region_margin, s.grid_resolution,
                                   s.max_samples, &st));
    const double floor = -room.scene.origin().z();  // the lab's floor is at bim z = 0
    poses = pl::make_stand_poses(std::move(st.samples), floor, s);
    collisions = std::make_unique<pl::StandCollisions>(
        room.scene, poses, pl::make_body_shapes(s.footprint, s.robot_clearance, s.robot_height), s.robot_clearance,
        s.robot_height);
    costs = std::make_unique<pl::ViewCosts>(poses.samples.size(), room.targets.size(), poses.npose);
  }
  pl::StandSearch search() { return {room.scene, room.targets, poses, *collisions, *costs, pl::sight_limits(s)}; }
};

}  // namespace

TEST(PlanningStages, StandPosesOverYawAndPitch) {
  pl::GoalSettings s;
  s.yaw_step = 5.0 * kPi / 180.0;
  s.pitch_min = -10.0 * kPi / 180.0;
  s.pitch_max = 10.0 * kPi / 180.0;
  const pl::StandPoses p = pl::make_stand_poses({{1.0, 2.0}, {3.0, -1.0}}, 0.5, s);
  EXPECT_EQ(p.nyaw, 72);
  EXPECT_NEAR(p.yaw_step, 2 * kPi / 72, 1e-15);
  EXPECT_EQ(p.npitch, 5);
  EXPECT_EQ(p.npose, 72 * 5);
  EXPECT_EQ(p.pitches, pl::pitch_candidates(s.pitch_min, s.pitch_max, s.pitch_step));
  // pose j: yaw index j / npitch, pitch index j % npitch
  const int j = 18 * 5 + 0;  // 90°, level
  EXPECT_NEAR(p.yaw_of(j), kPi / 2, 1e-12);
  EXPECT_EQ(p.pitch_of(j), 0.0);
  EXPECT_EQ(p.pitch_of(18 * 5 + 3), p.pitches[3]);
  // At 90° the mount's 0.15 m ahead points along +y; 0.55 m up from the floor at z 0.5.
  const Eigen::Isometry3d T = p.projector_pose(1, j);
  EXPECT_TRUE(T.translation().isApprox(Eigen::Vector3d(3.0, -1.0 + 0.15, 0.5 + 0.55), 1e-12)) << T.translation();
  const Eigen::Vector3d axis = T.linear().col(2);  // optical axis: forward (+y here), pitched up 15°
  EXPECT_NEAR(axis.y(), std::cos(15.0 * kPi / 180.0), 1e-12);
  EXPECT_NEAR(axis.z(), std::sin(15.0 * kPi / 180.0), 1e-12);
  // Nose down (positive pitch) turns the optical axis down by the same angle.
  for (int k = 0; k < p.npitch; ++k)
    EXPECT_NEAR(std::asin(p.projector_pose(1, 18 * 5 + k).linear().col(2).z()), 15.0 * kPi / 180.0 - p.pitches[k],
                1e-12)
        << k;
  // A step that does not divide the turn is rounded to one that does.
  s.yaw_step = 7.0 * kPi / 180.0;
  EXPECT_NEAR(pl::make_stand_poses({}, 0, s).yaw_step, 2 * kPi / 51, 1e-15);
}

TEST(PlanningStages, CollisionsOfTheBodyAtAStand) {
  Room room(planning_test::lab_room());
  pl::GoalSettings s;
  // the middle of the room; 0.25 m from the west wall's face (x = 0); inside the west wall
  pl::StandPoses poses = pl::make_stand_poses({room.local(2.0, 1.5), room.local(0.25, 1.5), room.local(-0.1, 1.5)},
                                              -room.scene.origin().z(), s);
  pl::StandCollisions c(room.scene, poses, pl::make_body_shapes(s.footprint, s.robot_clearance, s.robot_height),
                        s.robot_clearance, s.robot_height);
  EXPECT_FALSE(c.all_yaws_collide(0));
  for (int j = 0; j < poses.npose; ++j) EXPECT_FALSE(c.colliding(0, j)) << j;
  // 0.7 m long, 0.4 m wide: along x the body reaches the wall, across it does not.
  EXPECT_FALSE(c.all_yaws_collide(1));
  EXPECT_TRUE(c.colliding(1, 0));                // yaw 0
  EXPECT_FALSE(c.colliding(1, poses.nyaw / 4));  // yaw 90°
  EXPECT_TRUE(c.colliding(1, poses.nyaw / 2));   // yaw 180°
  EXPECT_TRUE(c.all_yaws_collide(2));
  for (int j = 0; j < poses.npose; ++j) EXPECT_TRUE(c.colliding(2, j)) << j;
}

TEST(PlanningStages, ViewCostIsTheLargestOffsetInTheFrame) {
  pl::GoalSettings s;  // ±0.6 rad across, ±0.45 rad down
  s.stop_yaw_tolerance = 0.05;
  s.stop_position_tolerance = 0.10;
  const pl::FieldOfView f = pl::field_of_view(s);
  EXPECT_NEAR(f.cx, 0.0, 1e-15);
  EXPECT_NEAR(f.hx, 0.6, 1e-12);
  EXPECT_NEAR(f.hy, 0.45, 1e-12);
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();  // projector frame = scene frame
  EXPECT_EQ(pl::view_cost(f, I, {{0, 0, 2}}, 0.0), 0.0);
  EXPECT_NEAR(pl::view_cost(f, I, {{0, 0, 2}, {2 * std::tan(0.3), 0, 2}}, 0.0), 0.5, 1e-12);
  EXPECT_NEAR(pl::view_cost(f, I, {{0, 2 * std::tan(0.45), 2}}, 0.0), 1.0, 1e-12);
  // The stopping margin grows each point's offset: more near than far.
  const double near = pl::view_cost(f, I, {{0, 0, 1}}, 1.0), far = pl::view_cost(f, I, {{0, 0, 4}}, 1.0);
  EXPECT_NEAR(near, (0.05 + std::atan(0.10 / 1.0)) / 0.45, 1e-12);  // the narrower half height decides
  EXPECT_GT(near, far);
  EXPECT_NEAR(pl::view_cost(f, I, {{0, 0, 1}}, 0.5), 0.5 * near, 1e-12);
  // behind the projector, or in its plane: never in view
  EXPECT_TRUE(std::isinf(pl::view_cost(f, I, {{0, 0, 2}, {0, 0, -1}}, 0.0)));
  EXPECT_TRUE(std::isinf(pl::view_cost(f, I, {{1, 0, 0}}, 0.0)));

  // The table: infinite until filled, then the cost at each sample and pose.
  Room room(planning_test::lab_room());
  const pl::StandPoses poses = pl::make_stand_poses({room.local(1.0, 1.5), room.local(3.0, 2.0)}, 0, s);
  pl::ViewCosts t(2, room.targets.size(), poses.npose);
  EXPECT_TRUE(std::isinf(t.at(1, 2, 7)));
  t.fill(2, room.targets[2], poses, f, 1.0);
  size_t in_view = 0;
  for (size_t si = 0; si < 2; ++si)
    for (int j = 0; j < poses.npose; ++j) {
      const double want = pl::view_cost(f, poses.projector_pose(si, j).inverse(), room.targets[2].points, 1.0);
      EXPECT_EQ(t.at(si, 2, j), double(float(want)));
      in_view += t.at(si, 2, j) <= 1.0;
      EXPECT_TRUE(std::isinf(t.at(si, 1, j)));
    }
  EXPECT_GT(in_view, 0u);
  EXPECT_LT(in_view, size_t(2 * poses.npose));
}

TEST(PlanningStages, SightChecksDistanceIncidenceAndOcclusion) {
  auto meshes = planning_test::lab_room();
  // a pillar in front of socket-2 (x 1.50-1.58 on the south wall), 0.6-0.8 m out
  meshes.push_back(planning_test::box("pillar", "IfcColumn", planning_test::kObst, {1.4, 0.6, 0.0}, {1.7, 0.8, 2.7}));
  Room room(meshes);
  ASSERT_EQ(room.targets.size(), 3u);
  pl::GoalSettings s;
  s.max_distance = 3.0;
  const pl::SightLimits l = pl::sight_limits(s);
  EXPECT_EQ(l.max_incidence_floor, s.max_incidence);  // NaN: the same limit
  const Eigen::Vector3d o = room.scene.origin();
  auto P = [&](double x, double y, double z) -> Eigen::Vector3d {  // a vector, not an expression of a temporary
    return Eigen::Vector3d(x, y, z) - o;
  };
  const pl::Target& s1 = room.targets[0];  // socket-1 front face at y = 0.05, x 1.00-1.08, z 0.30-0.38
  ASSERT_EQ(s1.bases.size(), 1u);
  const Eigen::Vector3d c = s1.bases[0].centroid + o;  // on the wall face, facing +y
  ASSERT_NEAR(c.x(), 1.04, 1e-6);
  ASSERT_NEAR(c.z(), 0.34, 1e-6);
  double d = -1, a = -1;
  ASSERT_EQ(pl::check_sight(room.scene, s1, P(1.04, c.y() + 1.5, 0.34), l, &d, &a), pl::kReasonOk);
  EXPECT_NEAR(d, 1.5, 1e-9);
  EXPECT_NEAR(a, 0.0, 1e-6);
  ASSERT_EQ(pl::check_sight(room.scene, s1, P(1.04 - 0.9, c.y() + 0.9, 0.34), l, &d, &a), pl::kReasonOk);
  EXPECT_NEAR(d, 0.9 * std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(a, kPi / 4, 1e-9);
  EXPECT_EQ(pl::check_sight(room.scene, s1, P(1.04, 2.9, 0.34), l, &d, &a), pl::kReasonOk);  // 2.85 m
  s.max_distance = 2.5;
  EXPECT_EQ(pl::check_sight(room.scene, s1, P(1.04, 2.9, 0.34), pl::sight_limits(s), &d, &a), pl::kReasonTooFar);
  EXPECT_EQ(pl::check_sight(room.scene, s1, P(3.5, 0.5, 0.34), l, &d, &a), pl::kReasonTooOblique);    // 79°
  EXPECT_EQ(pl::check_sight(room.scene, s1, P(1.04, -0.1, 0.34), l, &d, &a), pl::kReasonTooOblique);  // behind
  const pl::Target& s2 = room.targets[1];
  EXPECT_EQ(pl::check_sight(room.scene, s2, P(1.54, 1.5, 0.34), l, &d, &a), pl::kReasonOccluded);
  EXPECT_EQ(pl::check_sight(room.scene, s1, P(1.04, 1.5, 0.34), l, &d, &a), pl::kReasonOk);  // beside the pillar
}

TEST(PlanningStages, EachTargetAloneThenTheSetCover) {
  LabSearch lab;
  pl::StandSearch search = lab.search();
  const size_t ns = lab.poses.samples.size(), nt = lab.room.targets.size();
  ASSERT_EQ(nt, 3u);
  ASSERT_GT(ns, 10u);
  const pl::SingleViews v = pl::check_targets_alone(search, pl::field_of_view(lab.s));
  ASSERT_EQ(v.reason.size(), ns * nt);
  size_t blocked = 0;
  std::set<int32_t> reasons;
  for (size_t si = 0; si < ns; ++si) {
    blocked += v.blocked[si];
    EXPECT_EQ(bool(v.blocked[si]), lab.collisions->all_yaws_collide(si));
    for (size_t ti = 0; ti < nt; ++ti) {
      reasons.insert(v.reason[si * nt + ti]);
      if (v.blocked[si]) { EXPECT_EQ(v.reason[si * nt + ti], pl::kReasonColliding); }
    }
  }
  EXPECT_LT(blocked, ns);
  EXPECT_TRUE(reasons.count(pl::kReasonOk) && reasons.size() > 1) << reasons.size();
  // A sample serving a target alone: some pose has it in view, collision-free, with a clear sight.
  for (size_t si = 0; si < ns; ++si)
    for (size_t ti = 0; ti < nt; ++ti) {
      if (!v.ok(si, ti)) continue;
      bool found = false;
      for (int j = 0; j < lab.poses.npose && !found; ++j) {
        double d, a;
        found = lab.costs->at(si, ti, j) <= 1.0 && !lab.collisions->colliding(si, j) &&
                search.check(si, ti, j, &d, &a) == pl::kReasonOk;
      }
      EXPECT_TRUE(found) << si << " " << ti;
    }

  const pl::CoverResult c = pl::set_cover(search, v);
  ASSERT_FALSE(c.covers.empty());
  ASSERT_EQ(c.sample_yaw.size(), ns);
  std::vector<int> times(nt, 0);
  for (size_t k = 0; k < c.covers.size(); ++k) {
    const pl::Cover& g = c.covers[k];
    if (k) { EXPECT_GE(c.covers[k - 1].targets.size(), g.targets.size()); }  // greedy: the largest set first
    EXPECT_TRUE(std::is_sorted(g.targets.begin(), g.targets.end()));
    EXPECT_FALSE(lab.collisions->colliding(g.sample, g.pose));
    double dsum = 0, isum = 0;
    for (uint32_t ti : g.targets) {
      ++times[ti];
      double d, a;
      EXPECT_LE(lab.costs->at(g.sample, ti, g.pose), 1.0);
      ASSERT_EQ(search.check(g.sample, ti, g.pose, &d, &a), pl::kReasonOk);
      dsum += d;
      isum += a;
    }
    const double n = double(g.targets.size());
    EXPECT_NEAR(g.score, 0.5 * dsum / (n * lab.s.max_distance) + 0.5 * isum / (n * lab.s.max_incidence), 1e-12);
    EXPECT_FALSE(std::isnan(c.sample_yaw[g.sample]) && k == 0);
  }
  for (size_t ti = 0; ti < nt; ++ti) EXPECT_EQ(times[ti], 1) << ti;  // every target once

  // A stopping tolerance no stand can keep in the frame (3 m off: the bearing changes by more
  // than the half frame): each target is checked again at the exact goal pose, and flagged. The
  // reasons are then those of a search without a tolerance.
  pl::GoalSettings wide, exact;
  wide.stop_position_tolerance = 3.0;
  exact.stop_position_tolerance = exact.stop_yaw_tolerance = 0.0;
  LabSearch edge(wide), zero(exact);
  pl::StandSearch es = edge.search(), zs = zero.search();
  const pl::SingleViews ev = pl::check_targets_alone(es, pl::field_of_view(wide));
  const pl::SingleViews zv = pl::check_targets_alone(zs, pl::field_of_view(exact));
  for (size_t ti = 0; ti < nt; ++ti) {
    EXPECT_TRUE(ev.at_edge[ti]) << ti;
    EXPECT_FALSE(zv.at_edge[ti]) << ti;
  }
  EXPECT_EQ(ev.reason, zv.reason);
  EXPECT_NE(ev.reason, v.reason);  // the margin keeps some stands from serving
}

TEST(PlanningStages, TravelOrderFromTheStart) {
  // exact: going left first is shorter (1.5 + 2.5 + 2 = 6 m) than the nearest first (7.5 m)
  EXPECT_EQ(pl::travel_order({{1, 0}, {-1.5, 0}, {3, 0}}, {0, 0}), (std::vector<size_t>{1, 0, 2}));
  EXPECT_EQ(pl::travel_order({{5, 5}}, {0, 0}), (std::vector<size_t>{0}));
  EXPECT_TRUE(pl::travel_order({}, {0, 0}).empty());
  // a tie keeps the first order found
  EXPECT_EQ(pl::travel_order({{1, 0}, {-1, 0}}, {0, 0}), (std::vector<size_t>{0, 1}));
  // beyond 8 goals, nearest-neighbour: along a line, shuffled
  std::vector<Eigen::Vector2d> line;
  for (int x : {4, 9, 1, 7, 2, 8, 3, 6, 5, 10}) line.emplace_back(double(x), 0.0);
  const auto o = pl::travel_order(line, {0, 0});
  ASSERT_EQ(o.size(), 10u);
  for (size_t k = 0; k < o.size(); ++k) EXPECT_EQ(line[o[k]].x(), double(k + 1)) << k;
}

TEST(PlanningStages, ReadOutsOfSamplesObjectsAndOutcome) {
  // reasons rank along the checks
  const int32_t order[] = {pl::kReasonColliding,  pl::kReasonOutOfView, pl::kReasonTooFar,
                           pl::kReasonTooOblique, pl::kReasonOccluded,  pl::kReasonOk};
  for (size_t i = 0; i < 6; ++i) EXPECT_EQ(pl::reason_rank(order[i]), int(i) + 1);
  EXPECT_EQ(pl::reason_rank(pl::kReasonNoBase), 0);

  // Three objects, the middle one without a base: targets 0 -> object 0, 1 -> object 2.
  std::vector<pl::Target> targets(2);
  targets[0].object = 0;
  targets[1].object = 2;
  pl::GoalSettings s;
  const pl::StandPoses poses = pl::make_stand_poses({{0, 0}, {1, 0}, {2, 0}}, 0, s);
  pl::SingleViews v;
  v.nt = 2;
  v.blocked = {1, 0, 0};
  v.reason = {pl::kReasonColliding, pl::kReasonColliding,  // sample 0
              pl::kReasonOk,        pl::kReasonTooFar,     // sample 1
              pl::kReasonOutOfView, pl::kReasonOccluded};  // sample 2
  v.at_edge = {1, 0};
  pl::CoverResult cover;
  cover.covers.push_back({1, poses.nyaw / 2 * poses.npitch, 0.25, {0}});
  cover.sample_yaw = {std::nan(""), 3 * kPi / 2, std::nan("")};
  const Eigen::Vector3d origin(10, 20, 30);
  pl::GoalPlan plan;
  plan.object_reason.assign(3, pl::kReasonNoBase);
  plan.object_goal.assign(3, -1);
  plan.object_at_edge.assign(3, 0);
  plan.goals = pl::goals_of(cover.covers, poses, targets, origin);
  ASSERT_EQ(plan.goals.size(), 1u);
  EXPECT_EQ(plan.goals[0].x, 11.0);
  EXPECT_EQ(plan.goals[0].y, 20.0);
  EXPECT_NEAR(std::abs(plan.goals[0].yaw), kPi, 1e-12);
  EXPECT_EQ(plan.goals[0].objects, (std::vector<uint32_t>{0}));
  EXPECT_EQ(plan.goals[0].sample, 1u);

  EXPECT_EQ(pl::read_out_samples(poses, targets, v, cover.sample_yaw, origin, &plan), 2u);
  ASSERT_EQ(plan.samples.size(), 3u);
  EXPECT_EQ(plan.samples[0].status, pl::kReasonColliding);
  EXPECT_EQ(plan.samples[1].status, pl::kReasonOk);
  EXPECT_EQ(plan.samples[2].status, pl::kReasonOccluded);  // the furthest of its reasons
  EXPECT_EQ(plan.samples[1].goal, 0);
  EXPECT_EQ(plan.samples[2].goal, -1);
  EXPECT_NEAR(plan.samples[1].yaw, -kPi / 2, 1e-12);
  EXPECT_TRUE(std::isnan(plan.samples[0].yaw));
  EXPECT_EQ(plan.samples[2].x, 12.0);
  const std::vector<int32_t> so = {pl::kReasonColliding, pl::kReasonNoBase, pl::kReasonColliding,
                                   pl::kReasonOk,        pl::kReasonNoBase, pl::kReasonTooFar,
                                   pl::kReasonOutOfView, pl::kReasonNoBase, pl::kReasonOccluded};
  EXPECT_EQ(plan.sample_object, so);

  EXPECT_EQ(pl::read_out_objects(targets, v, &plan), 1u);
  EXPECT_EQ(plan.object_reason, (std::vector<int32_t>{pl::kReasonOk, pl::kReasonNoBase, pl::kReasonOccluded}));
  EXPECT_EQ(plan.object_goal, (std::vector<int32_t>{0, -1, -1}));
  EXPECT_EQ(plan.object_at_edge, (std::vector<uint8_t>{1, 0, 0}));
  // Seen alone but in no goal: out of view (its poses also see objects failing there).
  plan.goals.clear();
  plan.object_goal.assign(3, -1);
  EXPECT_EQ(pl::read_out_objects(targets, v, &plan), 0u);
  EXPECT_EQ(plan.object_reason[0], pl::kReasonOutOfView);

  pl::set_outcome(0, 12, 0, 0, 2, &plan);
  EXPECT_EQ(plan.outcome, pl::kOutcomeNoFreeSample);
  EXPECT_NE(plan.message.find("stand area (12 triangles)"), std::string::npos) << plan.message;
  pl::set_outcome(5, 0, 0, 0, 2, &plan);
  EXPECT_EQ(plan.outcome, pl::kOutcomeNoFreeSample);
  EXPECT_NE(plan.message.find("all 5 samples"), std::string::npos) << plan.message;
  pl::set_outcome(5, 0, 3, 0, 2, &plan);
  EXPECT_EQ(plan.outcome, pl::kOutcomeNoneServed);
  plan.goals.resize(1);
  pl::set_outcome(5, 0, 3, 1, 2, &plan);
  EXPECT_EQ(plan.outcome, pl::kOutcomePartial);
  EXPECT_EQ(plan.message.rfind("1 of 2 object(s) served by 1 goal(s)", 0), 0u) << plan.message;
  pl::set_outcome(5, 0, 3, 2, 2, &plan);
  EXPECT_EQ(plan.outcome, pl::kOutcomeComplete);
  EXPECT_EQ(plan.message, "2 object(s) served by 1 goal(s)");
}

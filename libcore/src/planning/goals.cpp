// SPDX-License-Identifier: Apache-2.0
#include "planning/goals.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "planning/body.hpp"
#include "planning/collision.hpp"
#include "planning/poses.hpp"
#include "planning/readout.hpp"
#include "planning/search.hpp"
#include "planning/set_cover.hpp"
#include "planning/sight.hpp"
#include "planning/stands.hpp"
#include "planning/targets.hpp"
#include "planning/travel.hpp"
#include "planning/view_cost.hpp"
#include "planning/visibility.hpp"

namespace bimproj::planning {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The stages in the order of the design's data flow (paper §3.1.2): targets, the floor, stand
// poses over the feasible region, each target alone at each stand (view cost, collision,
// distance / incidence / sight), the set cover, the travel order, the read-outs.
class Planner {
 public:
  Planner(const Scene& scene, const std::vector<ObjectBases>& objects, const GoalSettings& s)
      : scene_(scene), objects_(objects), s_(s) {}

  Error run(GoalPlan* out);

 private:
  Error find_floor(double* floor_local);

  const Scene& scene_;
  const std::vector<ObjectBases>& objects_;
  const GoalSettings& s_;
  std::vector<Target> targets_;
};

Error Planner::find_floor(double* floor_local) {
  if (std::isfinite(s_.floor_z)) {
    *floor_local = s_.floor_z - scene_.origin().z();
    return Error::ok();
  }
  // The floor is the first candidate surface straight below each target's centre; with
  // several storeys under one target list the lowest is used (set floor_z to choose).
  double best = kInf;
  for (const auto& t : targets_) {
    const Element& e = scene_.element(objects_[t.object].element);
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& v : e.vertices) c += v;
    c /= double(e.vertices.size());
    double hit_t;
    const double depth = c.z() - scene_.bounds().min().z() + 1.0;
    if (scene_.raycast(c, -Eigen::Vector3d::UnitZ(), depth, kRoleCandidate, &hit_t, nullptr))
      best = std::min(best, c.z() - hit_t);
  }
  if (!std::isfinite(best))
    return make_error(BIMPROJ_E_STATE, "no floor found below the projection objects: set planning setting floor_z");
  *floor_local = best;
  return Error::ok();
}

Error Planner::run(GoalPlan* out) {
  GoalPlan plan;
  const Eigen::Vector3d& o = scene_.origin();
  const size_t nobj = objects_.size();
  plan.object_reason.assign(nobj, kReasonNoBase);
  plan.object_goal.assign(nobj, -1);
  plan.object_at_edge.assign(nobj, 0);

  targets_ = make_targets(objects_, s_.los_points);
  if (targets_.empty()) {
    plan.outcome = kOutcomeNoTargets;
    plan.message = nobj ? "no projection object has a base surface" : "the scene has no projection objects";
    *out = std::move(plan);
    return Error::ok();
  }
  // Checked here, not when set: the two ends are set one after the other.
  if (!(s_.pitch_min <= s_.pitch_max))
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "pitch_min must not be above pitch_max");
  double floor = 0;  // scene-local z
  if (auto e = find_floor(&floor)) return e;
  plan.floor_z = floor + o.z();

  Stands stands;
  if (auto e = stand_samples(scene_, objects_, targets_, s_.region_margin, s_.grid_resolution, s_.max_samples, &stands))
    return e;
  for (const auto& p : stands.region.points)
    plan.region_xy.insert(plan.region_xy.end(), {p.x() + o.x(), p.y() + o.y()});
  plan.region_rings = stands.region.ring_start;
  const StandPoses poses = make_stand_poses(std::move(stands.samples), floor, s_);
  const size_t ns = poses.samples.size(), nt = targets_.size();

  StandCollisions collisions(scene_, poses, make_body_shapes(s_.footprint, s_.robot_clearance, s_.robot_height),
                             s_.robot_clearance, s_.robot_height);
  ViewCosts costs(ns, nt, poses.npose);
  StandSearch search{scene_, targets_, poses, collisions, costs, sight_limits(s_)};
  const SingleViews single = check_targets_alone(search, field_of_view(s_));
  const CoverResult cover = set_cover(search, single);
  plan.goals = goals_of(cover.covers, poses, targets_, o);

  if (std::isfinite(s_.start_x) && std::isfinite(s_.start_y) && plan.goals.size() > 1) {
    std::vector<Eigen::Vector2d> at;
    for (const Goal& g : plan.goals) at.emplace_back(g.x, g.y);
    std::vector<Goal> sorted;
    for (size_t i : travel_order(at, Eigen::Vector2d(s_.start_x, s_.start_y))) sorted.push_back(plan.goals[i]);
    plan.goals = std::move(sorted);
  }

  const size_t n_free = read_out_samples(poses, targets_, single, cover.sample_yaw, o, &plan);
  const size_t served = read_out_objects(targets_, single, &plan);
  set_outcome(ns, scene_.stand_area().size(), n_free, served, nt, &plan);
  *out = std::move(plan);
  return Error::ok();
}

}  // namespace

Error plan_goals(const Scene& scene, const std::vector<ObjectBases>& objects, const GoalSettings& settings,
                 GoalPlan* out) {
  Planner p(scene, objects, settings);
  return p.run(out);
}

}  // namespace bimproj::planning

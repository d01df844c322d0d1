// SPDX-License-Identifier: Apache-2.0
// Goal search, read-outs: the plan's goals, its samples and every object's reason, and the
// outcome with its one-line message (goals.hpp GoalPlan), from the earlier stages' tables.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "planning/goals.hpp"
#include "planning/poses.hpp"
#include "planning/set_cover.hpp"
#include "planning/targets.hpp"
#include "planning/visibility.hpp"

namespace bimproj::planning {

/// Rank of a reason along the checks (view -> collision -> distance -> incidence -> sight),
/// so an object's reason is the furthest it ever got: 1 colliding ... 5 occluded, 6 OK, 0 others.
int reason_rank(int32_t reason);

/// The covers as goals in the bim frame (`origin`: the scene's), yaw in (-pi, pi].
std::vector<Goal> goals_of(const std::vector<Cover>& covers, const StandPoses& poses,
                           const std::vector<Target>& targets, const Eigen::Vector3d& origin);

/// plan->samples (with their goal index) and plan->sample_object (sized samples x objects)
/// from the per-target checks; returns how many samples are free at some yaw.
size_t read_out_samples(const StandPoses& poses, const std::vector<Target>& targets, const SingleViews& single,
                        const std::vector<double>& sample_yaw, const Eigen::Vector3d& origin, GoalPlan* plan);

/// plan->object_goal, object_reason and object_at_edge of every target's object (sized per
/// object already); returns how many are served. A target no goal serves keeps the furthest
/// reason any sample gave it (OUT_OF_VIEW if that was OK: seen alone only at yaws that also
/// see objects failing there).
size_t read_out_objects(const std::vector<Target>& targets, const SingleViews& single, GoalPlan* plan);

/// plan->outcome and message: `samples` stand samples of which `free` are free, over a stand
/// area of `stand_area` triangles (0: none set), `served` of `targets` targets served.
void set_outcome(size_t samples, size_t stand_area, size_t free, size_t served, size_t targets, GoalPlan* plan);

}  // namespace bimproj::planning

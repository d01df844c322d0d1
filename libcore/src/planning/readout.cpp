// SPDX-License-Identifier: Apache-2.0
#include "planning/readout.hpp"

#include <cmath>
#include <string>
#include <utility>

namespace bimproj::planning {

namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

int reason_rank(int32_t r) {
  switch (r) {
    case kReasonColliding: return 1;
    case kReasonOutOfView: return 2;
    case kReasonTooFar: return 3;
    case kReasonTooOblique: return 4;
    case kReasonOccluded: return 5;
    case kReasonOk: return 6;
    default: return 0;
  }
}

std::vector<Goal> goals_of(const std::vector<Cover>& covers, const StandPoses& poses,
                           const std::vector<Target>& targets, const Eigen::Vector3d& o) {
  std::vector<Goal> goals;
  for (const Cover& c : covers) {
    Goal g;
    g.x = poses.samples[c.sample].x() + o.x();
    g.y = poses.samples[c.sample].y() + o.y();
    g.yaw = std::remainder(poses.yaw_of(c.pose), 2 * kPi);
    g.pitch = poses.pitch_of(c.pose);
    g.score = c.score;
    g.sample = c.sample;
    for (uint32_t ti : c.targets) g.objects.push_back(targets[ti].object);
    goals.push_back(std::move(g));
  }
  return goals;
}

size_t read_out_samples(const StandPoses& poses, const std::vector<Target>& targets, const SingleViews& single,
                        const std::vector<double>& sample_yaw, const Eigen::Vector3d& o, GoalPlan* plan) {
  const size_t ns = poses.samples.size(), nt = targets.size(), nobj = plan->object_reason.size();
  plan->sample_object.assign(ns * nobj, kReasonNoBase);
  plan->samples.resize(ns);
  size_t n_free = 0;
  for (size_t si = 0; si < ns; ++si) {
    Sample& smp = plan->samples[si];
    smp.x = poses.samples[si].x() + o.x();
    smp.y = poses.samples[si].y() + o.y();
    smp.yaw = std::isnan(sample_yaw[si]) ? sample_yaw[si] : std::remainder(sample_yaw[si], 2 * kPi);
    const bool blocked = single.blocked[si];
    if (!blocked) ++n_free;
    int32_t status = kReasonOutOfView;
    bool any_ok = false;
    for (size_t ti = 0; ti < nt; ++ti) {
      const int32_t r = blocked ? int32_t(kReasonColliding) : single.reason[si * nt + ti];
      plan->sample_object[si * nobj + targets[ti].object] = r;
      if (r == kReasonOk) any_ok = true;
      else if (reason_rank(r) > reason_rank(status)) status = r;
    }
    smp.status = blocked ? int32_t(kReasonColliding) : (any_ok ? int32_t(kReasonOk) : status);
  }
  for (size_t gi = 0; gi < plan->goals.size(); ++gi) plan->samples[plan->goals[gi].sample].goal = int32_t(gi);
  return n_free;
}

size_t read_out_objects(const std::vector<Target>& targets, const SingleViews& single, GoalPlan* plan) {
  const size_t ns = single.blocked.size(), nobj = plan->object_reason.size();
  for (size_t gi = 0; gi < plan->goals.size(); ++gi)
    for (uint32_t k : plan->goals[gi].objects) plan->object_goal[k] = int32_t(gi);
  size_t served = 0;
  for (size_t ti = 0; ti < targets.size(); ++ti) {
    const uint32_t k = targets[ti].object;
    int32_t r = kReasonColliding;
    for (size_t si = 0; si < ns; ++si) {
      const int32_t sr = plan->sample_object[si * nobj + k];
      if (reason_rank(sr) > reason_rank(r)) r = sr;
    }
    if (plan->object_goal[k] >= 0) {
      r = kReasonOk;
      ++served;
      if (single.at_edge[ti]) plan->object_at_edge[k] = 1;
    } else if (r == kReasonOk) r = kReasonOutOfView;  // seen alone only at yaws that also see objects failing there
    plan->object_reason[k] = r;
  }
  return served;
}

void set_outcome(size_t ns, size_t stand_area, size_t n_free, size_t served, size_t nt, GoalPlan* plan) {
  if (ns == 0 && stand_area != 0) {
    plan->outcome = kOutcomeNoFreeSample;
    plan->message = "no sample of the feasible region lies on the floor's stand area (" + std::to_string(stand_area) +
                    " triangles): no stand position on this floor";
  } else if (ns == 0 || n_free == 0) {
    plan->outcome = kOutcomeNoFreeSample;
    plan->message = "robot footprint collides at every yaw of all " + std::to_string(ns) +
                    " samples: no stand position in the feasible region";
  } else if (served == nt) {
    plan->outcome = kOutcomeComplete;
    plan->message = std::to_string(nt) + " object(s) served by " + std::to_string(plan->goals.size()) + " goal(s)";
  } else if (served > 0) {
    plan->outcome = kOutcomePartial;
    plan->message = std::to_string(served) + " of " + std::to_string(nt) + " object(s) served by " +
                    std::to_string(plan->goals.size()) + " goal(s); see the object reasons for the rest";
  } else {
    plan->outcome = kOutcomeNoneServed;
    plan->message = "no free sample serves any object; see the object and sample reasons";
  }
}

}  // namespace bimproj::planning

// SPDX-License-Identifier: Apache-2.0
#include "planning/goals.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>

#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/narrowphase/collision_object.h>

#include "planning/body.hpp"
#include "planning/stands.hpp"
#include "planning/targets.hpp"

namespace bimproj::planning {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;
constexpr uint32_t kOccluders = kRoleCandidate | kRoleObstacle;  // everything already built

// Rank of a reason along the checks (view -> collision -> distance -> incidence -> sight),
// so an object's reason is the furthest it ever got.
int rank(int32_t r) {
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

class Planner {
 public:
  Planner(const Scene& scene, const std::vector<ObjectBases>& objects, const GoalSettings& s)
      : scene_(scene), objects_(objects), s_(s) {}

  Error run(GoalPlan* out);

 private:
  Error find_floor(double* floor_local);
  // A stand pose index j runs over yaw x body pitch: yaw index j / npitch_, pitch index j % npitch_.
  int yaw_index(int j) const { return j / npitch_; }
  double yaw_of(int j) const { return yaw_index(j) * yaw_step_; }
  double pitch_of(int j) const { return pitches_[size_t(j % npitch_)]; }
  bool colliding(size_t si, int j);
  bool all_yaws_collide(size_t si);
  double cost(size_t si, size_t ti, int j) const { return cost_[(si * targets_.size() + ti) * npose_ + j]; }
  int32_t check_geometry(size_t si, size_t ti, int j, double* dist, double* inc);
  Eigen::Isometry3d projector_pose(size_t si, int j) const;

  const Scene& scene_;
  const std::vector<ObjectBases>& objects_;
  const GoalSettings& s_;
  std::vector<Target> targets_;
  std::vector<Eigen::Vector2d> samples_;  // scene-local xy
  double floor_ = 0;                      // scene-local z
  int nyaw_ = 0;                          // yaw candidates
  int npitch_ = 1;                        // body pitch candidates
  int npose_ = 0;                         // nyaw_ * npitch_
  double yaw_step_ = 0;
  std::vector<double> pitches_;  // body pitch candidates [rad], nearest to level first on ties
  // float: with the pitch candidates this is the largest table of the search.
  std::vector<float> cost_;          // samples x targets x poses
  std::vector<int8_t> collide_;      // samples x yaws: -1 unknown, 0 free, 1 colliding
  std::vector<int8_t> all_collide_;  // per sample: -1 unknown
  std::unique_ptr<fcl::CollisionObjectd> prism_, inner_, outer_;
  double max_incidence_floor_ = 0;
  bool have_inner_ = false;
};

// The body pitches about the base frame's y axis through its origin (on the floor under the
// robot centre): T_local_base = Trans · Rz(yaw) · Ry(pitch), the same composition the robot's
// odometry reports and the daemon's T_bim_projector uses (DESIGN.md §2).
Eigen::Isometry3d Planner::projector_pose(size_t si, int j) const {
  Eigen::Isometry3d T_local_base = Eigen::Isometry3d::Identity();
  T_local_base.linear() = (Eigen::AngleAxisd(yaw_of(j), Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(pitch_of(j), Eigen::Vector3d::UnitY()))
                              .toRotationMatrix();
  T_local_base.translation() = Eigen::Vector3d(samples_[si].x(), samples_[si].y(), floor_);
  return T_local_base * s_.T_base_projector;
}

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

// The body band is checked level, whatever the pose's pitch: pitched 20° its ends move about
// 0.35 m · sin 20° ≈ 0.12 m up or down, which this check does not see (an obstacle just above or
// below the band at the body's ends). Pitch changes neither the footprint's reach nor its yaw.
bool Planner::colliding(size_t si, int j) {
  const int yi = yaw_index(j);
  int8_t& c = collide_[si * nyaw_ + yi];
  if (c >= 0) return c == 1;
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.linear() = Eigen::AngleAxisd(yi * yaw_step_, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  tf.translation() = Eigen::Vector3d(samples_[si].x(), samples_[si].y(), floor_);
  prism_->setTransform(tf);
  c = scene_.collides(prism_.get(), kRoleObstacle) ? 1 : 0;
  return c == 1;
}

bool Planner::all_yaws_collide(size_t si) {
  int8_t& a = all_collide_[si];
  if (a >= 0) return a == 1;
  const double zmid = floor_ + 0.5 * (s_.robot_clearance + s_.robot_height);
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = Eigen::Vector3d(samples_[si].x(), samples_[si].y(), zmid);
  // Quick answers first: the disc inside the footprint hits at every yaw; the disc around
  // it misses at every yaw.
  if (have_inner_) {
    inner_->setTransform(tf);
    if (scene_.collides(inner_.get(), kRoleObstacle)) {
      std::fill(collide_.begin() + si * nyaw_, collide_.begin() + (si + 1) * nyaw_, int8_t(1));
      return (a = 1) == 1;
    }
  }
  outer_->setTransform(tf);
  if (!scene_.collides(outer_.get(), kRoleObstacle)) {
    std::fill(collide_.begin() + si * nyaw_, collide_.begin() + (si + 1) * nyaw_, int8_t(0));
    return (a = 0) == 1;
  }
  a = 1;
  for (int yi = 0; yi < nyaw_; ++yi)
    if (!colliding(si, yi * npitch_)) {
      a = 0;
      break;
    }
  return a == 1;
}

int32_t Planner::check_geometry(size_t si, size_t ti, int j, double* dist, double* inc) {
  const Eigen::Vector3d P = projector_pose(si, j).translation();
  double dsum = 0, imax = 0;
  for (const auto& b : targets_[ti].bases) {
    const Eigen::Vector3d r = P - b.centroid;
    const double d = r.norm();
    if (d > s_.max_distance) return kReasonTooFar;
    const double cosang = b.normal.dot(r) / std::max(d, 1e-12);
    if (cosang <= 0.0) return kReasonTooOblique;  // projector behind the surface
    const double ang = std::acos(std::min(1.0, cosang));
    if (ang > (b.floor ? max_incidence_floor_ : s_.max_incidence)) return kReasonTooOblique;
    dsum += d;
    imax = std::max(imax, ang);
  }
  for (const auto& b : targets_[ti].bases)
    for (const auto& q : b.los_points) {
      const Eigen::Vector3d r = P - q;
      const double d = r.norm();
      if (d <= s_.los_end_margin) continue;
      if (scene_.segment_blocked(P, q + r * (s_.los_end_margin / d), kOccluders, nullptr)) return kReasonOccluded;
    }
  *dist = dsum / double(targets_[ti].bases.size());
  *inc = imax;
  return kReasonOk;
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
  if (auto e = find_floor(&floor_)) return e;
  plan.floor_z = floor_ + o.z();

  Stands stands;
  if (auto e = stand_samples(scene_, objects_, targets_, s_.region_margin, s_.grid_resolution, s_.max_samples, &stands))
    return e;
  for (const auto& p : stands.region.points)
    plan.region_xy.insert(plan.region_xy.end(), {p.x() + o.x(), p.y() + o.y()});
  plan.region_rings = stands.region.ring_start;
  samples_ = std::move(stands.samples);

  nyaw_ = std::max(1, int(std::lround(2 * kPi / s_.yaw_step)));
  yaw_step_ = 2 * kPi / nyaw_;
  pitches_ = pitch_candidates(s_.pitch_min, s_.pitch_max, s_.pitch_step);
  npitch_ = int(pitches_.size());
  npose_ = nyaw_ * npitch_;
  max_incidence_floor_ = std::isnan(s_.max_incidence_floor) ? s_.max_incidence : s_.max_incidence_floor;
  const size_t ns = samples_.size(), nt = targets_.size();
  collide_.assign(ns * nyaw_, int8_t(-1));
  all_collide_.assign(ns, int8_t(-1));

  BodyShapes body = make_body_shapes(s_.footprint, s_.robot_clearance, s_.robot_height);
  prism_ = std::move(body.prism);
  inner_ = std::move(body.inner);
  outer_ = std::move(body.outer);
  have_inner_ = inner_ != nullptr;

  // Field-of-view cost: the largest normalised angular offset of any outline point from the
  // frame's centre, each point's offset grown by how far the robot may stop off the goal (the
  // heading / pitch tolerance, plus the bearing change of the position tolerance at that
  // point's distance): <= 1 means every point stays inside the frame wherever the robot stops
  // within its arrival tolerance. Without that margin an object planned at the border is
  // clipped by the first real stop. Minimising it is "most central": the widest margin left.
  const double ax0 = std::atan(s_.tan_x_min), ax1 = std::atan(s_.tan_x_max);
  const double ay0 = std::atan(s_.tan_y_min), ay1 = std::atan(s_.tan_y_max);
  const double cx = 0.5 * (ax0 + ax1), hx = 0.5 * (ax1 - ax0);
  const double cy = 0.5 * (ay0 + ay1), hy = 0.5 * (ay1 - ay0);
  cost_.assign(ns * nt * npose_, std::numeric_limits<float>::infinity());
  // `margin` scales the stopping margin: 1 = the full tolerance, 0 = the exact goal pose.
  auto fill_cost = [&](size_t ti, double margin) {
    for (size_t si = 0; si < ns; ++si)
      for (int j = 0; j < npose_; ++j) {
        const Eigen::Isometry3d T_proj_local = projector_pose(si, j).inverse();
        double c = 0;
        for (const auto& p : targets_[ti].points) {
          const Eigen::Vector3d q = T_proj_local * p;
          if (q.z() < 1e-3) {
            c = kInf;
            break;
          }
          const double m = margin * (s_.stop_yaw_tolerance + std::atan(s_.stop_position_tolerance / q.norm()));
          c = std::max({c, (std::abs(std::atan2(q.x(), q.z()) - cx) + m) / hx,
                        (std::abs(std::atan2(q.y(), q.z()) - cy) + m) / hy});
        }
        cost_[(si * nt + ti) * npose_ + j] = float(c);
      }
  };

  // Each target on its own, per sample: most central in-view yaw that is collision-free,
  // then distance, incidence and line of sight there.
  plan.sample_object.assign(ns * nobj, kReasonNoBase);
  std::vector<int32_t> single(ns * nt, kReasonOutOfView);
  std::vector<char> blocked(ns, 0);
  for (size_t si = 0; si < ns; ++si) blocked[si] = all_yaws_collide(si);  // disc tests first: cheap, decisive for most
  std::vector<int> yaw_order(npose_);
  auto fill_single = [&](size_t ti) {
    for (size_t si = 0; si < ns; ++si) {
      if (blocked[si]) {
        single[si * nt + ti] = kReasonColliding;
        continue;
      }
      std::iota(yaw_order.begin(), yaw_order.end(), 0);
      // stable: equal costs keep the pose order, whose pitch runs nearest-to-level first.
      std::stable_sort(yaw_order.begin(), yaw_order.end(),
                       [&](int a, int b) { return cost(si, ti, a) < cost(si, ti, b); });
      int32_t r = kReasonOutOfView;
      for (int j : yaw_order) {
        if (cost(si, ti, j) > 1.0) break;
        if (colliding(si, j)) {
          r = kReasonColliding;
          continue;
        }
        double d, a;
        r = check_geometry(si, ti, j, &d, &a);
        break;
      }
      single[si * nt + ti] = r;
    }
  };
  // A target no stand serves with the stopping margin is planned at the exact goal pose
  // instead (and flagged: a real stop may clip it) rather than refused; a partition from floor
  // to ceiling, for one, fills the frame's height.
  std::vector<char> at_edge(nt, 0);
  for (size_t ti = 0; ti < nt; ++ti) {
    fill_cost(ti, 1.0);
    fill_single(ti);
    bool ok = false;
    for (size_t si = 0; si < ns && !ok; ++si) ok = single[si * nt + ti] == kReasonOk;
    if (!ok && (s_.stop_yaw_tolerance > 0 || s_.stop_position_tolerance > 0)) {
      fill_cost(ti, 0.0);
      fill_single(ti);
      at_edge[ti] = 1;
    }
  }

  // Greedy set cover (fewest goals first): each round takes the sample and yaw that serve
  // the most remaining targets at once, ties broken by the lower score.
  std::vector<char> remaining(nt, 0);
  for (size_t ti = 0; ti < nt; ++ti)
    for (size_t si = 0; si < ns; ++si)
      if (single[si * nt + ti] == kReasonOk) {
        remaining[ti] = 1;
        break;
      }
  std::vector<double> sample_yaw(ns, std::numeric_limits<double>::quiet_NaN());
  bool first_round = true;
  while (std::count(remaining.begin(), remaining.end(), 1) > 0) {
    struct Cand {
      size_t n = 0;
      double score = kInf;
      size_t si = 0;
      int j = 0;
      std::vector<uint32_t> set;
    } best;
    for (size_t si = 0; si < ns; ++si) {
      struct Y {
        int j;
        size_t n;
        double central;
      };
      std::vector<Y> ys;
      for (int j = 0; j < npose_; ++j) {
        size_t n = 0;
        double central = 0;
        for (size_t ti = 0; ti < nt; ++ti)
          if (remaining[ti] && single[si * nt + ti] == kReasonOk && cost(si, ti, j) <= 1.0) {
            ++n;
            central = std::max(central, cost(si, ti, j));
          }
        if (n) ys.push_back({j, n, central});
      }
      std::stable_sort(ys.begin(), ys.end(),
                       [](const Y& a, const Y& b) { return a.n != b.n ? a.n > b.n : a.central < b.central; });
      Cand local;
      for (const Y& y : ys) {
        if (y.n <= local.n || y.n < best.n) break;
        if (colliding(si, y.j)) continue;
        // Targets that fail distance, incidence or sight at this yaw drop out of its set.
        std::vector<uint32_t> set;
        double dsum = 0, isum = 0;
        for (size_t ti = 0; ti < nt; ++ti) {
          if (!(remaining[ti] && single[si * nt + ti] == kReasonOk && cost(si, ti, y.j) <= 1.0)) continue;
          double d, a;
          if (check_geometry(si, ti, y.j, &d, &a) != kReasonOk) continue;
          dsum += d;
          isum += a;
          set.push_back(uint32_t(ti));
        }
        if (set.size() <= local.n) continue;
        const double score = 0.5 * dsum / (set.size() * s_.max_distance) + 0.5 * isum / (set.size() * s_.max_incidence);
        local = {set.size(), score, si, y.j, set};  // most central yaw of the largest set here
      }
      if (local.n == 0) continue;
      if (first_round) sample_yaw[si] = yaw_of(local.j);
      if (local.n > best.n || (local.n == best.n && local.score < best.score)) best = std::move(local);
    }
    first_round = false;
    if (best.n == 0) break;  // cannot happen while singles are OK; guards the loop
    Goal g;
    g.x = samples_[best.si].x() + o.x();
    g.y = samples_[best.si].y() + o.y();
    g.yaw = std::remainder(yaw_of(best.j), 2 * kPi);
    g.pitch = pitch_of(best.j);
    g.score = best.score;
    g.sample = best.si;
    for (uint32_t ti : best.set) {
      g.objects.push_back(targets_[ti].object);
      remaining[ti] = 0;
    }
    plan.goals.push_back(std::move(g));
  }

  // Travel order from the start: exact over all orders up to 8 goals, nearest-neighbour beyond.
  if (std::isfinite(s_.start_x) && std::isfinite(s_.start_y) && plan.goals.size() > 1) {
    const Eigen::Vector2d start(s_.start_x, s_.start_y);
    const size_t m = plan.goals.size();
    auto at = [&](size_t i) { return Eigen::Vector2d(plan.goals[i].x, plan.goals[i].y); };
    std::vector<size_t> order(m), best_order;
    std::iota(order.begin(), order.end(), 0);
    if (m <= 8) {
      double best_len = kInf;
      do {
        double len = (at(order[0]) - start).norm();
        for (size_t i = 1; i < m; ++i) len += (at(order[i]) - at(order[i - 1])).norm();
        if (len < best_len - 1e-12) {
          best_len = len;
          best_order = order;
        }
      } while (std::next_permutation(order.begin(), order.end()));
    } else {
      std::vector<char> used(m, 0);
      Eigen::Vector2d cur = start;
      for (size_t k = 0; k < m; ++k) {
        size_t bi = 0;
        double bd = kInf;
        for (size_t i = 0; i < m; ++i)
          if (!used[i] && (at(i) - cur).norm() < bd) {
            bd = (at(i) - cur).norm();
            bi = i;
          }
        used[bi] = 1;
        best_order.push_back(bi);
        cur = at(bi);
      }
    }
    std::vector<Goal> sorted;
    for (size_t i : best_order) sorted.push_back(plan.goals[i]);
    plan.goals = std::move(sorted);
  }

  // Read-outs: samples, per-sample per-object reasons, objects.
  plan.samples.resize(ns);
  size_t n_free = 0;
  for (size_t si = 0; si < ns; ++si) {
    Sample& smp = plan.samples[si];
    smp.x = samples_[si].x() + o.x();
    smp.y = samples_[si].y() + o.y();
    smp.yaw = std::isnan(sample_yaw[si]) ? sample_yaw[si] : std::remainder(sample_yaw[si], 2 * kPi);
    const bool blocked = all_yaws_collide(si);
    if (!blocked) ++n_free;
    int32_t status = kReasonOutOfView;
    bool any_ok = false;
    for (size_t ti = 0; ti < nt; ++ti) {
      const int32_t r = blocked ? int32_t(kReasonColliding) : single[si * nt + ti];
      plan.sample_object[si * nobj + targets_[ti].object] = r;
      if (r == kReasonOk) any_ok = true;
      else if (rank(r) > rank(status)) status = r;
    }
    smp.status = blocked ? int32_t(kReasonColliding) : (any_ok ? int32_t(kReasonOk) : status);
  }
  for (size_t gi = 0; gi < plan.goals.size(); ++gi) {
    plan.samples[plan.goals[gi].sample].goal = int32_t(gi);
    for (uint32_t k : plan.goals[gi].objects) plan.object_goal[k] = int32_t(gi);
  }
  size_t served = 0;
  for (size_t ti = 0; ti < nt; ++ti) {
    const uint32_t k = targets_[ti].object;
    int32_t r = kReasonColliding;
    for (size_t si = 0; si < ns; ++si) {
      const int32_t sr = plan.sample_object[si * nobj + k];
      if (rank(sr) > rank(r)) r = sr;
    }
    if (plan.object_goal[k] >= 0) {
      r = kReasonOk;
      ++served;
      if (at_edge[ti]) plan.object_at_edge[k] = 1;
    } else if (r == kReasonOk) r = kReasonOutOfView;  // seen alone only at yaws that also see objects failing there
    plan.object_reason[k] = r;
  }

  if (ns == 0 && !scene_.stand_area().empty()) {
    plan.outcome = kOutcomeNoFreeSample;
    plan.message = "no sample of the feasible region lies on the floor's stand area (" +
                   std::to_string(scene_.stand_area().size()) + " triangles): no stand position on this floor";
  } else if (ns == 0 || n_free == 0) {
    plan.outcome = kOutcomeNoFreeSample;
    plan.message = "robot footprint collides at every yaw of all " + std::to_string(ns) +
                   " samples: no stand position in the feasible region";
  } else if (served == nt) {
    plan.outcome = kOutcomeComplete;
    plan.message = std::to_string(nt) + " object(s) served by " + std::to_string(plan.goals.size()) + " goal(s)";
  } else if (served > 0) {
    plan.outcome = kOutcomePartial;
    plan.message = std::to_string(served) + " of " + std::to_string(nt) + " object(s) served by " +
                   std::to_string(plan.goals.size()) + " goal(s); see the object reasons for the rest";
  } else {
    plan.outcome = kOutcomeNoneServed;
    plan.message = "no free sample serves any object; see the object and sample reasons";
  }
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

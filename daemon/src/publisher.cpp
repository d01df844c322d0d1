// SPDX-License-Identifier: Apache-2.0
#include "publisher.hpp"

#include <algorithm>
#include <climits>
#include <vector>

#include "coverage.hpp"

namespace bimprojd {
namespace {

// The daemon's verdicts go on the wire as they are: each must equal its LCM constant (and, through
// localizer.hpp, the header's enum; tests/python/test_abi_drift.py checks the .lcm files against it).
using AlignMsg = bimproj::alignment_t;
using RelocMsg = bimproj::relocalization_t;
static_assert(AlignMsg::OUTCOME_ALIGNED == kAlignOk && AlignMsg::OUTCOME_AMBIGUOUS == kAlignAmbiguous &&
                  AlignMsg::OUTCOME_REFUSED == kAlignRefused && AlignMsg::OUTCOME_INSUFFICIENT == kAlignInsufficient &&
                  AlignMsg::OUTCOME_FAILED == kAlignFailed,
              "AlignOutcome drifted from alignment_t.OUTCOME_*");
static_assert(RelocMsg::OUTCOME_OK == kRelocOk && RelocMsg::OUTCOME_DEGENERATE == kRelocDegenerate &&
                  RelocMsg::OUTCOME_POOR_FIT == kRelocPoorFit && RelocMsg::OUTCOME_NO_DATA == kRelocNoData &&
                  RelocMsg::OUTCOME_FAILED == kRelocFailed,
              "RelocOutcome drifted from relocalization_t.OUTCOME_*");

// The paper's Table 1, which ALIGNMENT and RELOCALIZATION carry under the same field names.
template <class Result, class Msg>
void copy_table1(const Result& r, Msg* m) {
  m->planes_detected = r.planes_detected;
  m->planes_matched = r.planes_matched;
  m->matched_ratio = r.matched_ratio;
  m->distance_mean = r.distance_mean;
  m->distance_rmse = r.distance_rmse;
  m->distance_max = r.distance_max;
  m->normal_error_mean = r.normal_mean;
  m->normal_error_rmse = r.normal_rmse;
  m->normal_error_max = r.normal_max;
}

std::vector<bimproj::map_plane_t> wire_planes(const std::vector<MapPlane>& planes) {
  std::vector<bimproj::map_plane_t> out;
  out.reserve(planes.size());
  for (const MapPlane& p : planes) {
    bimproj::map_plane_t q{};
    std::copy(p.centroid, p.centroid + 3, q.centroid);
    std::copy(p.normal, p.normal + 3, q.normal);
    q.offset = p.offset;
    q.orientation = static_cast<int8_t>(p.orientation);
    q.label = static_cast<int8_t>(p.label);
    q.num_inliers = static_cast<int32_t>(std::min<uint64_t>(p.num_inliers, INT32_MAX));
    q.rms = p.rms;
    q.area = p.area;
    for (size_t k = 0; k + 2 < p.hull.size(); k += 3) q.hull.push_back({p.hull[k], p.hull[k + 1], p.hull[k + 2]});
    q.num_hull = static_cast<int32_t>(q.hull.size());
    for (const auto& o : p.openings) {
      bimproj::plane_opening_t w{};
      w.type = static_cast<int8_t>(o.type);
      std::copy(o.corner_min, o.corner_min + 3, w.corner_min);
      std::copy(o.corner_max, o.corner_max + 3, w.corner_max);
      w.width = o.width;
      w.height = o.height;
      w.sill = o.sill;
      q.openings.push_back(w);
    }
    q.num_openings = static_cast<int32_t>(q.openings.size());
    out.push_back(std::move(q));
  }
  return out;
}

std::vector<bimproj::plane_match_t> wire_matches(const std::vector<PlaneMatch>& matches) {
  std::vector<bimproj::plane_match_t> out;
  for (const PlaneMatch& x : matches) {
    bimproj::plane_match_t q{};
    q.plane_index = static_cast<int32_t>(x.plane_index);
    q.surface_index = static_cast<int32_t>(x.surface_index);
    q.surface_guid = x.surface_guid;
    q.surface_label = static_cast<int8_t>(x.surface_label);
    q.distance = x.distance;
    q.angle = x.angle;
    q.semantic = x.semantic ? 1 : 0;
    out.push_back(std::move(q));
  }
  return out;
}

std::vector<bimproj::surface_residual_t> wire_surfaces(const std::vector<SurfaceResidual>& surfaces) {
  std::vector<bimproj::surface_residual_t> out;
  for (const auto& x : surfaces) {
    bimproj::surface_residual_t q{};
    q.surface_index = static_cast<int32_t>(x.surface_index);
    q.surface_guid = x.surface_guid;
    q.surface_label = static_cast<int8_t>(x.surface_label);
    q.num_points = static_cast<int32_t>(std::min<int64_t>(x.points, INT32_MAX));
    q.mean = x.mean;
    q.rms = x.rms;
    q.flagged = x.flagged ? 1 : 0;
    out.push_back(std::move(q));
  }
  return out;
}

constexpr double kIdentity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

}  // namespace

void to_pose(const double T[16], bimproj::pose3d_t* p) {
  if (bimproj_transform_to_quaternion(T, p->position, p->orientation) != BIMPROJ_OK) {
    p->position[0] = p->position[1] = p->position[2] = 0;
    p->orientation[0] = 1, p->orientation[1] = p->orientation[2] = p->orientation[3] = 0;
  }
}

bimproj::alignment_t alignment_message(const AlignmentResult& r, const AlignmentContext& c, const Config& cfg) {
  bimproj::alignment_t m{};
  m.utime = c.utime;
  m.attempt = c.attempt;
  m.trigger = c.trigger;
  m.site_id = c.site_id;
  m.outcome = static_cast<int8_t>(r.outcome);
  m.reason = r.message.substr(0, 1000);
  m.accepted = c.accepted ? 1 : 0;
  m.has_best = r.has_best ? 1 : 0;
  to_pose(r.has_best ? r.T_bim_map : kIdentity, &m.T_bim_map);
  m.score = r.score;
  m.n_geom = r.n_geom;
  m.n_sem = r.n_sem;
  m.has_runner_up = r.has_runner_up ? 1 : 0;
  to_pose(r.has_runner_up ? r.T_bim_map_runner_up : kIdentity, &m.T_bim_map_runner_up);
  m.runner_up_score = r.runner_up;
  m.hypotheses = r.hypotheses;
  m.map_points = r.map_points;
  m.segment_time = r.segment_s;
  m.align_time = r.align_s;
  m.planes = wire_planes(r.planes);
  m.num_planes = static_cast<int32_t>(m.planes.size());
  m.matches = wire_matches(r.matches);
  m.num_matches = static_cast<int32_t>(m.matches.size());
  copy_table1(r, &m);
  m.coverage = coverage_to_wire(r.coverage, cfg, c.utime);
  m.zone = c.zone.substr(0, 300);
  m.zone_discarded = r.zone_discarded;
  return m;
}

bimproj::relocalization_t relocalization_message(const RelocResult& r, const RelocContext& c) {
  bimproj::relocalization_t m{};
  m.utime = c.utime;
  m.attempt = c.attempt;
  m.site_id = c.site_id;
  m.goal_id = c.goal_id;
  m.outcome = static_cast<int8_t>(r.outcome);
  m.reason = r.message.substr(0, 1000);
  m.accepted = c.accepted ? 1 : 0;
  m.has_estimate = r.has_estimate ? 1 : 0;
  to_pose(r.T_bim_base_prior, &m.T_bim_base_prior);
  const double* T_bim_base = r.has_estimate ? r.T_bim_base : kIdentity;
  to_pose(T_bim_base, &m.T_bim_base);
  double T_bp[16];
  bimproj_transform_compose(T_bim_base, c.T_base_projector ? c.T_base_projector : kIdentity, T_bp);
  to_pose(T_bp, &m.T_bim_projector);
  to_pose(r.has_estimate ? r.T_bim_map : kIdentity, &m.T_bim_map);
  // LCM doubles travel as IEEE 754: infinities (a singular Hessian) arrive as such.
  std::copy(r.covariance, r.covariance + 36, m.covariance);
  std::copy(r.eigenvalues, r.eigenvalues + 6, m.eigenvalues);
  for (size_t i = 0; i < r.degenerate_directions.size(); ++i) {
    m.degenerate_directions.push_back(
        {r.degenerate_directions[i][0], r.degenerate_directions[i][1], r.degenerate_directions[i][2]});
    m.degenerate_kinds.push_back(r.degenerate_kinds[i]);
  }
  m.num_degenerate = static_cast<int32_t>(m.degenerate_kinds.size());
  m.sweeps = r.sweeps;
  m.points_in = r.points_in;
  m.points_used = r.points_used;
  m.inliers = r.inliers;
  m.inlier_ratio = r.inlier_ratio;
  m.rms = r.rmse;
  m.iterations = r.iterations;
  m.collect_time = c.collect_s;
  m.register_time = r.register_s;
  m.planes_time = r.planes_s;
  m.surfaces = wire_surfaces(r.surfaces);
  m.num_surfaces = static_cast<int32_t>(m.surfaces.size());
  m.planes = wire_planes(r.planes);
  m.num_planes = static_cast<int32_t>(m.planes.size());
  m.matches = wire_matches(r.matches);
  m.num_matches = static_cast<int32_t>(m.matches.size());
  copy_table1(r, &m);
  return m;
}

bimproj::nav_goal_t nav_goal_message(const NavGoal& g) {
  bimproj::nav_goal_t m{};
  m.utime = g.utime;
  m.goal_id = g.goal_id;
  m.cancel = g.cancel ? 1 : 0;
  to_pose(g.T_map_goal, &m.pose);
  m.position_tolerance = g.position_tolerance;
  m.yaw_tolerance = g.yaw_tolerance;
  m.pitch_tolerance = g.pitch_tolerance;
  return m;
}

bimproj::command_ack_t ack_message(const bimproj::command_t& cmd, int64_t utime, int8_t result,
                                   const std::string& reason, const char* state_name, int64_t run_id) {
  bimproj::command_ack_t a{};
  a.utime = utime;
  a.nonce = cmd.nonce;
  a.verb = cmd.verb.substr(0, 64);
  a.goal_id = cmd.goal_id.substr(0, 256);
  a.result = result;
  a.reason = reason.substr(0, 1000);
  a.state_name = state_name;
  a.run_id = run_id;
  return a;
}

}  // namespace bimprojd

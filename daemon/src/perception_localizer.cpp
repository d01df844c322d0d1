// SPDX-License-Identifier: Apache-2.0
#include "perception_localizer.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace bimprojd {
namespace {

double mono_s() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

std::string fmt_s(int64_t utime) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f s", double(utime) * 1e-6);
  return b;
}

}  // namespace

const char* reloc_outcome_name(int outcome) {
  switch (outcome) {
    case kRelocOk: return "ok";
    case kRelocDegenerate: return "degenerate";
    case kRelocPoorFit: return "poor_fit";
    case kRelocNoData: return "no_data";
    case kRelocFailed: return "failed";
  }
  return "?";
}

const char* align_outcome_name(int outcome) {
  switch (outcome) {
    case kAlignOk: return "aligned";
    case kAlignAmbiguous: return "ambiguous";
    case kAlignRefused: return "refused";
    case kAlignInsufficient: return "insufficient";
    case kAlignFailed: return "failed";
  }
  return "?";
}

PerceptionLocalizer::PerceptionLocalizer(const Config& config) : cfg_(config) {
  auto free_all = [&] {
    bimproj_local_map_free(map_);
    bimproj_plane_set_free(planes_);
    bimproj_alignment_free(aligner_);
    bimproj_relocalizer_free(reloc_);
    bimproj_plane_set_free(scan_planes_);
  };
  if (bimproj_local_map_new(&map_) != BIMPROJ_OK || bimproj_plane_set_new(&planes_) != BIMPROJ_OK ||
      bimproj_alignment_new(&aligner_) != BIMPROJ_OK || bimproj_relocalizer_new(&reloc_) != BIMPROJ_OK ||
      bimproj_plane_set_new(&scan_planes_) != BIMPROJ_OK) {
    free_all();
    throw std::runtime_error("perception: out of memory");
  }
  auto fail = [&](const char* what, const char* name, const char* msg) {
    const std::string e = std::string("perception: ") + what + " setting " + name + ": " + msg;
    free_all();
    throw std::runtime_error(e);
  };
  const std::pair<const char*, double> lm[] = {
      {"voxel_size", cfg_.map_voxel_size_m},
      {"max_points", double(cfg_.map_max_points)},
      {"keep_radius", cfg_.map_keep_radius_m},
      {"min_range", cfg_.map_min_range_m},
      {"max_range", cfg_.map_max_range_m},
      {"max_linear_speed", cfg_.map_max_linear_speed_mps},
      {"max_angular_speed", cfg_.map_max_angular_speed_rps},
      {"icp_enable", cfg_.map_icp ? 1.0 : 0.0},
  };
  for (const auto& [k, v] : lm)
    if (bimproj_local_map_set_param(map_, k, v) != BIMPROJ_OK) fail("local map", k, bimproj_local_map_last_error(map_));
  const std::pair<const char*, double> ps[] = {
      {"distance_threshold", cfg_.planes_distance_threshold_m},
      {"min_inliers", double(cfg_.planes_min_inliers)},
      {"min_area", cfg_.planes_min_area_m2},
  };
  // The static scan's planes (re-localisation's Table 1) are segmented with the same settings.
  for (bimproj_plane_set* set : {planes_, scan_planes_})
    for (const auto& [k, v] : ps)
      if (bimproj_plane_set_set_param(set, k, v) != BIMPROJ_OK) fail("planes", k, bimproj_plane_set_last_error(set));
  const std::pair<const char*, double> al[] = {
      {"max_distance", cfg_.align_max_distance_m},       {"min_score", cfg_.align_min_score},
      {"ambiguity_margin", cfg_.align_ambiguity_margin}, {"min_match_ratio", cfg_.align_min_match_ratio},
      {"verify", cfg_.align_verify ? 1.0 : 0.0},         {"min_support", cfg_.align_min_support},
      {"ambiguity_area", cfg_.align_ambiguity_area_m2},  {"refine_robust_scale", cfg_.align_refine_robust_scale_m},
  };
  for (const auto& [k, v] : al)
    if (bimproj_alignment_set_param(aligner_, k, v) != BIMPROJ_OK)
      fail("alignment", k, bimproj_alignment_last_error(aligner_));
  const auto& lx = cfg_.T_base_lidar_xyzrpy;
  const std::pair<const char*, double> rl[] = {
      {"voxel_fine", cfg_.reloc_voxel_m},
      {"inlier_distance", cfg_.reloc_inlier_distance_m},
      {"min_inlier_ratio", cfg_.reloc_min_inlier_ratio},
      {"max_rms", cfg_.reloc_max_rms_m},
      {"min_constraint", cfg_.reloc_min_constraint},
      {"max_prior_translation", cfg_.reloc_max_prior_translation_m},
      {"max_prior_rotation", cfg_.reloc_max_prior_rotation_rad},
      {"deviation", cfg_.reloc_deviation_m},
      {"min_range", cfg_.map_min_range_m},
      {"max_range", std::min(cfg_.map_max_range_m, 1000.0)},
      // Surfaces are seen from the LiDAR: their normal side faces it (relocalization.hpp).
      {"sensor_x", lx[0]},
      {"sensor_y", lx[1]},
      {"sensor_z", lx[2]},
  };
  for (const auto& [k, v] : rl)
    if (bimproj_relocalizer_set_param(reloc_, k, v) != BIMPROJ_OK)
      fail("reloc", k, bimproj_relocalizer_last_error(reloc_));
  const auto& x = cfg_.T_base_lidar_xyzrpy;
  const double xyz[3] = {x[0], x[1], x[2]}, rpy[3] = {x[3], x[4], x[5]};
  double T[16];
  if (bimproj_transform_from_xyz_rpy(xyz, rpy, T) != BIMPROJ_OK ||
      bimproj_local_map_set_extrinsics(map_, T) != BIMPROJ_OK)
    fail("robot", "T_base_lidar", bimproj_local_map_last_error(map_));
}

PerceptionLocalizer::~PerceptionLocalizer() {
  bimproj_plane_set_free(scan_planes_);
  bimproj_relocalizer_free(reloc_);
  bimproj_alignment_free(aligner_);
  bimproj_plane_set_free(planes_);
  bimproj_local_map_free(map_);
}

size_t PerceptionLocalizer::map_points() const {
  const float* p = nullptr;
  size_t n = 0;
  bimproj_local_map_points(map_, &p, nullptr, &n);
  return n;
}

void PerceptionLocalizer::reset() {
  bimproj_local_map_clear(map_);
  bimproj_plane_set_clear(planes_);
  pending_.clear();
  have_odom_ = false;
  ++map_version_;
  ++stats_.map_restarts;
}

std::string PerceptionLocalizer::add_odometry(int64_t utime, const double T_map_base[16]) {
  std::string problem;
  const bimproj_status st = bimproj_local_map_add_odometry(map_, utime, T_map_base);
  if (st != BIMPROJ_OK) {
    if (have_odom_ && utime <= odom_utime_)
      return std::string("odometry at ") + fmt_s(utime) + " is not newer than the last pose";
    if (st != BIMPROJ_E_OUT_OF_RANGE)
      return std::string("odometry at ") + fmt_s(utime) + ": " + bimproj_local_map_last_error(map_);
    // A jump: the robot's odometry frame moved under the map. Start over from this pose.
    problem = std::string("odometry jump at ") + fmt_s(utime) + " (" + bimproj_local_map_last_error(map_) +
              "): local map restarted, " + std::to_string(map_points()) + " points dropped";
    ++stats_.odometry_jumps;
    const size_t unplaced = pending_.size();
    reset();
    stats_.sweeps_unplaced += static_cast<int64_t>(unplaced);
    if (bimproj_local_map_add_odometry(map_, utime, T_map_base) != BIMPROJ_OK)
      return problem + "; new pose refused: " + bimproj_local_map_last_error(map_);
  }
  have_odom_ = true;
  odom_utime_ = utime;
  const std::string f = flush();
  return f.empty() ? problem : (problem.empty() ? f : problem + "; " + f);
}

std::string PerceptionLocalizer::add_scan(int64_t utime, const float* points_lidar, size_t n,
                                          const int32_t* time_offset_us) {
  if (n == 0 || !points_lidar) {
    ++stats_.sweeps_unplaced;
    return "lidar sweep at " + fmt_s(utime) + " has no points";
  }
  Sweep s;
  s.utime = utime;
  s.end_utime = utime;
  s.points.assign(points_lidar, points_lidar + 3 * n);
  if (time_offset_us) {
    s.time_s.resize(n);
    int32_t tmax = 0;
    for (size_t i = 0; i < n; ++i) {
      s.time_s[i] = float(time_offset_us[i] * 1e-6);
      tmax = std::max(tmax, time_offset_us[i]);
    }
    s.end_utime = utime + tmax;
  }
  pending_.push_back(std::move(s));
  std::string problem;
  // Sweeps that odometry never covered: too many, or too old against this one.
  while (pending_.size() > kMaxPending ||
         (pending_.size() > 1 && utime - pending_.front().end_utime > kMaxPendingAgeUs)) {
    ++stats_.sweeps_unplaced;
    problem = "lidar sweep at " + fmt_s(pending_.front().utime) + " dropped: no odometry covered it within " +
              std::to_string(kMaxPendingAgeUs / 1000) + " ms";
    pending_.pop_front();
  }
  const std::string f = flush();
  return f.empty() ? problem : f;
}

std::string PerceptionLocalizer::flush() {
  std::string problem;
  while (have_odom_ && !pending_.empty() && pending_.front().end_utime <= odom_utime_) {
    const std::string p = place(&pending_.front());
    if (!p.empty()) problem = p;
    pending_.pop_front();
  }
  return problem;
}

std::string PerceptionLocalizer::place(Sweep* s) {
  const size_t n = s->points.size() / 3;
  const bimproj_status st =
      bimproj_local_map_add_scan(map_, s->utime, s->points.data(), n, s->time_s.empty() ? nullptr : s->time_s.data());
  if (st != BIMPROJ_OK) {
    ++stats_.sweeps_unplaced;
    return "lidar sweep at " + fmt_s(s->utime) + " not placed (" + bimproj_status_str(st) +
           "): " + bimproj_local_map_last_error(map_);
  }
  ++stats_.sweeps_added;
  ++map_version_;
  return "";
}

bool PerceptionLocalizer::segment(std::string* why) {
  if (planes_version_ == map_version_) return true;
  const size_t n = map_points();
  if (n == 0) {
    bimproj_plane_set_clear(planes_);
    planes_version_ = map_version_;
    segment_s_ = 0;
    *why = "the local map is empty (no sweep placed with odometry yet)";
    return false;
  }
  const double t0 = mono_s();
  const bimproj_status st = bimproj_plane_set_segment_local_map(planes_, map_);
  segment_s_ = mono_s() - t0;
  ++stats_.segmentations;
  if (st != BIMPROJ_OK) {
    *why = std::string("plane segmentation failed: ") + bimproj_plane_set_last_error(planes_);
    return false;
  }
  planes_version_ = map_version_;
  return true;
}

Coverage PerceptionLocalizer::coverage() {
  Coverage c;
  c.map_points = static_cast<int64_t>(map_points());
  std::string why;
  if (!segment(&why)) {
    c.why = why;
    return c;
  }
  size_t count = 0;
  bimproj_plane_set_count(planes_, &count);
  std::vector<std::pair<double, double>> dirs;  // unit (x, y) of each large wall
  double wall_area = 0, wall_voxels = 0;
  for (size_t i = 0; i < count; ++i) {
    double normal[3], area = 0;
    int orientation = 0, label = 0;
    size_t inliers = 0;
    if (bimproj_plane_set_get(planes_, i, nullptr, normal, nullptr, &orientation, &label, &inliers, nullptr, &area,
                              nullptr) != BIMPROJ_OK)
      continue;
    if (label == BIMPROJ_LABEL_FLOOR) c.floor = true;
    if (orientation != BIMPROJ_PLANE_VERTICAL || area < cfg_.align_auto_min_wall_area_m2) continue;
    const double h = std::hypot(normal[0], normal[1]);
    if (h <= 0) continue;
    ++c.walls;
    dirs.emplace_back(normal[0] / h, normal[1] / h);
    wall_area += area;
    wall_voxels += double(inliers);
  }
  // One map voxel on a wall covers about voxel_size^2 of it.
  if (wall_area > 0)
    c.wall_fill = std::min(1.0, wall_voxels * cfg_.map_voxel_size_m * cfg_.map_voxel_size_m / wall_area);
  c.wall_area = wall_area;
  // Two directions suffice for a fix: a pair at least kCoverageMinPairAngle from parallel.
  // Walls whose normals are closer than that to (anti-)parallel give no yaw + translation fix
  // together. The widest pair is reported so an operator sees how close the map is.
  c.directions = dirs.empty() ? 0 : 1;
  double widest = 0;  // |sin| of the widest pair
  for (size_t i = 0; i < dirs.size(); ++i)
    for (size_t j = i + 1; j < dirs.size(); ++j)
      widest = std::max(widest, std::fabs(dirs[i].first * dirs[j].second - dirs[i].second * dirs[j].first));
  c.max_angle = std::asin(std::min(1.0, widest));
  if (widest >= std::sin(kCoverageMinPairAngle)) c.directions = 2;
  if (c.walls < cfg_.align_auto_min_walls) {
    char b[160];
    std::snprintf(b, sizeof b, "%d of %lld wall planes of >= %.1f m^2 (align.auto_min_walls)", c.walls,
                  (long long)cfg_.align_auto_min_walls, cfg_.align_auto_min_wall_area_m2);
    c.why = b;
  } else if (c.directions < 2)
    c.why = "all walls are parallel (widest pair " + std::to_string(int(std::lround(c.max_angle * 180 / M_PI))) +
            " deg, 30 deg wanted)";
  else if (!c.floor) c.why = "no floor plane";
  else if (cfg_.align_min_wall_fill > 0 && c.wall_fill < cfg_.align_min_wall_fill)
    c.why = "walls only " + std::to_string(int(std::lround(100 * c.wall_fill))) + "% filled (align.min_wall_fill " +
            std::to_string(int(std::lround(100 * cfg_.align_min_wall_fill))) +
            "%): too sparse to see doors and windows";
  c.ready = c.why.empty();
  return c;
}

std::vector<MapPlane> PerceptionLocalizer::read_planes(const bimproj_plane_set* set) {
  size_t count = 0;
  bimproj_plane_set_count(set, &count);
  std::vector<MapPlane> planes(count);
  for (size_t i = 0; i < count; ++i) {
    MapPlane& p = planes[i];
    size_t inl = 0;
    bimproj_plane_set_get(set, i, p.centroid, p.normal, &p.offset, &p.orientation, &p.label, &inl, &p.rms, &p.area,
                          &p.opening_mask);
    p.num_inliers = inl;
    const double* hv = nullptr;
    size_t nh = 0;
    if (bimproj_plane_set_hull(set, i, &hv, &nh) == BIMPROJ_OK && hv) p.hull.assign(hv, hv + 3 * nh);
    size_t no = 0;
    bimproj_plane_set_opening_count(set, i, &no);
    p.openings.resize(no);
    for (size_t k = 0; k < no; ++k) {
      auto& o = p.openings[k];
      bimproj_plane_set_opening_get(set, i, k, &o.type, o.corner_min, o.corner_max, &o.width, &o.height, &o.sill);
    }
  }
  return planes;
}

void PerceptionLocalizer::set_zone(const AlignZone& zone) {
  zone_ok_ = true;
  zone_error_.clear();
  bimproj_alignment_zone_clear(aligner_);
  if (!zone.active()) return;
  // Every call is checked: a zone that did not reach the aligner must fail the attempt, never
  // silently widen it to the whole site.
  auto check = [&](bimproj_status st) {
    if (st != BIMPROJ_OK && zone_ok_) {
      zone_ok_ = false;
      zone_error_ = std::string("work zone: ") + bimproj_alignment_last_error(aligner_);
    }
  };
  for (const auto* list : {&zone.work, &zone.hint})
    for (const AlignZone::Region& g : *list)
      check(bimproj_alignment_zone_add(aligner_, list == &zone.work ? BIMPROJ_ZONE_WORK : BIMPROJ_ZONE_HINT,
                                       g.any_floor ? std::nan("") : g.floor_z, g.xy.data(), g.xy.size() / 2));
  if (zone.has_yaw) check(bimproj_alignment_zone_yaw(aligner_, zone.yaw, zone.yaw_tolerance));
  if (zone.has_robot) check(bimproj_alignment_set_robot(aligner_, zone.robot_map, zone.robot_yaw_map));
}

AlignmentResult PerceptionLocalizer::align() {
  AlignmentResult r;
  if (!zone_ok_) {
    r.outcome = kAlignFailed;
    r.message = zone_error_;
    return r;
  }
  r.map_points = static_cast<int64_t>(map_points());
  if (!site_) {
    r.outcome = kAlignFailed;
    r.message = "no site map";
    return r;
  }
  std::string why;
  if (!segment(&why)) {
    r.outcome = r.map_points == 0 ? kAlignInsufficient : kAlignFailed;
    r.message = why;
    return r;
  }
  r.segment_s = segment_s_;
  r.coverage = coverage();  // the segmentation is cached: this only walks the planes
  r.planes = read_planes(planes_);
  const double t0 = mono_s();
  int outcome = -1;
  const bimproj_status st = bimproj_alignment_run(aligner_, planes_, site_, &outcome);
  r.align_s = mono_s() - t0;
  if (st != BIMPROJ_OK) {
    r.outcome = kAlignFailed;
    r.message = std::string("alignment failed: ") + bimproj_alignment_last_error(aligner_);
    return r;
  }
  const char* reason = "";
  bimproj_alignment_verdict(aligner_, &outcome, &reason);
  r.outcome = outcome;
  r.message = reason ? reason : "";
  size_t ng = 0, ns = 0;
  r.has_best = bimproj_alignment_hypothesis(aligner_, 0, r.T_bim_map, &r.score, &ng, &ns) == BIMPROJ_OK;
  r.n_geom = int32_t(ng), r.n_sem = int32_t(ns);
  r.has_runner_up =
      bimproj_alignment_hypothesis(aligner_, 1, r.T_bim_map_runner_up, &r.runner_up, nullptr, nullptr) == BIMPROJ_OK;
  if (r.outcome == kAlignAmbiguous)
    for (int rank = 0; rank < 4; ++rank) {
      AlignHypothesis h;
      if (bimproj_alignment_hypothesis(aligner_, rank, h.T_bim_map, &h.score, nullptr, nullptr) != BIMPROJ_OK) break;
      r.contenders.push_back(h);
    }
  double m[BIMPROJ_METRIC_COUNT] = {0};
  bimproj_alignment_metrics(aligner_, m, BIMPROJ_METRIC_COUNT, nullptr);
  r.planes_detected = int32_t(m[BIMPROJ_METRIC_DETECTED]);
  r.planes_matched = int32_t(m[BIMPROJ_METRIC_MATCHED]);
  r.matched_ratio = m[BIMPROJ_METRIC_RATIO];
  r.distance_mean = m[BIMPROJ_METRIC_DISTANCE_MEAN];
  r.distance_rmse = m[BIMPROJ_METRIC_DISTANCE_RMSE];
  r.distance_max = m[BIMPROJ_METRIC_DISTANCE_MAX];
  r.normal_mean = m[BIMPROJ_METRIC_NORMAL_MEAN];
  r.normal_rmse = m[BIMPROJ_METRIC_NORMAL_RMSE];
  r.normal_max = m[BIMPROJ_METRIC_NORMAL_MAX];
  r.hypotheses = int32_t(m[BIMPROJ_METRIC_HYPOTHESES]);
  r.zone_discarded = int32_t(m[BIMPROJ_METRIC_ZONE_DISCARDED]);
  size_t nm = 0;
  bimproj_alignment_match_count(aligner_, &nm);
  for (size_t i = 0; i < nm; ++i) {
    size_t pi = 0, si = 0;
    PlaneMatch pm;
    int sem = 0;
    if (bimproj_alignment_match_get(aligner_, i, &pi, &si, &pm.distance, &pm.angle, &sem) != BIMPROJ_OK) continue;
    pm.plane_index = uint32_t(pi);
    pm.surface_index = uint32_t(si);
    pm.semantic = sem != 0;
    const char* guid = nullptr;
    bimproj_site_map_surface_get(site_, si, &guid, nullptr, &pm.surface_label, nullptr, nullptr, nullptr);
    pm.surface_guid = guid ? guid : "";
    r.matches.push_back(std::move(pm));
  }
  r.ok = r.outcome == kAlignOk && bimproj_alignment_transform(aligner_, r.T_bim_map) == BIMPROJ_OK;
  if (r.outcome == kAlignOk && !r.ok) {
    r.outcome = kAlignFailed;
    r.message = std::string("aligned but no transform: ") + bimproj_alignment_last_error(aligner_);
  }
  // Optional extra guard (align.min_wall_fill, off by default): libcore verifies each claim on
  // point evidence and reports sparse maps that hide the openings as ambiguous itself
  // (tests/bench/bench_align_quality.py measures it), so this only adds caution on request.
  if (r.ok && cfg_.align_min_wall_fill > 0) {
    const Coverage& c = r.coverage;
    if (c.wall_fill < cfg_.align_min_wall_fill) {
      r.ok = false;
      r.outcome = kAlignInsufficient;
      r.message = "not claimed: walls only " + std::to_string(int(std::lround(100 * c.wall_fill))) +
                  "% filled (align.min_wall_fill " + std::to_string(int(std::lround(100 * cfg_.align_min_wall_fill))) +
                  "%), too sparse to tell a mirrored room apart";
    }
  }
  return r;
}

namespace {

void apply(const double T[16], const double p[3], double out[3]) {
  for (int r = 0; r < 3; ++r) out[r] = T[4 * r] * p[0] + T[4 * r + 1] * p[1] + T[4 * r + 2] * p[2] + T[4 * r + 3];
}
void rotate(const double T[16], const double v[3], double out[3]) {
  for (int r = 0; r < 3; ++r) out[r] = T[4 * r] * v[0] + T[4 * r + 1] * v[1] + T[4 * r + 2] * v[2];
}

// Surfaces a static-scan plane of `label` may be: walls to walls and columns, floors to
// anything walkable, ceilings to ceilings, slab soffits and coverings.
uint32_t surface_mask(int label) {
  switch (label) {
    case BIMPROJ_LABEL_WALL: return (1u << BIMPROJ_LABEL_WALL) | (1u << BIMPROJ_LABEL_COLUMN);
    case BIMPROJ_LABEL_FLOOR:
      return (1u << BIMPROJ_LABEL_FLOOR) | (1u << BIMPROJ_LABEL_SLAB) | (1u << BIMPROJ_LABEL_COVERING);
    case BIMPROJ_LABEL_CEILING:
      return (1u << BIMPROJ_LABEL_CEILING) | (1u << BIMPROJ_LABEL_SLAB) | (1u << BIMPROJ_LABEL_COVERING);
    default: return 0;
  }
}

// Gates for a static-scan plane to site-map surface match. Alignment uses the paper's 11.5 deg /
// 0.2 m because T_bim_map may be decimetres off; after re-localisation the pose is good to a
// millimetre, so a plane 2 deg or 5 cm off its surface is not that surface (a plane the
// segmenter fitted across the floor and a box, a light fixture on a ceiling). As-built
// deviations of a real surface show in the per-surface residuals, not here.
constexpr double kMatchMinCos = 0.99939, kMatchMaxDistance = 0.05;

// T_map_base at `t` from time-ordered samples: translation interpolated linearly, rotation by
// slerp; clamped to the first/last sample outside their span.
void odometry_at(const std::vector<int64_t>& ut, const std::vector<double>& T, int64_t t, double out[16]) {
  const auto it = std::lower_bound(ut.begin(), ut.end(), t);
  if (it == ut.begin() || it == ut.end()) {
    const size_t k = it == ut.begin() ? 0 : ut.size() - 1;
    std::copy(&T[16 * k], &T[16 * k] + 16, out);
    return;
  }
  const size_t k1 = size_t(it - ut.begin()), k0 = k1 - 1;
  const double f = double(t - ut[k0]) / double(std::max<int64_t>(1, ut[k1] - ut[k0]));
  double t0[3], q0[4], t1[3], q1[4];
  bimproj_transform_to_quaternion(&T[16 * k0], t0, q0);
  bimproj_transform_to_quaternion(&T[16 * k1], t1, q1);
  double dot = q0[0] * q1[0] + q0[1] * q1[1] + q0[2] * q1[2] + q0[3] * q1[3];
  if (dot < 0) {
    for (double& x : q1) x = -x;
    dot = -dot;
  }
  double a = 1 - f, b = f;
  if (dot < 0.9995) {
    const double th = std::acos(std::min(1.0, dot)), sn = std::sin(th);
    a = std::sin((1 - f) * th) / sn, b = std::sin(f * th) / sn;
  }
  double q[4], tt[3], nq = 0;
  for (int i = 0; i < 4; ++i) q[i] = a * q0[i] + b * q1[i], nq += q[i] * q[i];
  for (double& x : q) x /= std::sqrt(nq);
  for (int i = 0; i < 3; ++i) tt[i] = (1 - f) * t0[i] + f * t1[i];
  bimproj_transform_from_quaternion(tt, q, out);
}

// The static scan's points in the stand's base frame (that of its last sweep, scan.T_map_base):
// each sweep with the odometry of its firing time, so that a creeping body (below the stationary
// thresholds) does not smear the cloud.
std::vector<float> deskew_to_stand(const StaticScan& scan, const double T_base_lidar[16]) {
  double T_base_map[16];
  bimproj_transform_inverse(scan.T_map_base, T_base_map);
  const size_t n = scan.points_lidar.size() / 3;
  std::vector<float> pts(scan.points_lidar.size());
  const bool per_point = scan.time_offset_us.size() == n && !scan.odom_utime.empty() &&
                         scan.odom_T_map_base.size() == 16 * scan.odom_utime.size();
  for (size_t k = 0; k < scan.sweep_start.size(); ++k) {
    const size_t b = scan.sweep_start[k], e = k + 1 < scan.sweep_start.size() ? scan.sweep_start[k + 1] : n;
    // Poses over the sweep in kSlots slots of its firing time, from the odometry around it (a
    // standing legged body sways 2 deg/s; one pose per 100 ms sweep tilted the lab's scan by
    // 0.05 deg). Without per-point times or odometry history: the sweep's arrival pose.
    constexpr int kSlots = 32;
    int32_t t0 = 0, t1 = 0;
    if (per_point && e > b) {
      t0 = *std::min_element(scan.time_offset_us.begin() + long(b), scan.time_offset_us.begin() + long(e));
      t1 = *std::max_element(scan.time_offset_us.begin() + long(b), scan.time_offset_us.begin() + long(e));
    }
    const int slots = per_point && t1 > t0 ? kSlots : 1;
    std::vector<std::array<double, 16>> T_stand_lidar(static_cast<size_t>(slots));
    for (int q = 0; q < slots; ++q) {
      double T_map_base_t[16];
      if (slots > 1) {
        const int64_t t = scan.sweep_utime[k] + t0 + int64_t((t1 - t0) * (q + 0.5) / slots);
        odometry_at(scan.odom_utime, scan.odom_T_map_base, t, T_map_base_t);
      } else if (scan.sweep_T_map_base.size() >= 16 * (k + 1)) {
        std::copy(&scan.sweep_T_map_base[16 * k], &scan.sweep_T_map_base[16 * k] + 16, T_map_base_t);
      } else {
        std::copy(scan.T_map_base, scan.T_map_base + 16, T_map_base_t);
      }
      double T_stand_t[16];
      bimproj_transform_compose(T_base_map, T_map_base_t, T_stand_t);
      bimproj_transform_compose(T_stand_t, T_base_lidar, T_stand_lidar[size_t(q)].data());
    }
    for (size_t i = b; i < e && i < n; ++i) {
      int q = 0;
      if (slots > 1) q = std::min(slots - 1, int(int64_t(scan.time_offset_us[i] - t0) * slots / std::max(1, t1 - t0)));
      const double p[3] = {scan.points_lidar[3 * i], scan.points_lidar[3 * i + 1], scan.points_lidar[3 * i + 2]};
      double v[3];
      apply(T_stand_lidar[size_t(q)].data(), p, v);
      for (int a = 0; a < 3; ++a) pts[3 * i + a] = float(v[a]);
    }
  }
  return pts;
}

// What a finished registration says: verdict, estimate, covariance, degenerate directions, the
// per-surface as-built residuals and the metrics. `run_outcome` is bimproj_relocalizer_run's.
void read_registration(bimproj_relocalizer* reloc, const bimproj_site_map* site, int run_outcome, RelocResult* r) {
  const char* reason = "";
  int outcome = run_outcome;
  bimproj_relocalizer_verdict(reloc, &outcome, &reason);
  r->outcome = outcome;
  r->message = reason ? reason : "";
  r->has_estimate = bimproj_relocalizer_estimate(reloc, r->T_bim_base) == BIMPROJ_OK;
  bimproj_relocalizer_covariance(reloc, r->covariance, r->eigenvalues);
  size_t nd = 0;
  bimproj_relocalizer_degenerate_count(reloc, &nd);
  for (size_t i = 0; i < nd; ++i) {
    std::array<double, 3> d{};
    int kind = 0;
    if (bimproj_relocalizer_degenerate_get(reloc, i, d.data(), &kind) != BIMPROJ_OK) continue;
    r->degenerate_directions.push_back(d);
    r->degenerate_kinds.push_back(int8_t(kind));
  }
  size_t ns = 0;
  bimproj_relocalizer_surface_count(reloc, &ns);
  for (size_t i = 0; i < ns; ++i) {
    SurfaceResidual x;
    size_t si = 0, np = 0;
    int fl = 0;
    if (bimproj_relocalizer_surface_get(reloc, i, &si, &np, &x.mean, &x.rms, &fl) != BIMPROJ_OK) continue;
    x.surface_index = uint32_t(si);
    x.points = int64_t(np);
    x.flagged = fl != 0;
    const char* guid = nullptr;
    bimproj_site_map_surface_get(site, si, &guid, nullptr, &x.surface_label, nullptr, nullptr, nullptr);
    x.surface_guid = guid ? guid : "";
    r->surfaces.push_back(std::move(x));
  }
  double m[BIMPROJ_RELOC_METRIC_COUNT] = {0};
  bimproj_relocalizer_metrics(reloc, m, BIMPROJ_RELOC_METRIC_COUNT, nullptr);
  r->points_in = int32_t(m[BIMPROJ_RELOC_METRIC_POINTS_IN]);
  r->points_used = int32_t(m[BIMPROJ_RELOC_METRIC_POINTS_USED]);
  r->inliers = int32_t(m[BIMPROJ_RELOC_METRIC_INLIERS]);
  r->inlier_ratio = m[BIMPROJ_RELOC_METRIC_INLIER_RATIO];
  r->rmse = m[BIMPROJ_RELOC_METRIC_RMS];
  r->iterations = int32_t(m[BIMPROJ_RELOC_METRIC_ITERATIONS]);
  r->register_s = m[BIMPROJ_RELOC_METRIC_TIME];
}

}  // namespace

// Table-1 figures after re-localisation: the static scan segmented into planes (in bim, so
// that labels follow gravity) and each wall, floor and ceiling matched to its nearest
// compatible site-map surface. Planes go out in the base frame.
void PerceptionLocalizer::static_scan_planes(const std::vector<float>& pts_base, RelocResult* r) {
  const double t0 = mono_s();
  const size_t n = pts_base.size() / 3;
  std::vector<float> pts_bim(pts_base.size());
  for (size_t i = 0; i < n; ++i) {
    const double p[3] = {pts_base[3 * i], pts_base[3 * i + 1], pts_base[3 * i + 2]};
    double q[3];
    apply(r->T_bim_base, p, q);
    for (int a = 0; a < 3; ++a) pts_bim[3 * i + a] = float(q[a]);
  }
  if (bimproj_plane_set_segment(scan_planes_, pts_bim.data(), nullptr, n) != BIMPROJ_OK) {
    r->planes_s = mono_s() - t0;
    return;
  }
  std::vector<MapPlane> planes = read_planes(scan_planes_);
  double T_base_bim[16];
  bimproj_transform_inverse(r->T_bim_base, T_base_bim);
  double sum = 0, sum_sq = 0, nsum = 0, nsum_sq = 0;
  for (uint32_t i = 0; i < planes.size(); ++i) {
    MapPlane& p = planes[i];
    const uint32_t mask = surface_mask(p.label);
    if (mask) {
      ++r->planes_detected;
      size_t si = 0;
      double dist = 0;
      if (bimproj_site_map_nearest_surface(site_, p.centroid, mask, &si, &dist) == BIMPROJ_OK) {
        const char* guid = nullptr;
        double sn[3], off = 0;
        int lab = 0;
        bimproj_site_map_surface_get(site_, si, &guid, nullptr, &lab, sn, &off, nullptr);
        const double c = std::fabs(sn[0] * p.normal[0] + sn[1] * p.normal[1] + sn[2] * p.normal[2]);
        const double d = std::fabs(sn[0] * p.centroid[0] + sn[1] * p.centroid[1] + sn[2] * p.centroid[2] - off);
        if (c >= kMatchMinCos && d <= kMatchMaxDistance) {
          PlaneMatch m;
          m.plane_index = i;
          m.surface_index = uint32_t(si);
          m.surface_guid = guid ? guid : "";
          m.surface_label = lab;
          m.distance = d;
          m.angle = std::acos(std::min(1.0, c));
          m.semantic = true;
          sum += d, sum_sq += d * d, nsum += m.angle, nsum_sq += m.angle * m.angle;
          r->distance_max = std::max(r->distance_max, d);
          r->normal_max = std::max(r->normal_max, m.angle);
          r->matches.push_back(std::move(m));
        }
      }
    }
    // Into the base frame for the wire.
    double c[3], nrm[3];
    apply(T_base_bim, p.centroid, c);
    rotate(T_base_bim, p.normal, nrm);
    std::copy(c, c + 3, p.centroid);
    std::copy(nrm, nrm + 3, p.normal);
    p.offset = nrm[0] * c[0] + nrm[1] * c[1] + nrm[2] * c[2];
    for (size_t k = 0; k + 2 < p.hull.size(); k += 3) {
      double h[3];
      apply(T_base_bim, &p.hull[k], h);
      std::copy(h, h + 3, &p.hull[k]);
    }
    for (auto& o : p.openings) {
      double a[3], b[3];
      apply(T_base_bim, o.corner_min, a);
      apply(T_base_bim, o.corner_max, b);
      for (int q = 0; q < 3; ++q) o.corner_min[q] = std::min(a[q], b[q]), o.corner_max[q] = std::max(a[q], b[q]);
    }
  }
  const double m = double(r->matches.size());
  r->planes_matched = int32_t(r->matches.size());
  r->matched_ratio = r->planes_detected ? m / r->planes_detected : 0;
  if (m > 0) {
    r->distance_mean = sum / m, r->distance_rmse = std::sqrt(sum_sq / m);
    r->normal_mean = nsum / m, r->normal_rmse = std::sqrt(nsum_sq / m);
  }
  r->planes = std::move(planes);
  r->planes_s = mono_s() - t0;
}

RelocResult PerceptionLocalizer::relocalize(const StaticScan& scan, const double T_bim_map_prior[16]) {
  RelocResult r;
  r.sweeps = int32_t(scan.sweep_start.size());
  if (!site_) {
    r.message = "no site map";
    return r;
  }
  if (reloc_site_ != site_) {
    if (bimproj_relocalizer_set_site_map(reloc_, site_) != BIMPROJ_OK) {
      r.outcome = kRelocNoData;
      r.message = std::string("site map has nothing to re-localise against: ") + bimproj_relocalizer_last_error(reloc_);
      return r;
    }
    reloc_site_ = site_;
  }
  double T_base_lidar[16];
  {
    const auto& x = cfg_.T_base_lidar_xyzrpy;
    const double xyz[3] = {x[0], x[1], x[2]}, rpy[3] = {x[3], x[4], x[5]};
    bimproj_transform_from_xyz_rpy(xyz, rpy, T_base_lidar);
  }
  const std::vector<float> pts = deskew_to_stand(scan, T_base_lidar);
  const size_t n = pts.size() / 3;
  bimproj_transform_compose(T_bim_map_prior, scan.T_map_base, r.T_bim_base_prior);
  int outcome = -1;
  if (bimproj_relocalizer_run(reloc_, pts.data(), n, r.T_bim_base_prior, &outcome) != BIMPROJ_OK) {
    r.message = std::string("re-localisation failed: ") + bimproj_relocalizer_last_error(reloc_);
    return r;
  }
  read_registration(reloc_, site_, outcome, &r);
  if (r.has_estimate) {
    double T_base_map2[16];
    bimproj_transform_inverse(scan.T_map_base, T_base_map2);
    bimproj_transform_compose(r.T_bim_base, T_base_map2, r.T_bim_map);
    static_scan_planes(pts, &r);
  }
  r.ok = r.outcome == kRelocOk && bimproj_relocalizer_transform(reloc_, r.T_bim_base) == BIMPROJ_OK;
  return r;
}

std::unique_ptr<Localizer> make_localizer(const Config& config) {
  return std::make_unique<PerceptionLocalizer>(config);
}

}  // namespace bimprojd

// SPDX-License-Identifier: Apache-2.0
// C API of perception: local map, plane set, alignment. Argument checks, copies in and
// out, error text on the handle; the algorithms live in perception/.
#include <cmath>
#include <cstring>
#include <string>

#include "bimproj/bimproj.h"
#include "capi/handle.hpp"
#include "capi/site_map_handle.hpp"
#include "geometry/tolerances.hpp"
#include "geometry/transform.hpp"
#include "perception/alignment.hpp"
#include "perception/local_map.hpp"
#include "perception/plane_segmentation.hpp"
#include "sitemap/site_map.hpp"

// The internal enums are passed out as the header's values: a drifting copy does not compile
// (int{} on the C side: the two are different enum types).
static_assert(bimproj::kAligned == int{BIMPROJ_ALIGN_OK} && bimproj::kAmbiguous == int{BIMPROJ_ALIGN_AMBIGUOUS} &&
                  bimproj::kRefusedLowScore == int{BIMPROJ_ALIGN_REFUSED} &&
                  bimproj::kInsufficient == int{BIMPROJ_ALIGN_INSUFFICIENT},
              "AlignmentOutcome drifted from bimproj_alignment_outcome");
static_assert(bimproj::kPlaneOther == int{BIMPROJ_PLANE_OTHER} &&
                  bimproj::kPlaneHorizontal == int{BIMPROJ_PLANE_HORIZONTAL} &&
                  bimproj::kPlaneVertical == int{BIMPROJ_PLANE_VERTICAL},
              "PlaneOrientation drifted from bimproj_plane_orientation");
static_assert(bimproj::kOpeningDoor == int{BIMPROJ_OPENING_DOOR} &&
                  bimproj::kOpeningWindow == int{BIMPROJ_OPENING_WINDOW},
              "OpeningType drifted from bimproj_opening");

struct bimproj_local_map : bimproj::HandleBase {
  bimproj::LocalMap map;
};

struct bimproj_plane_set : bimproj::HandleBase {
  bimproj::PlaneSegmentationSettings settings;
  std::vector<bimproj::DetectedPlane> planes;
  std::vector<std::vector<uint32_t>> inliers;
  std::vector<std::vector<double>> hull_xyz;  // flat copies for borrowing
  void set(std::vector<bimproj::DetectedPlane> p, std::vector<std::vector<uint32_t>> in) {
    planes = std::move(p);
    inliers = std::move(in);
    inliers.resize(planes.size());
    hull_xyz.clear();
    for (const auto& pl : planes) {
      std::vector<double> h;
      for (const auto& v : pl.hull) h.insert(h.end(), {v.x(), v.y(), v.z()});
      hull_xyz.push_back(std::move(h));
    }
  }
};

struct bimproj_alignment : bimproj::HandleBase {
  bimproj::AlignmentSettings settings;
  bimproj::AlignmentZone zone;
  bool ran = false;
  bimproj::AlignmentResult result;
};

using bimproj::guarded;

namespace {

// bimproj_plane_set_add: a normal shorter than this is zero, and a hull vertex farther than
// kHullOffPlaneM from the plane through the centroid is refused [m].
constexpr double kMinNormalNorm = 1e-9;
constexpr double kHullOffPlaneM = 0.05;
// Largest yaw tolerance of an alignment zone: pi, rounded up so that pi itself passes [rad].
constexpr double kMaxYawToleranceRad = 3.15;

template <class H>
bimproj_status need(H* h, bool ok, const char* what) {
  if (ok) return BIMPROJ_OK;
  return h->fail(BIMPROJ_E_INVALID_ARGUMENT, what);
}

template <class H>
bimproj_status make_handle(H** out) {
  if (!out) return BIMPROJ_E_INVALID_ARGUMENT;
  *out = nullptr;
  try {
    *out = new H();
  } catch (...) { return BIMPROJ_E_NO_MEMORY; }
  return BIMPROJ_OK;
}

template <class H, class S>
bimproj_status set_param(H* h, S& settings, const char* name, double value) {
  if (!h) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(h, [&] {
    if (auto s = need(h, name != nullptr, "setting name is NULL")) return s;
    return h->done(bimproj::set_setting(settings.table(), name, value));
  });
}

template <class H, class S>
bimproj_status get_param(const H* ch, const S& settings, const char* name, double* value) {
  if (!ch || !value) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* h = const_cast<H*>(ch);  // last_error is the only thing touched
  return guarded(h, [&] {
    if (auto s = need(h, name != nullptr, "setting name is NULL")) return s;
    S copy = settings;
    return h->done(bimproj::get_setting(copy.table(), name, value));
  });
}

bimproj_status plane_index(const bimproj_plane_set* ps, size_t i) {
  if (i < ps->planes.size()) return BIMPROJ_OK;
  return const_cast<bimproj_plane_set*>(ps)->fail(
      BIMPROJ_E_OUT_OF_RANGE, "plane index " + std::to_string(i) + " >= count " + std::to_string(ps->planes.size()));
}

void copy3(double* out, const Eigen::Vector3d& v) {
  if (out)
    for (int k = 0; k < 3; ++k) out[k] = v[k];
}

}  // namespace

extern "C" {

/* ---------------------------------------------------------------- local map */

bimproj_status bimproj_local_map_new(bimproj_local_map** out) { return make_handle(out); }
void bimproj_local_map_free(bimproj_local_map* map) { delete map; }
const char* bimproj_local_map_last_error(const bimproj_local_map* map) {
  return map ? map->last_error.c_str() : "invalid handle (NULL)";
}

bimproj_status bimproj_local_map_set_param(bimproj_local_map* map, const char* name, double value) {
  if (!map) return BIMPROJ_E_INVALID_ARGUMENT;
  if (name && std::strcmp(name, "voxel_size") == 0 && map->map.size() > 0)
    return map->fail(BIMPROJ_E_STATE, "voxel_size cannot change on a non-empty map; clear it first");
  return set_param(map, map->map.settings, name, value);
}

bimproj_status bimproj_local_map_get_param(const bimproj_local_map* map, const char* name, double* value) {
  if (!map) return BIMPROJ_E_INVALID_ARGUMENT;
  return get_param(map, map->map.settings, name, value);
}

bimproj_status bimproj_local_map_set_extrinsics(bimproj_local_map* map, const double T_base_lidar[16]) {
  if (!map) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(map, [&] {
    if (auto s = need(map, T_base_lidar != nullptr, "T_base_lidar is NULL")) return s;
    Eigen::Isometry3d T;
    if (auto e = bimproj::transform_from_array(T_base_lidar, bimproj::kRigidTol, &T)) return map->fail(e);
    map->map.set_T_base_lidar(T);
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_local_map_add_odometry(bimproj_local_map* map, int64_t utime, const double T_map_base[16]) {
  if (!map) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(map, [&] {
    if (auto s = need(map, T_map_base != nullptr, "T_map_base is NULL")) return s;
    Eigen::Isometry3d T;
    if (auto e = bimproj::transform_from_array(T_map_base, bimproj::kRigidTol, &T)) {
      map->map.count_rejected_odometry();
      return map->fail(e);
    }
    return map->done(map->map.add_odometry(utime, T));
  });
}

bimproj_status bimproj_local_map_add_scan(bimproj_local_map* map, int64_t utime, const float* points_lidar, size_t n,
                                          const float* time_offsets) {
  if (!map) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(map, [&] {
    if (auto s = need(map, points_lidar != nullptr || n == 0, "points_lidar is NULL")) return s;
    return map->done(map->map.add_scan(utime, points_lidar, n, time_offsets));
  });
}

bimproj_status bimproj_local_map_points(const bimproj_local_map* map, const float** points, const float** view_dirs,
                                        size_t* n) {
  if (!map || !points || !n) return BIMPROJ_E_INVALID_ARGUMENT;
  *n = map->map.size();
  *points = *n ? map->map.points().data() : nullptr;
  if (view_dirs) *view_dirs = *n ? map->map.view_dirs().data() : nullptr;
  return BIMPROJ_OK;
}

bimproj_status bimproj_local_map_stats(const bimproj_local_map* map, uint64_t* out, size_t cap, size_t* count) {
  if (!map || (!out && cap > 0)) return BIMPROJ_E_INVALID_ARGUMENT;
  const auto& s = map->map.stats();
  const uint64_t v[BIMPROJ_LOCAL_MAP_STAT_COUNT] = {
      s.scans_added,        s.scans_rejected,        s.points_in,         s.points_non_finite, s.points_out_of_range,
      s.points_dropped_cap, s.points_dropped_radius, s.odometry_accepted, s.odometry_rejected, s.icp_applied,
      s.icp_refused,        map->map.size()};
  for (size_t i = 0; i < cap && i < BIMPROJ_LOCAL_MAP_STAT_COUNT; ++i) out[i] = v[i];
  if (count) *count = BIMPROJ_LOCAL_MAP_STAT_COUNT;
  return BIMPROJ_OK;
}

bimproj_status bimproj_local_map_pose(const bimproj_local_map* map, double T_map_base[16]) {
  if (!map || !T_map_base) return BIMPROJ_E_INVALID_ARGUMENT;
  if (!map->map.has_pose()) return const_cast<bimproj_local_map*>(map)->fail(BIMPROJ_E_STATE, "no odometry pose yet");
  bimproj::transform_to_array(map->map.latest_T_map_base(), T_map_base);
  return BIMPROJ_OK;
}

bimproj_status bimproj_local_map_correction(const bimproj_local_map* map, double T[16]) {
  if (!map || !T) return BIMPROJ_E_INVALID_ARGUMENT;
  bimproj::transform_to_array(map->map.correction(), T);
  return BIMPROJ_OK;
}

bimproj_status bimproj_local_map_clear(bimproj_local_map* map) {
  if (!map) return BIMPROJ_E_INVALID_ARGUMENT;
  map->map.clear();
  return BIMPROJ_OK;
}

/* ---------------------------------------------------------------- plane set */

bimproj_status bimproj_plane_set_new(bimproj_plane_set** out) { return make_handle(out); }
void bimproj_plane_set_free(bimproj_plane_set* set) { delete set; }
const char* bimproj_plane_set_last_error(const bimproj_plane_set* set) {
  return set ? set->last_error.c_str() : "invalid handle (NULL)";
}

bimproj_status bimproj_plane_set_set_param(bimproj_plane_set* set, const char* name, double value) {
  if (!set) return BIMPROJ_E_INVALID_ARGUMENT;
  return set_param(set, set->settings, name, value);
}

bimproj_status bimproj_plane_set_get_param(const bimproj_plane_set* set, const char* name, double* value) {
  if (!set) return BIMPROJ_E_INVALID_ARGUMENT;
  return get_param(set, set->settings, name, value);
}

bimproj_status bimproj_plane_set_segment(bimproj_plane_set* set, const float* points, const float* view_dirs,
                                         size_t n) {
  if (!set) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(set, [&] {
    if (auto s = need(set, points != nullptr || n == 0, "points is NULL")) return s;
    std::vector<bimproj::DetectedPlane> planes;
    std::vector<std::vector<uint32_t>> inl;
    if (auto e = bimproj::segment_planes(points, view_dirs, n, set->settings, &planes, &inl, nullptr))
      return set->fail(e);
    set->set(std::move(planes), std::move(inl));
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_plane_set_segment_local_map(bimproj_plane_set* set, const bimproj_local_map* map) {
  if (!set) return BIMPROJ_E_INVALID_ARGUMENT;
  if (!map) return set->fail(BIMPROJ_E_INVALID_ARGUMENT, "local map is NULL");
  const size_t n = map->map.size();
  if (n == 0) return set->fail(BIMPROJ_E_STATE, "the local map is empty");
  return bimproj_plane_set_segment(set, map->map.points().data(), map->map.view_dirs().data(), n);
}

bimproj_status bimproj_plane_set_add(bimproj_plane_set* set, const double centroid[3], const double normal[3],
                                     int label, const double* hull, size_t num_hull, uint32_t opening_mask,
                                     size_t* index) {
  if (!set) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(set, [&] {
    if (auto s = need(set, centroid && normal && hull, "centroid, normal and hull must not be NULL")) return s;
    if (auto s = need(set, num_hull >= 3, "a hull needs at least 3 vertices")) return s;
    if (label < 0 || label >= BIMPROJ_LABEL_COUNT)
      return set->fail(BIMPROJ_E_OUT_OF_RANGE, "label " + std::to_string(label) + " is not a bimproj_label");
    if (opening_mask & ~uint32_t((1u << BIMPROJ_OPENING_DOOR) | (1u << BIMPROJ_OPENING_WINDOW)))
      return set->fail(BIMPROJ_E_OUT_OF_RANGE, "opening_mask has unknown bits");
    bimproj::DetectedPlane p;
    p.centroid = Eigen::Vector3d(centroid[0], centroid[1], centroid[2]);
    const Eigen::Vector3d nn(normal[0], normal[1], normal[2]);
    if (!p.centroid.allFinite() || !nn.allFinite())
      return set->fail(BIMPROJ_E_NOT_FINITE, "centroid or normal is NaN/Inf");
    if (nn.norm() < kMinNormalNorm) return set->fail(BIMPROJ_E_GEOMETRY, "normal has zero length");
    p.normal = nn.normalized();
    p.offset = p.normal.dot(p.centroid);
    for (size_t k = 0; k < num_hull; ++k) {
      const Eigen::Vector3d v(hull[3 * k], hull[3 * k + 1], hull[3 * k + 2]);
      if (!v.allFinite()) return set->fail(BIMPROJ_E_NOT_FINITE, "hull vertex is NaN/Inf");
      if (std::abs(p.normal.dot(v) - p.offset) > kHullOffPlaneM)
        return set->fail(BIMPROJ_E_GEOMETRY, "hull vertex " + std::to_string(k) + " is off the plane");
      p.hull.push_back(v);
    }
    const bimproj::PlaneSegmentationSettings& s = set->settings;
    const double nz = std::abs(p.normal.z());
    p.orientation = nz >= std::cos(s.vertical_tolerance)   ? bimproj::kPlaneHorizontal
                    : nz <= std::sin(s.vertical_tolerance) ? bimproj::kPlaneVertical
                                                           : bimproj::kPlaneOther;
    Eigen::Vector3d area = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < num_hull; ++k)
      area += (p.hull[k] - p.centroid).cross(p.hull[(k + 1) % num_hull] - p.centroid);
    p.area = 0.5 * area.norm();
    const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
    if (p.orientation == bimproj::kPlaneVertical) {
      p.axis_u = z.cross(p.normal).normalized();
      p.axis_v = p.normal.cross(p.axis_u);
    } else {
      bimproj::plane_basis(p.normal, &p.axis_u, &p.axis_v);
    }
    p.label = label;
    p.opening_mask = opening_mask;
    auto planes = set->planes;
    auto inl = set->inliers;
    planes.push_back(std::move(p));
    inl.emplace_back();
    set->set(std::move(planes), std::move(inl));
    if (index) *index = set->planes.size() - 1;
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_plane_set_count(const bimproj_plane_set* set, size_t* count) {
  if (!set || !count) return BIMPROJ_E_INVALID_ARGUMENT;
  *count = set->planes.size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_plane_set_get(const bimproj_plane_set* set, size_t i, double centroid[3], double normal[3],
                                     double* offset, int* orientation, int* label, size_t* num_inliers, double* rms,
                                     double* area, uint32_t* opening_mask) {
  if (!set) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = plane_index(set, i)) return s;
  const auto& p = set->planes[i];
  copy3(centroid, p.centroid);
  copy3(normal, p.normal);
  if (offset) *offset = p.offset;
  if (orientation) *orientation = p.orientation;
  if (label) *label = p.label;
  if (num_inliers) *num_inliers = p.num_inliers;
  if (rms) *rms = p.rms;
  if (area) *area = p.area;
  if (opening_mask) *opening_mask = p.opening_mask;
  return BIMPROJ_OK;
}

bimproj_status bimproj_plane_set_hull(const bimproj_plane_set* set, size_t i, const double** vertices, size_t* n) {
  if (!set || !vertices || !n) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = plane_index(set, i)) return s;
  *vertices = set->hull_xyz[i].empty() ? nullptr : set->hull_xyz[i].data();
  *n = set->hull_xyz[i].size() / 3;
  return BIMPROJ_OK;
}

bimproj_status bimproj_plane_set_inliers(const bimproj_plane_set* set, size_t i, const uint32_t** indices, size_t* n) {
  if (!set || !indices || !n) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = plane_index(set, i)) return s;
  *indices = set->inliers[i].empty() ? nullptr : set->inliers[i].data();
  *n = set->inliers[i].size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_plane_set_opening_count(const bimproj_plane_set* set, size_t i, size_t* count) {
  if (!set || !count) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = plane_index(set, i)) return s;
  *count = set->planes[i].openings.size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_plane_set_opening_get(const bimproj_plane_set* set, size_t i, size_t k, int* type,
                                             double corner_min[3], double corner_max[3], double* width, double* height,
                                             double* sill) {
  if (!set) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = plane_index(set, i)) return s;
  const auto& p = set->planes[i];
  if (k >= p.openings.size())
    return const_cast<bimproj_plane_set*>(set)->fail(
        BIMPROJ_E_OUT_OF_RANGE,
        "opening index " + std::to_string(k) + " >= count " + std::to_string(p.openings.size()));
  const auto& o = p.openings[k];
  if (type) *type = o.type;
  copy3(corner_min, p.centroid + o.uv_min.x() * p.axis_u + o.uv_min.y() * p.axis_v);
  copy3(corner_max, p.centroid + o.uv_max.x() * p.axis_u + o.uv_max.y() * p.axis_v);
  if (width) *width = o.width;
  if (height) *height = o.height;
  if (sill) *sill = o.sill;
  return BIMPROJ_OK;
}

bimproj_status bimproj_plane_set_clear(bimproj_plane_set* set) {
  if (!set) return BIMPROJ_E_INVALID_ARGUMENT;
  set->set({}, {});
  return BIMPROJ_OK;
}

/* ---------------------------------------------------------------- alignment */

bimproj_status bimproj_alignment_new(bimproj_alignment** out) { return make_handle(out); }
void bimproj_alignment_free(bimproj_alignment* al) { delete al; }
const char* bimproj_alignment_last_error(const bimproj_alignment* al) {
  return al ? al->last_error.c_str() : "invalid handle (NULL)";
}

bimproj_status bimproj_alignment_set_param(bimproj_alignment* al, const char* name, double value) {
  if (!al) return BIMPROJ_E_INVALID_ARGUMENT;
  return set_param(al, al->settings, name, value);
}

bimproj_status bimproj_alignment_get_param(const bimproj_alignment* al, const char* name, double* value) {
  if (!al) return BIMPROJ_E_INVALID_ARGUMENT;
  return get_param(al, al->settings, name, value);
}

bimproj_status bimproj_alignment_run(bimproj_alignment* al, const bimproj_plane_set* planes,
                                     const bimproj_site_map* site, int* outcome) {
  if (!al) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(al, [&] {
    if (auto s = need(al, planes && site, "planes and site map must not be NULL")) return s;
    bimproj::AlignmentResult r;
    if (auto e = bimproj::align_planes(planes->planes, site->map, al->settings, &r, &al->zone)) return al->fail(e);
    al->result = std::move(r);
    al->ran = true;
    if (outcome) *outcome = al->result.outcome;
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_alignment_zone_add(bimproj_alignment* al, int kind, double floor_z, const double* xy, size_t n) {
  if (!al) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(al, [&] {
    if (kind != BIMPROJ_ZONE_WORK && kind != BIMPROJ_ZONE_HINT)
      return al->fail(BIMPROJ_E_INVALID_ARGUMENT,
                      "zone kind " + std::to_string(kind) + " is neither WORK (0) nor HINT (1)");
    if (!xy || n < 3) return al->fail(BIMPROJ_E_INVALID_ARGUMENT, "a zone region needs at least 3 vertices");
    if (std::isinf(floor_z))
      return al->fail(BIMPROJ_E_INVALID_ARGUMENT, "zone floor_z must be finite (or NaN for any floor)");
    bimproj::ZoneRegion r;
    r.any_floor = std::isnan(floor_z);
    r.floor_z = r.any_floor ? 0.0 : floor_z;
    for (size_t i = 0; i < n; ++i) {
      if (!std::isfinite(xy[2 * i]) || !std::isfinite(xy[2 * i + 1]))
        return al->fail(BIMPROJ_E_INVALID_ARGUMENT, "zone vertex " + std::to_string(i) + " is not finite");
      r.polygon.emplace_back(xy[2 * i], xy[2 * i + 1]);
    }
    (kind == BIMPROJ_ZONE_WORK ? al->zone.work : al->zone.hint).push_back(std::move(r));
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_alignment_zone_clear(bimproj_alignment* al) {
  if (!al) return BIMPROJ_E_INVALID_ARGUMENT;
  al->zone = bimproj::AlignmentZone{};
  return BIMPROJ_OK;
}

bimproj_status bimproj_alignment_set_robot(bimproj_alignment* al, const double robot_map[3], double yaw_map) {
  if (!al) return BIMPROJ_E_INVALID_ARGUMENT;
  if (!robot_map || !std::isfinite(robot_map[0]) || !std::isfinite(robot_map[1]) || !std::isfinite(robot_map[2]) ||
      !std::isfinite(yaw_map))
    return al->fail(BIMPROJ_E_INVALID_ARGUMENT, "robot position and yaw must be finite");
  al->zone.has_robot = true;
  al->zone.robot_map = Eigen::Vector3d(robot_map[0], robot_map[1], robot_map[2]);
  al->zone.robot_yaw_map = yaw_map;
  return BIMPROJ_OK;
}

bimproj_status bimproj_alignment_zone_yaw(bimproj_alignment* al, double yaw, double tolerance) {
  if (!al) return BIMPROJ_E_INVALID_ARGUMENT;
  if (!std::isfinite(yaw) || !std::isfinite(tolerance) || tolerance < 0 || tolerance > kMaxYawToleranceRad)
    return al->fail(BIMPROJ_E_INVALID_ARGUMENT, "yaw hint and tolerance must be finite, tolerance in [0, pi]");
  al->zone.has_yaw = true;
  al->zone.yaw = yaw;
  al->zone.yaw_tolerance = tolerance;
  return BIMPROJ_OK;
}

bimproj_status bimproj_alignment_verdict(const bimproj_alignment* al, int* outcome, const char** reason) {
  if (!al) return BIMPROJ_E_INVALID_ARGUMENT;
  if (!al->ran) return const_cast<bimproj_alignment*>(al)->fail(BIMPROJ_E_STATE, "no alignment has run");
  if (outcome) *outcome = al->result.outcome;
  if (reason) *reason = al->result.reason.c_str();
  return BIMPROJ_OK;
}

bimproj_status bimproj_alignment_transform(const bimproj_alignment* al, double T_bim_map[16]) {
  if (!al || !T_bim_map) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* m = const_cast<bimproj_alignment*>(al);
  if (!al->ran) return m->fail(BIMPROJ_E_STATE, "no alignment has run");
  if (al->result.outcome != bimproj::kAligned)
    return m->fail(BIMPROJ_E_STATE, "the last alignment did not succeed: " + al->result.reason);
  bimproj::transform_to_array(al->result.best.T_bim_map, T_bim_map);
  return BIMPROJ_OK;
}

bimproj_status bimproj_alignment_hypothesis(const bimproj_alignment* al, int rank, double T_bim_map[16], double* score,
                                            size_t* n_geom, size_t* n_sem) {
  if (!al) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* m = const_cast<bimproj_alignment*>(al);
  if (!al->ran) return m->fail(BIMPROJ_E_STATE, "no alignment has run");
  if (rank < 0) return m->fail(BIMPROJ_E_OUT_OF_RANGE, "rank must be >= 0");
  const auto& c = al->result.contenders;
  if (rank >= 2 && size_t(rank) >= c.size())
    return m->fail(BIMPROJ_E_NOT_FOUND, "no further hypothesis the evidence leaves standing");
  const auto& h = rank == 0 ? al->result.best : rank == 1 ? al->result.second : c[size_t(rank)];
  if (!h.valid) return m->fail(BIMPROJ_E_NOT_FOUND, rank == 0 ? "no hypothesis" : "no distinct runner-up hypothesis");
  if (T_bim_map) bimproj::transform_to_array(h.T_bim_map, T_bim_map);
  if (score) *score = h.score;
  if (n_geom) *n_geom = h.n_geom;
  if (n_sem) *n_sem = h.n_sem;
  return BIMPROJ_OK;
}

bimproj_status bimproj_alignment_match_count(const bimproj_alignment* al, size_t* count) {
  if (!al || !count) return BIMPROJ_E_INVALID_ARGUMENT;
  *count = al->ran ? al->result.matches.size() : 0;
  return BIMPROJ_OK;
}

bimproj_status bimproj_alignment_match_get(const bimproj_alignment* al, size_t i, size_t* plane_index_out,
                                           size_t* surface_index, double* distance, double* angle, int* semantic) {
  if (!al) return BIMPROJ_E_INVALID_ARGUMENT;
  const size_t n = al->ran ? al->result.matches.size() : 0;
  if (i >= n)
    return const_cast<bimproj_alignment*>(al)->fail(
        BIMPROJ_E_OUT_OF_RANGE, "match index " + std::to_string(i) + " >= count " + std::to_string(n));
  const auto& m = al->result.matches[i];
  if (plane_index_out) *plane_index_out = m.plane_index;
  if (surface_index) *surface_index = m.surface_index;
  if (distance) *distance = m.distance;
  if (angle) *angle = m.angle;
  if (semantic) *semantic = m.semantic ? 1 : 0;
  return BIMPROJ_OK;
}

bimproj_status bimproj_alignment_metrics(const bimproj_alignment* al, double* out, size_t cap, size_t* count) {
  if (!al || (!out && cap > 0)) return BIMPROJ_E_INVALID_ARGUMENT;
  if (!al->ran) return const_cast<bimproj_alignment*>(al)->fail(BIMPROJ_E_STATE, "no alignment has run");
  const auto& M = al->result.metrics;
  const double v[BIMPROJ_METRIC_COUNT] = {double(M.detected),
                                          double(M.matched),
                                          M.ratio,
                                          M.dist_mean,
                                          M.dist_rmse,
                                          M.dist_max,
                                          M.normal_mean,
                                          M.normal_rmse,
                                          M.normal_max,
                                          double(al->result.hypotheses),
                                          al->result.observed_area,
                                          al->result.best.support,
                                          al->result.best.conflict,
                                          al->result.second.support,
                                          al->result.second.conflict,
                                          double(al->result.zone_discarded)};
  for (size_t i = 0; i < cap && i < BIMPROJ_METRIC_COUNT; ++i) out[i] = v[i];
  if (count) *count = BIMPROJ_METRIC_COUNT;
  return BIMPROJ_OK;
}

}  // extern "C"

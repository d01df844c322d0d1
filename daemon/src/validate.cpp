// SPDX-License-Identifier: Apache-2.0
#include "validate.hpp"

#include <bimproj/lidar_scan_t.hpp>
#include <bimproj/odometry_t.hpp>
#include <bimproj/plan_t.hpp>
#include <bimproj/site_map_t.hpp>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

namespace bimprojd {
namespace {

bool finite_all(const double* v, size_t n) {
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

bool rings_ok(int32_t nv, const std::vector<int32_t>& rs, std::vector<uint32_t>* out) {
  if (rs.empty()) return nv >= 3;
  if (rs[0] != 0) return false;
  for (size_t i = 0; i < rs.size(); ++i) {
    const int32_t end = i + 1 < rs.size() ? rs[i + 1] : nv;
    if (rs[i] < 0 || end - rs[i] < 3) return false;
  }
  if (out) out->assign(rs.begin(), rs.end());
  return true;
}

constexpr double kMaxOdometryPositionM = 1e5, kMaxOdometrySpeedMps = 100, kMaxOdometryRateRps = 100;

}  // namespace

bool valid_id(const std::string& s) {
  if (s.empty() || s.size() > 128) return false;
  for (unsigned char c : s)
    if (!(std::isalnum(c) || c == '.' || c == '_' || c == ':' || c == '+' || c == '=' || c == '/' || c == '-'))
      return false;
  return true;
}

bool odometry_pose(const bimproj::odometry_t& m, double T_map_base[16], std::string* why) {
  if (m.frame != "map" || m.child_frame != "base") {
    *why = "frames must be map -> base";
    return false;
  }
  if (!finite_all(m.pose.position, 3) || !finite_all(m.pose.orientation, 4) || !finite_all(m.linear_velocity, 3) ||
      !finite_all(m.angular_velocity, 3)) {
    *why = "non-finite pose or twist";
    return false;
  }
  // Finite is not enough: 1e308 m would pass, and a NaN covariance would poison every consumer
  // that weighs by it. Limits far beyond any building and any legged robot's speed.
  for (int i = 0; i < 3; ++i) {
    if (std::fabs(m.pose.position[i]) > kMaxOdometryPositionM) {
      *why = "position beyond 100 km of the map origin";
      return false;
    }
    if (std::fabs(m.linear_velocity[i]) > kMaxOdometrySpeedMps) {
      *why = "linear velocity above 100 m/s";
      return false;
    }
    if (std::fabs(m.angular_velocity[i]) > kMaxOdometryRateRps) {
      *why = "angular velocity above 100 rad/s";
      return false;
    }
  }
  if (!finite_all(m.pose_covariance, 36) || !finite_all(m.twist_covariance, 36)) {
    *why = "non-finite covariance";
    return false;
  }
  const double* q = m.pose.orientation;
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (std::fabs(n - 1) > 0.01) {
    *why = "orientation is not a unit quaternion";
    return false;
  }
  double T[16];
  if (bimproj_transform_from_quaternion(m.pose.position, q, T) != BIMPROJ_OK) {
    *why = "bad pose";
    return false;
  }
  std::copy(T, T + 16, T_map_base);
  return true;
}

bool finite_scan_points(const bimproj::lidar_scan_t& m, std::vector<float>* points_lidar,
                        std::vector<int32_t>* time_offset_us, size_t* dropped, std::string* why) {
  if (m.frame.empty()) {
    *why = "empty frame name";
    return false;
  }
  const bool has_time = m.num_time == m.num_points && m.num_points > 0;
  std::vector<float> p;
  std::vector<int32_t> t;
  p.reserve(static_cast<size_t>(m.num_points) * 3);
  for (int32_t i = 0; i < m.num_points; ++i) {
    const auto& v = m.points[i];
    if (has_time && m.time_offset_us[i] < 0) {
      *why = "negative time_offset_us";
      return false;
    }
    if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) continue;
    p.insert(p.end(), {v[0], v[1], v[2]});
    if (has_time) t.push_back(m.time_offset_us[i]);
  }
  if (p.empty()) {
    *why = m.num_points ? "no finite points" : "empty scan";
    return false;
  }
  *dropped = static_cast<size_t>(m.num_points) - p.size() / 3;
  *points_lidar = std::move(p);
  *time_offset_us = std::move(t);
  return true;
}

bool build_site_map(const bimproj::site_map_t& m, bimproj_site_map** out, std::string* why) {
  if (!valid_id(m.site_id)) {
    *why = "site_id is not a valid id";
    return false;
  }
  if (m.num_surfaces == 0) {
    *why = "no surfaces";
    return false;
  }
  bimproj_site_map* map = nullptr;
  if (bimproj_site_map_new(&map) != BIMPROJ_OK) {
    *why = "out of memory";
    return false;
  }
  auto fail = [&](const std::string& w) {
    *why = w;
    bimproj_site_map_free(map);
    return false;
  };
  bimproj_site_map_set_source(map, m.source.c_str());
  std::vector<double> v;
  std::vector<uint32_t> rings;
  for (int32_t i = 0; i < m.num_surfaces; ++i) {
    const auto& s = m.surfaces[i];
    const std::string at = "surface " + std::to_string(i) + ": ";
    if (s.label < 0 || s.label >= BIMPROJ_LABEL_COUNT)
      return fail(at + "label " + std::to_string(s.label) + " out of range");
    if (s.guid.empty()) return fail(at + "empty guid");
    if (!rings_ok(s.num_vertices, s.ring_start, &rings)) return fail(at + "ring_start inconsistent with num_vertices");
    v.clear();
    for (const auto& p : s.vertices) v.insert(v.end(), p.begin(), p.end());
    const bimproj_status st =
        bimproj_site_map_add_surface(map, s.guid.c_str(), s.ifc_class.c_str(), s.label, v.data(), v.size() / 3,
                                     rings.empty() ? nullptr : rings.data(), rings.size(), 0.01, nullptr);
    if (st != BIMPROJ_OK) return fail(at + bimproj_site_map_last_error(map));
  }
  const auto& mesh = m.mesh;
  if (mesh.num_vertices || mesh.num_triangles) {
    std::vector<double> mv;
    mv.reserve(static_cast<size_t>(mesh.num_vertices) * 3);
    for (const auto& p : mesh.vertices) mv.insert(mv.end(), p.begin(), p.end());
    std::vector<uint32_t> tri;
    tri.reserve(static_cast<size_t>(mesh.num_triangles) * 3);
    for (const auto& t : mesh.triangles)
      for (int32_t k : t) {
        if (k < 0 || k >= mesh.num_vertices) return fail("mesh: triangle vertex index out of range");
        tri.push_back(static_cast<uint32_t>(k));
      }
    std::vector<uint32_t> te;
    for (int32_t e : mesh.triangle_element) {
      if (e < 0 || e >= m.num_elements) return fail("mesh: triangle element index out of range");
      te.push_back(static_cast<uint32_t>(e));
    }
    std::vector<const char*> guids;
    for (const auto& g : m.element_guids) guids.push_back(g.c_str());
    const bimproj_status st = bimproj_site_map_set_mesh(
        map, mv.data(), static_cast<size_t>(mesh.num_vertices), tri.data(), static_cast<size_t>(mesh.num_triangles),
        te.empty() ? nullptr : te.data(), guids.empty() ? nullptr : guids.data(), guids.size());
    if (st != BIMPROJ_OK) return fail(std::string("mesh: ") + bimproj_site_map_last_error(map));
  }
  *out = map;
  return true;
}

bool validate_plan(const bimproj::plan_t& m, std::string* why) {
  if (!valid_id(m.plan_id)) {
    *why = "plan_id is not a valid id";
    return false;
  }
  if (!valid_id(m.site_id)) {
    *why = "site_id is not a valid id";
    return false;
  }
  std::set<std::string> ids;
  for (int32_t i = 0; i < m.num_goals; ++i) {
    const auto& g = m.goals[i];
    const std::string at = "goal " + std::to_string(i) + ": ";
    if (!valid_id(g.id)) {
      *why = at + "id is not a valid id";
      return false;
    }
    if (!ids.insert(g.id).second) {
      *why = at + "duplicate id '" + g.id + "'";
      return false;
    }
    const double xyz[5] = {g.x, g.y, g.yaw, g.score, g.floor_z};
    if (!finite_all(xyz, 5)) {
      *why = at + "non-finite x, y, yaw, score or floor_z";
      return false;
    }
    // The planner's body pitch range is bounded by +-60 deg; beyond that no standing base goes.
    if (!std::isfinite(g.pitch) || std::fabs(g.pitch) > 60.0 * 3.14159265358979323846 / 180.0) {
      *why = at + "pitch " + std::to_string(g.pitch) + " rad is not within +-60 deg";
      return false;
    }
  }
  if (!std::isfinite(m.zone_margin) || m.zone_margin < 0) {
    *why = "zone_margin is not a finite length >= 0";
    return false;
  }
  for (int32_t i = 0; i < m.num_zone; ++i) {
    const auto& z = m.zone[i];
    const std::string at = "zone region " + std::to_string(i) + ": ";
    if (z.kind != "space" && z.kind != "storey") {
      *why = at + "kind '" + z.kind.substr(0, 32) + "' is neither space nor storey";
      return false;
    }
    if (!std::isfinite(z.floor_z)) {
      *why = at + "non-finite floor_z";
      return false;
    }
    if (z.num_vertices < 3) {
      *why = at + "fewer than 3 vertices";
      return false;
    }
    for (const auto& p : z.xy)
      if (!finite_all(p.data(), 2)) {
        *why = at + "non-finite vertex";
        return false;
      }
  }
  for (int32_t i = 0; i < m.num_items; ++i) {
    const auto& it = m.items[i];
    const std::string at = "item " + std::to_string(i) + ": ";
    if (it.guid.empty()) {
      *why = at + "empty guid";
      return false;
    }
    for (const auto& o : it.outlines) {
      if (!finite_all(o.normal, 3) || !std::isfinite(o.offset)) {
        *why = at + "non-finite outline plane";
        return false;
      }
      for (const auto& p : o.vertices)
        if (!finite_all(p.data(), 3)) {
          *why = at + "non-finite outline vertex";
          return false;
        }
      if (!rings_ok(o.num_vertices, o.ring_start, nullptr)) {
        *why = at + "outline rings inconsistent";
        return false;
      }
    }
    for (const auto& k : it.marks) {
      if (!finite_all(k.position, 3) || !finite_all(k.direction, 3) || !std::isfinite(k.size)) {
        *why = at + "non-finite mark";
        return false;
      }
    }
  }
  return true;
}

}  // namespace bimprojd

// SPDX-License-Identifier: Apache-2.0
// Synthetic rooms for the perception tests and benchmarks: BIM surfaces built as a site
// map in code, and point clouds sampled from them with Gaussian noise (fixed seeds).
#pragma once

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "geometry/polygon.hpp"
#include "sitemap/site_map.hpp"

namespace synth {

struct Hole {
  double u0, width, z0, height;  ///< along the wall from its start corner [m], and heights [m]
};

struct RoomSpec {
  Eigen::Vector2d origin{0, 0};  ///< bim [m]
  double yaw = 0;                ///< of the room in the bim frame [rad]
  double length = 8, width = 5, height = 2.8;
  double floor_z = 0;
  std::vector<std::pair<int, Hole>> holes;  ///< (wall index 0..3, hole)
  std::string prefix = "room";
};

inline Eigen::Vector3d to_bim(const RoomSpec& r, double x, double y, double z) {
  const double c = std::cos(r.yaw), s = std::sin(r.yaw);
  return {r.origin.x() + c * x - s * y, r.origin.y() + s * x + c * y, r.floor_z + z};
}

/// Adds a planar polygon, flipping the outer ring so its normal is `want_normal`.
inline void add_poly(bimproj::SiteMap* map, const std::string& guid, int label, std::vector<Eigen::Vector3d> outer,
                     const std::vector<std::vector<Eigen::Vector3d>>& holes, const Eigen::Vector3d& want_normal) {
  const Eigen::Vector3d n = bimproj::newell_normal(outer, 0, outer.size());
  if (n.dot(want_normal) < 0) std::reverse(outer.begin(), outer.end());
  bimproj::Surface s;
  s.guid = guid;
  s.label = label;
  s.polygon.vertices = outer;
  s.polygon.ring_start = {0};
  for (const auto& h : holes) {
    s.polygon.ring_start.push_back(static_cast<uint32_t>(s.polygon.vertices.size()));
    s.polygon.vertices.insert(s.polygon.vertices.end(), h.begin(), h.end());
  }
  size_t idx;
  auto e = map->add_surface(std::move(s), 1e-6, &idx);
  if (e) throw std::runtime_error("synthetic surface rejected: " + e.message);
}

/// A box room seen from inside: four walls (normals inwards), floor (up), ceiling (down).
inline void add_room(bimproj::SiteMap* map, const RoomSpec& r) {
  const double L = r.length, W = r.width, H = r.height;
  const Eigen::Vector2d c2[4] = {{0, 0}, {L, 0}, {L, W}, {0, W}};
  const Eigen::Vector3d centre = to_bim(r, L / 2, W / 2, H / 2);
  for (int w = 0; w < 4; ++w) {
    const Eigen::Vector2d a = c2[w], b = c2[(w + 1) % 4];
    const Eigen::Vector2d d = (b - a).normalized();
    std::vector<Eigen::Vector3d> outer = {to_bim(r, a.x(), a.y(), 0), to_bim(r, b.x(), b.y(), 0),
                                          to_bim(r, b.x(), b.y(), H), to_bim(r, a.x(), a.y(), H)};
    std::vector<std::vector<Eigen::Vector3d>> holes;
    for (const auto& [wi, h] : r.holes) {
      if (wi != w) continue;
      const Eigen::Vector2d p0 = a + d * h.u0, p1 = a + d * (h.u0 + h.width);
      holes.push_back({to_bim(r, p0.x(), p0.y(), h.z0), to_bim(r, p1.x(), p1.y(), h.z0),
                       to_bim(r, p1.x(), p1.y(), h.z0 + h.height), to_bim(r, p0.x(), p0.y(), h.z0 + h.height)});
    }
    const Eigen::Vector3d mid = to_bim(r, 0.5 * (a.x() + b.x()), 0.5 * (a.y() + b.y()), H / 2);
    Eigen::Vector3d inward = centre - mid;
    inward.z() = 0;
    add_poly(map, r.prefix + "-wall" + std::to_string(w), BIMPROJ_LABEL_WALL, outer, holes, inward.normalized());
  }
  std::vector<Eigen::Vector3d> fl, ce;
  for (int k = 0; k < 4; ++k) {
    fl.push_back(to_bim(r, c2[k].x(), c2[k].y(), 0));
    ce.push_back(to_bim(r, c2[k].x(), c2[k].y(), H));
  }
  add_poly(map, r.prefix + "-floor", BIMPROJ_LABEL_FLOOR, fl, {}, Eigen::Vector3d::UnitZ());
  add_poly(map, r.prefix + "-ceiling", BIMPROJ_LABEL_CEILING, ce, {}, -Eigen::Vector3d::UnitZ());
}

inline bool inside_ring(const std::vector<Eigen::Vector2d>& ring, const Eigen::Vector2d& p) {
  bool in = false;
  for (size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const auto &a = ring[i], &b = ring[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      in = !in;
  }
  return in;
}

/// Samples `density` points per m^2 on every surface (holes excluded), with isotropic
/// Gaussian noise of `sigma` [m]; returns them transformed by T_map_bim as floats.
inline std::vector<float> sample(const bimproj::SiteMap& map, const Eigen::Isometry3d& T_map_bim, double density,
                                 double sigma, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<float> out;
  for (const auto& s : map.surfaces()) {
    Eigen::Vector3d u, v;
    bimproj::plane_basis(s.plane.normal, &u, &v);
    const Eigen::Vector3d o = s.polygon.vertices[0];
    std::vector<std::vector<Eigen::Vector2d>> rings;
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    for (size_t r = 0; r < s.polygon.ring_count(); ++r) {
      std::vector<Eigen::Vector2d> ring;
      for (size_t k = s.polygon.ring_begin(r); k < s.polygon.ring_end(r); ++k) {
        const Eigen::Vector3d d = s.polygon.vertices[k] - o;
        ring.emplace_back(u.dot(d), v.dot(d));
        if (r == 0) {
          umin = std::min(umin, ring.back().x()), umax = std::max(umax, ring.back().x());
          vmin = std::min(vmin, ring.back().y()), vmax = std::max(vmax, ring.back().y());
        }
      }
      rings.push_back(ring);
    }
    const size_t n = static_cast<size_t>((umax - umin) * (vmax - vmin) * density);
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d q(umin + (umax - umin) * uni(rng), vmin + (vmax - vmin) * uni(rng));
      if (!inside_ring(rings[0], q)) continue;
      bool hole = false;
      for (size_t r = 1; r < rings.size() && !hole; ++r) hole = inside_ring(rings[r], q);
      if (hole) continue;
      const Eigen::Vector3d p =
          T_map_bim * (o + q.x() * u + q.y() * v + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
      out.insert(out.end(), {float(p.x()), float(p.y()), float(p.z())});
    }
  }
  return out;
}

/// The test room of the brief: one door (wall 0) and one window (wall 1), asymmetric.
inline RoomSpec lab_room(const Eigen::Vector2d& origin = {1250.0, -830.0}, double yaw = 0.3) {
  RoomSpec r;
  r.origin = origin;
  r.yaw = yaw;
  r.holes = {{0, {1.0, 0.9, 0.0, 2.1}}, {1, {1.5, 1.2, 0.9, 1.1}}};
  return r;
}

inline Eigen::Isometry3d pose_xyz_yaw(double x, double y, double z, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

}  // namespace synth

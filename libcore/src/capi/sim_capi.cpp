// SPDX-License-Identifier: Apache-2.0
// C API of the simulation module: ray caster, LiDAR, odometry, projector-light camera.
#include <cmath>
#include <cstring>
#include <memory>
#include <string>

#include "bimproj/bimproj.h"
#include "capi/handle.hpp"
#include "geometry/tolerances.hpp"
#include "geometry/transform.hpp"
#include "sim/bvh.hpp"
#include "sim/light.hpp"
#include "sim/lidar.hpp"
#include "sim/odometry.hpp"

struct bimproj_raycaster : bimproj::HandleBase {
  bimproj::sim::TriangleBvh bvh;
  bool brute_force = false;
};
struct bimproj_lidar : bimproj::HandleBase {
  bimproj::sim::LidarProfile profile;
};
struct bimproj_odometry : bimproj::HandleBase {
  std::unique_ptr<bimproj::sim::OdometryIntegrator> odo;
};
struct bimproj_light : bimproj::HandleBase {
  bimproj::sim::Pinhole projector, camera;
  Eigen::Isometry3d T_projector_camera = Eigen::Isometry3d::Identity();
  bool has_projector = false, has_camera = false;
  bimproj::sim::LightSettings settings;
};

using bimproj::guarded;

namespace {

using bimproj::kRigidTol;

template <class H>
bimproj_status need(H* h, bool ok, const char* what) {
  return ok ? BIMPROJ_OK : h->fail(BIMPROJ_E_INVALID_ARGUMENT, what);
}

template <class H>
bimproj_status read_T(H* h, const double* T, const char* name, Eigen::Isometry3d* out) {
  if (!T) return h->fail(BIMPROJ_E_INVALID_ARGUMENT, std::string(name) + " is NULL");
  if (auto e = bimproj::transform_from_array(T, kRigidTol, out))
    return h->fail(e.status, std::string(name) + ": " + e.message);
  return BIMPROJ_OK;
}

template <class H>
bimproj_status read_K(H* h, const double* K, const char* name, Eigen::Matrix3d* out) {
  if (!K) return h->fail(BIMPROJ_E_INVALID_ARGUMENT, std::string(name) + " K is NULL");
  for (int i = 0; i < 9; ++i) (*out)(i / 3, i % 3) = K[i];
  return BIMPROJ_OK;
}

bimproj_status new_raycaster(const double* v, size_t nv, const uint32_t* t, size_t nt, const uint32_t* te,
                             bimproj_raycaster** out) {
  std::unique_ptr<bimproj_raycaster> rc(new bimproj_raycaster());
  if (auto e = bimproj::sim::TriangleBvh::build(v, nv, t, nt, te, &rc->bvh)) return e.status;
  *out = rc.release();
  return BIMPROJ_OK;
}

template <class Dir>
bimproj_status cast_impl(bimproj_raycaster* rc, const double* origin, const Dir* dirs, size_t n, double t_min,
                         double t_max, double* t, uint32_t* tri, uint32_t* elem, double* normal) {
  if (!rc) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(rc, [&]() -> bimproj_status {
    if (auto s = need(rc, origin && t, "origin or t is NULL")) return s;
    if (auto s = need(rc, n == 0 || dirs, "directions is NULL")) return s;
    if (!std::isfinite(origin[0]) || !std::isfinite(origin[1]) || !std::isfinite(origin[2]))
      return rc->fail(BIMPROJ_E_NOT_FINITE, "ray origin is NaN or infinite");
    if (std::isnan(t_min) || std::isnan(t_max) || !std::isfinite(t_min))
      return rc->fail(BIMPROJ_E_NOT_FINITE, "t_min must be finite and t_max not NaN");
    if (t_min < 0.0 || !(t_max > t_min)) return rc->fail(BIMPROJ_E_OUT_OF_RANGE, "need 0 <= t_min < t_max");
    for (size_t i = 0; i < 3 * n; ++i)
      if (!std::isfinite(static_cast<double>(dirs[i])))
        return rc->fail(BIMPROJ_E_NOT_FINITE, "direction " + std::to_string(i / 3) + " is NaN or infinite");
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d d(dirs[3 * i], dirs[3 * i + 1], dirs[3 * i + 2]);
      if (!(d.squaredNorm() > 0.0))
        return rc->fail(BIMPROJ_E_INVALID_ARGUMENT, "direction " + std::to_string(i) + " is zero");
    }
    const Eigen::Vector3d o(origin[0], origin[1], origin[2]);
    bimproj::sim::RayHit h;
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d d = Eigen::Vector3d(dirs[3 * i], dirs[3 * i + 1], dirs[3 * i + 2]).normalized();
      const bool ok = rc->brute_force ? rc->bvh.intersect_brute_force(o, d, t_min, t_max, &h)
                                      : rc->bvh.intersect(o, d, t_min, t_max, &h);
      t[i] = ok ? h.t : INFINITY;
      if (tri) tri[i] = ok ? h.triangle : BIMPROJ_NO_ELEMENT;
      if (elem) elem[i] = ok ? h.element : BIMPROJ_NO_ELEMENT;
      if (normal)
        for (int k = 0; k < 3; ++k) normal[3 * i + k] = ok ? h.normal[k] : 0.0;
    }
    return BIMPROJ_OK;
  });
}

// Applies `edit` to a copy of the profile and keeps it only if the result validates.
template <class Edit>
bimproj_status edit_profile(bimproj_lidar* l, Edit&& edit) {
  if (!l) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(l, [&]() -> bimproj_status {
    bimproj::sim::LidarProfile p = l->profile;
    edit(p);
    if (auto e = bimproj::sim::lidar_validate(p)) return l->fail(e);
    l->profile = std::move(p);
    return BIMPROJ_OK;
  });
}

}  // namespace

extern "C" {

/* ---------------------------------------------------------------- raycaster */

bimproj_status bimproj_raycaster_new(const double* vertices, size_t num_vertices, const uint32_t* triangles,
                                     size_t num_triangles, const uint32_t* triangle_element, bimproj_raycaster** out) {
  if (!out) return BIMPROJ_E_INVALID_ARGUMENT;
  *out = nullptr;
  try {
    return new_raycaster(vertices, num_vertices, triangles, num_triangles, triangle_element, out);
  } catch (const std::bad_alloc&) { return BIMPROJ_E_NO_MEMORY; } catch (...) {
    return BIMPROJ_E_INTERNAL;
  }
}

bimproj_status bimproj_raycaster_new_from_site_map(const bimproj_site_map* map, bimproj_raycaster** out) {
  if (!out) return BIMPROJ_E_INVALID_ARGUMENT;
  *out = nullptr;
  if (!map) return BIMPROJ_E_INVALID_ARGUMENT;
  // Through the site map's own C API: the mesh is borrowed only for the duration of the build.
  const double* v = nullptr;
  const uint32_t *t = nullptr, *te = nullptr;
  size_t nv = 0, nt = 0;
  if (auto s = bimproj_site_map_mesh(map, &v, &nv, &t, &nt, &te)) return s;
  if (nt == 0) return BIMPROJ_E_STATE;
  try {
    return new_raycaster(v, nv, t, nt, te, out);
  } catch (const std::bad_alloc&) { return BIMPROJ_E_NO_MEMORY; } catch (...) {
    return BIMPROJ_E_INTERNAL;
  }
}

void bimproj_raycaster_free(bimproj_raycaster* rc) { delete rc; }

const char* bimproj_raycaster_last_error(const bimproj_raycaster* rc) {
  return rc ? rc->last_error.c_str() : "invalid handle (NULL)";
}

bimproj_status bimproj_raycaster_stats(const bimproj_raycaster* rc, size_t* nt, size_t* nn, size_t* depth) {
  if (!rc) return BIMPROJ_E_INVALID_ARGUMENT;
  const auto& s = rc->bvh.stats();
  if (nt) *nt = s.num_triangles;
  if (nn) *nn = s.num_nodes;
  if (depth) *depth = s.depth;
  return BIMPROJ_OK;
}

bimproj_status bimproj_raycaster_set_brute_force(bimproj_raycaster* rc, int on) {
  if (!rc) return BIMPROJ_E_INVALID_ARGUMENT;
  if (on != 0 && on != 1) return rc->fail(BIMPROJ_E_INVALID_ARGUMENT, "brute force flag must be 0 or 1");
  rc->brute_force = on == 1;
  return BIMPROJ_OK;
}

bimproj_status bimproj_raycaster_cast(bimproj_raycaster* rc, const double origin[3], const double* dirs, size_t n,
                                      double t_min, double t_max, double* t, uint32_t* tri, uint32_t* elem,
                                      double* normal) {
  return cast_impl(rc, origin, dirs, n, t_min, t_max, t, tri, elem, normal);
}

bimproj_status bimproj_raycaster_cast_f(bimproj_raycaster* rc, const double origin[3], const float* dirs, size_t n,
                                        double t_min, double t_max, double* t, uint32_t* tri, uint32_t* elem,
                                        double* normal) {
  return cast_impl(rc, origin, dirs, n, t_min, t_max, t, tri, elem, normal);
}

bimproj_status bimproj_raycaster_segments_blocked(bimproj_raycaster* rc, const double* from, const double* to, size_t n,
                                                  double end_tol, uint8_t* blocked) {
  if (!rc) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(rc, [&]() -> bimproj_status {
    if (auto s = need(rc, n == 0 || (from && to && blocked), "from, to or blocked is NULL")) return s;
    if (!std::isfinite(end_tol) || end_tol < 0.0)
      return rc->fail(BIMPROJ_E_OUT_OF_RANGE, "end_tol must be finite and >= 0");
    for (size_t i = 0; i < 3 * n; ++i)
      if (!std::isfinite(from[i]) || !std::isfinite(to[i]))
        return rc->fail(BIMPROJ_E_NOT_FINITE, "segment " + std::to_string(i / 3) + " is NaN or infinite");
    bimproj::sim::RayHit h;
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d a(from[3 * i], from[3 * i + 1], from[3 * i + 2]),
          b(to[3 * i], to[3 * i + 1], to[3 * i + 2]);
      const double len = (b - a).norm();
      if (len <= end_tol) {
        blocked[i] = 0;
        continue;
      }
      const Eigen::Vector3d d = (b - a) / len;
      const bool hit = rc->brute_force ? rc->bvh.intersect_brute_force(a, d, 0.0, len - end_tol, &h)
                                       : rc->bvh.intersect(a, d, 0.0, len - end_tol, &h);
      blocked[i] = hit ? 1 : 0;
    }
    return BIMPROJ_OK;
  });
}

/* -------------------------------------------------------------------- lidar */

bimproj_status bimproj_lidar_new(const char* profile, bimproj_lidar** out) {
  if (!out) return BIMPROJ_E_INVALID_ARGUMENT;
  *out = nullptr;
  if (!profile) return BIMPROJ_E_INVALID_ARGUMENT;
  try {
    std::unique_ptr<bimproj_lidar> l(new bimproj_lidar());
    if (auto e = bimproj::sim::lidar_builtin_profile(profile, &l->profile)) return e.status;
    *out = l.release();
    return BIMPROJ_OK;
  } catch (...) { return BIMPROJ_E_NO_MEMORY; }
}

void bimproj_lidar_free(bimproj_lidar* l) { delete l; }

const char* bimproj_lidar_last_error(const bimproj_lidar* l) {
  return l ? l->last_error.c_str() : "invalid handle (NULL)";
}

bimproj_status bimproj_lidar_set_mode(bimproj_lidar* l, int columns, double rate_hz) {
  return edit_profile(l, [&](auto& p) {
    p.columns = columns;
    p.rate_hz = rate_hz;
  });
}

bimproj_status bimproj_lidar_set_beams(bimproj_lidar* l, const double* e, size_t n) {
  if (l && (!e || n == 0)) return l->fail(BIMPROJ_E_INVALID_ARGUMENT, "beam elevations are NULL or empty");
  return edit_profile(l, [&](auto& p) { p.elevation_rad.assign(e, e + n); });
}

bimproj_status bimproj_lidar_set_range_limits(bimproj_lidar* l, double lo, double hi) {
  return edit_profile(l, [&](auto& p) {
    p.range_min = lo;
    p.range_max = hi;
  });
}

bimproj_status bimproj_lidar_set_range_noise(bimproj_lidar* l, double sigma) {
  return edit_profile(l, [&](auto& p) { p.range_noise_sigma = sigma; });
}

bimproj_status bimproj_lidar_set_dropout(bimproj_lidar* l, double prob) {
  return edit_profile(l, [&](auto& p) { p.dropout = prob; });
}

bimproj_status bimproj_lidar_info(const bimproj_lidar* l, size_t* nb, int* columns, double* rate, size_t* max_points) {
  if (!l) return BIMPROJ_E_INVALID_ARGUMENT;
  if (nb) *nb = l->profile.elevation_rad.size();
  if (columns) *columns = l->profile.columns;
  if (rate) *rate = l->profile.rate_hz;
  if (max_points) *max_points = l->profile.elevation_rad.size() * static_cast<size_t>(l->profile.columns);
  return BIMPROJ_OK;
}

bimproj_status bimproj_lidar_beam_elevations(const bimproj_lidar* l, double* out, size_t cap) {
  if (!l || !out) return BIMPROJ_E_INVALID_ARGUMENT;
  const auto& e = l->profile.elevation_rad;
  if (cap < e.size())
    return const_cast<bimproj_lidar*>(l)->fail(BIMPROJ_E_BUFFER_TOO_SMALL,
                                               "need room for " + std::to_string(e.size()) + " beams");
  std::copy(e.begin(), e.end(), out);
  return BIMPROJ_OK;
}

bimproj_status bimproj_lidar_scan(bimproj_lidar* l, const bimproj_raycaster* rc, const double T0[16],
                                  const double T1[16], uint64_t seed, float* points, int16_t* ring, int32_t* toff,
                                  float* range, float* intensity, uint32_t* element, size_t cap, size_t* num_points) {
  if (!l) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(l, [&]() -> bimproj_status {
    if (auto s = need(l, rc != nullptr, "ray caster is NULL")) return s;
    if (auto s = need(l, points && num_points, "points_lidar or num_points is NULL")) return s;
    Eigen::Isometry3d A, B;
    if (auto s = read_T(l, T0, "T_world_lidar_start", &A)) return s;
    if (auto s = read_T(l, T1, "T_world_lidar_end", &B)) return s;
    const size_t maxp = l->profile.elevation_rad.size() * static_cast<size_t>(l->profile.columns);
    if (cap < maxp)
      return l->fail(BIMPROJ_E_BUFFER_TOO_SMALL,
                     "a sweep may return " + std::to_string(maxp) + " points; capacity is " + std::to_string(cap));
    bimproj::sim::LidarScan s;
    if (auto e = bimproj::sim::lidar_scan(rc->bvh, l->profile, A, B, seed, &s)) return l->fail(e);
    const size_t n = s.size();
    std::memcpy(points, s.points.data(), 3 * n * sizeof(float));
    if (ring) std::memcpy(ring, s.ring.data(), n * sizeof(int16_t));
    if (toff) std::memcpy(toff, s.time_offset_us.data(), n * sizeof(int32_t));
    if (range) std::memcpy(range, s.range.data(), n * sizeof(float));
    if (intensity) std::memcpy(intensity, s.intensity.data(), n * sizeof(float));
    if (element) std::memcpy(element, s.element.data(), n * sizeof(uint32_t));
    *num_points = n;
    return BIMPROJ_OK;
  });
}

/* ----------------------------------------------------------------- odometry */

bimproj_status bimproj_odometry_new(const double T0[16], double scale_error, double yaw_drift, bimproj_odometry** out) {
  if (!out) return BIMPROJ_E_INVALID_ARGUMENT;
  *out = nullptr;
  if (!T0) return BIMPROJ_E_INVALID_ARGUMENT;
  try {
    Eigen::Isometry3d T;
    if (auto e = bimproj::transform_from_array(T0, kRigidTol, &T)) return e.status;
    const bimproj::sim::OdometryDrift d{scale_error, yaw_drift};
    if (auto e = bimproj::sim::odometry_validate(d)) return e.status;
    std::unique_ptr<bimproj_odometry> o(new bimproj_odometry());
    o->odo = std::make_unique<bimproj::sim::OdometryIntegrator>(T, d);
    *out = o.release();
    return BIMPROJ_OK;
  } catch (...) { return BIMPROJ_E_NO_MEMORY; }
}

void bimproj_odometry_free(bimproj_odometry* o) { delete o; }

const char* bimproj_odometry_last_error(const bimproj_odometry* o) {
  return o ? o->last_error.c_str() : "invalid handle (NULL)";
}

bimproj_status bimproj_odometry_update(bimproj_odometry* o, const double Tp[16], const double Tc[16], double T_out[16],
                                       double* dist) {
  if (!o) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(o, [&]() -> bimproj_status {
    if (auto s = need(o, T_out != nullptr, "T_map_base is NULL")) return s;
    Eigen::Isometry3d A, B;
    if (auto s = read_T(o, Tp, "T_world_base_prev", &A)) return s;
    if (auto s = read_T(o, Tc, "T_world_base_cur", &B)) return s;
    bimproj::transform_to_array(o->odo->update(A, B), T_out);
    if (dist) *dist = o->odo->distance();
    return BIMPROJ_OK;
  });
}

/* -------------------------------------------------------------------- light */

bimproj_status bimproj_light_new(bimproj_light** out) {
  if (!out) return BIMPROJ_E_INVALID_ARGUMENT;
  try {
    *out = new bimproj_light();
    return BIMPROJ_OK;
  } catch (...) {
    *out = nullptr;
    return BIMPROJ_E_NO_MEMORY;
  }
}

void bimproj_light_free(bimproj_light* l) { delete l; }

const char* bimproj_light_last_error(const bimproj_light* l) {
  return l ? l->last_error.c_str() : "invalid handle (NULL)";
}

bimproj_status bimproj_light_set_projector(bimproj_light* l, int w, int h, const double K[9], const double dist[5]) {
  if (!l) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(l, [&]() -> bimproj_status {
    bimproj::sim::Pinhole p;
    p.width = w;
    p.height = h;
    if (auto s = read_K(l, K, "projector", &p.K)) return s;
    if (dist) std::copy(dist, dist + 5, p.distortion);
    if (auto e = bimproj::sim::pinhole_validate(p, true)) return l->fail(e.status, "projector: " + e.message);
    l->projector = p;
    l->has_projector = true;
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_light_set_camera(bimproj_light* l, int w, int h, const double K[9], const double T_pc[16]) {
  if (!l) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(l, [&]() -> bimproj_status {
    bimproj::sim::Pinhole p;
    p.width = w;
    p.height = h;
    if (auto s = read_K(l, K, "camera", &p.K)) return s;
    if (auto e = bimproj::sim::pinhole_validate(p, false)) return l->fail(e.status, "camera: " + e.message);
    Eigen::Isometry3d T;
    if (auto s = read_T(l, T_pc, "T_projector_camera", &T)) return s;
    l->camera = p;
    l->T_projector_camera = T;
    l->has_camera = true;
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_light_set_camera_distortion(bimproj_light* l, const double dist[5]) {
  if (!l) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(l, [&]() -> bimproj_status {
    if (!l->has_camera) return l->fail(BIMPROJ_E_STATE, "set the camera before its distortion");
    bimproj::sim::Pinhole p = l->camera;
    for (int i = 0; i < 5; ++i) p.distortion[i] = dist ? dist[i] : 0.0;
    if (auto e = bimproj::sim::pinhole_validate(p, true)) return l->fail(e.status, "camera: " + e.message);
    if (auto e = bimproj::sim::pinhole_check_invertible(p)) return l->fail(e.status, "camera: " + e.message);
    l->camera = p;
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_light_set_supersample(bimproj_light* l, int n) {
  if (!l) return BIMPROJ_E_INVALID_ARGUMENT;
  if (n < 1 || n > bimproj::sim::kMaxSupersample)
    return l->fail(BIMPROJ_E_OUT_OF_RANGE, "supersample must be in [1, 16]");
  l->settings.supersample = n;
  return BIMPROJ_OK;
}

bimproj_status bimproj_light_set_ambient(bimproj_light* l, double a) {
  if (!l) return BIMPROJ_E_INVALID_ARGUMENT;
  if (std::isnan(a)) return l->fail(BIMPROJ_E_NOT_FINITE, "ambient is NaN");
  if (!(a >= 0.0 && a <= 1.0)) return l->fail(BIMPROJ_E_OUT_OF_RANGE, "ambient must be in [0, 1]");
  l->settings.ambient = a;
  return BIMPROJ_OK;
}

bimproj_status bimproj_light_set_shadows(bimproj_light* l, int on) {
  if (!l) return BIMPROJ_E_INVALID_ARGUMENT;
  if (on != 0 && on != 1) return l->fail(BIMPROJ_E_INVALID_ARGUMENT, "shadows flag must be 0 or 1");
  l->settings.shadows = on == 1;
  return BIMPROJ_OK;
}

bimproj_status bimproj_light_render(bimproj_light* l, const bimproj_raycaster* rc, const double T_wp[16],
                                    const uint8_t* pimg, size_t num_bytes, float* image, double* hits,
                                    uint32_t* elements, double* uv) {
  if (!l) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(l, [&]() -> bimproj_status {
    if (auto s = need(l, rc && pimg && image, "ray caster, projector image or camera image is NULL")) return s;
    if (!l->has_projector || !l->has_camera)
      return l->fail(BIMPROJ_E_STATE, "set the projector and the camera before rendering");
    const size_t want = static_cast<size_t>(l->projector.width) * l->projector.height;
    if (num_bytes != want)
      return l->fail(BIMPROJ_E_INVALID_ARGUMENT,
                     "projector image has " + std::to_string(num_bytes) + " bytes, expected " + std::to_string(want));
    Eigen::Isometry3d T;
    if (auto s = read_T(l, T_wp, "T_world_projector", &T)) return s;
    bimproj::sim::LightOutputs o{image, hits, elements, uv};
    return l->done(
        bimproj::sim::render_light(rc->bvh, T, l->projector, pimg, l->T_projector_camera, l->camera, l->settings, o));
  });
}

}  // extern "C"

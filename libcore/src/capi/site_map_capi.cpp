// SPDX-License-Identifier: Apache-2.0
// C API of the site map: argument checks, copying in and out, error text on the handle.
#include <cmath>
#include <cstdio>
#include <cstring>

#include "bimproj/bimproj.h"
#include "capi/handle.hpp"
#include "capi/site_map_handle.hpp"
#include "sitemap/site_map.hpp"

using bimproj::guarded;

namespace {

// A site map id: 16 hex digits of the content hash and the terminating NUL (the message spells it).
constexpr size_t kIdBufferBytes = 17;

const char* const kLabelNames[BIMPROJ_LABEL_COUNT] = {"other",  "wall",   "floor", "ceiling", "door",
                                                      "window", "column", "slab",  "covering"};

bimproj_status need(bimproj_site_map* m, bool ok, const char* what) {
  if (ok) return BIMPROJ_OK;
  return m->fail(BIMPROJ_E_INVALID_ARGUMENT, what);
}

}  // namespace

extern "C" {

const char* bimproj_label_str(int label) {
  if (label < 0 || label >= BIMPROJ_LABEL_COUNT) return nullptr;
  return kLabelNames[label];
}

bimproj_status bimproj_label_parse(const char* text, int* label) {
  if (!text || !label) return BIMPROJ_E_INVALID_ARGUMENT;
  for (int i = 0; i < BIMPROJ_LABEL_COUNT; ++i)
    if (std::strcmp(text, kLabelNames[i]) == 0) {
      *label = i;
      return BIMPROJ_OK;
    }
  return BIMPROJ_E_NOT_FOUND;
}

bimproj_status bimproj_site_map_new(bimproj_site_map** out) {
  if (!out) return BIMPROJ_E_INVALID_ARGUMENT;
  *out = nullptr;
  try {
    *out = new bimproj_site_map();
  } catch (...) { return BIMPROJ_E_NO_MEMORY; }
  return BIMPROJ_OK;
}

void bimproj_site_map_free(bimproj_site_map* map) { delete map; }

const char* bimproj_site_map_last_error(const bimproj_site_map* map) {
  if (!map) return "invalid handle (NULL)";
  return map->last_error.c_str();
}

bimproj_status bimproj_site_map_load(bimproj_site_map* map, const char* path) {
  if (!map) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(map, [&] {
    if (auto s = need(map, path && *path, "path is NULL or empty")) return s;
    bimproj::SiteMap loaded;
    if (auto e = bimproj::SiteMap::load(path, &loaded)) return map->fail(e);
    map->map = std::move(loaded);  // only on success: a failed load changes nothing
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_site_map_save(const bimproj_site_map* map, const char* path) {
  if (!map) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* m = const_cast<bimproj_site_map*>(map);  // last_error is the only thing touched
  return guarded(m, [&] {
    if (auto s = need(m, path && *path, "path is NULL or empty")) return s;
    return m->done(map->map.save(path));
  });
}

bimproj_status bimproj_site_map_set_source(bimproj_site_map* map, const char* source) {
  if (!map) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(map, [&] {
    if (auto s = need(map, source != nullptr, "source is NULL")) return s;
    map->map.set_source(source);
    return BIMPROJ_OK;
  });
}

const char* bimproj_site_map_source(const bimproj_site_map* map) { return map ? map->map.source().c_str() : ""; }

bimproj_status bimproj_site_map_id(const bimproj_site_map* map, char* buf, size_t cap) {
  if (!map || !buf) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* m = const_cast<bimproj_site_map*>(map);
  return guarded(m, [&] {
    if (cap < kIdBufferBytes) return m->fail(BIMPROJ_E_BUFFER_TOO_SMALL, "site map id needs a buffer of 17 bytes");
    std::snprintf(buf, cap, "%016llx", static_cast<unsigned long long>(map->map.content_hash()));
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_site_map_add_surface(bimproj_site_map* map, const char* guid, const char* ifc_class, int label,
                                            const double* vertices, size_t num_vertices, const uint32_t* ring_start,
                                            size_t num_rings, double plane_tol, size_t* index) {
  if (!map) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(map, [&] {
    if (auto s = need(map, guid && *guid, "guid is NULL or empty")) return s;
    if (auto s = need(map, ifc_class != nullptr, "ifc_class is NULL (pass \"\")")) return s;
    if (auto s = need(map, vertices && num_vertices >= 3, "a surface needs at least 3 vertices")) return s;
    if (auto s = need(map, (ring_start == nullptr) == (num_rings == 0),
                      "ring_start and num_rings must both be given or both be empty"))
      return s;
    if (num_vertices > UINT32_MAX) return map->fail(BIMPROJ_E_OUT_OF_RANGE, "too many vertices");
    if (num_rings > num_vertices / 3)
      return map->fail(BIMPROJ_E_INVALID_ARGUMENT, "more rings than 3-vertex rings fit");
    bimproj::Surface s;
    s.guid = guid;
    s.ifc_class = ifc_class;
    s.label = label;
    s.polygon.vertices.resize(num_vertices);
    for (size_t i = 0; i < num_vertices; ++i)
      s.polygon.vertices[i] = Eigen::Vector3d(vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]);
    if (num_rings > 0) s.polygon.ring_start.assign(ring_start, ring_start + num_rings);
    size_t idx = 0;
    if (auto e = map->map.add_surface(std::move(s), plane_tol, &idx)) return map->fail(e);
    if (index) *index = idx;
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_site_map_surface_count(const bimproj_site_map* map, size_t* count) {
  if (!map || !count) return BIMPROJ_E_INVALID_ARGUMENT;
  *count = map->map.surfaces().size();
  return BIMPROJ_OK;
}

static bimproj_status check_index(const bimproj_site_map* map, size_t i) {
  if (i < map->map.surfaces().size()) return BIMPROJ_OK;
  return const_cast<bimproj_site_map*>(map)->fail(
      BIMPROJ_E_OUT_OF_RANGE,
      "surface index " + std::to_string(i) + " >= count " + std::to_string(map->map.surfaces().size()));
}

bimproj_status bimproj_site_map_surface_get(const bimproj_site_map* map, size_t i, const char** guid,
                                            const char** ifc_class, int* label, double normal[3], double* offset,
                                            double* area) {
  if (!map) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = check_index(map, i)) return s;
  const bimproj::Surface& s = map->map.surfaces()[i];
  if (guid) *guid = s.guid.c_str();
  if (ifc_class) *ifc_class = s.ifc_class.c_str();
  if (label) *label = s.label;
  if (normal)
    for (int k = 0; k < 3; ++k) normal[k] = s.plane.normal[k];
  if (offset) *offset = s.plane.offset;
  if (area) *area = s.area;
  return BIMPROJ_OK;
}

bimproj_status bimproj_site_map_surface_polygon(const bimproj_site_map* map, size_t i, const double** vertices,
                                                size_t* num_vertices, const uint32_t** ring_start, size_t* num_rings) {
  if (!map || !vertices || !num_vertices || !ring_start || !num_rings) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = check_index(map, i)) return s;
  const bimproj::Surface& s = map->map.surfaces()[i];
  // Eigen::Vector3d is three packed doubles, so the vector's storage is xyz-interleaved.
  static_assert(sizeof(Eigen::Vector3d) == 3 * sizeof(double), "Vector3d must be packed");
  *vertices = s.polygon.vertices.front().data();
  *num_vertices = s.polygon.vertices.size();
  *ring_start = s.polygon.ring_start.data();
  *num_rings = s.polygon.ring_start.size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_site_map_find_surface(const bimproj_site_map* map, const char* guid, size_t* index) {
  if (!map || !guid || !index) return BIMPROJ_E_INVALID_ARGUMENT;
  const auto& ss = map->map.surfaces();
  for (size_t i = 0; i < ss.size(); ++i)
    if (ss[i].guid == guid) {
      *index = i;
      return BIMPROJ_OK;
    }
  return const_cast<bimproj_site_map*>(map)->fail(BIMPROJ_E_NOT_FOUND, std::string("no surface with GUID ") + guid);
}

bimproj_status bimproj_site_map_nearest_surface(const bimproj_site_map* map, const double p[3], uint32_t label_mask,
                                                size_t* index, double* distance) {
  if (!map || !p || !index || !distance) return BIMPROJ_E_INVALID_ARGUMENT;
  auto* m = const_cast<bimproj_site_map*>(map);
  if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
    return m->fail(BIMPROJ_E_NOT_FINITE, "query point is NaN or infinite");
  if (label_mask >> BIMPROJ_LABEL_COUNT)
    return m->fail(BIMPROJ_E_OUT_OF_RANGE, "label mask has bits beyond the last label");
  if (!map->map.nearest_surface(Eigen::Vector3d(p[0], p[1], p[2]), label_mask, index, distance))
    return m->fail(BIMPROJ_E_NOT_FOUND, "no surface with the requested labels");
  return BIMPROJ_OK;
}

bimproj_status bimproj_site_map_set_mesh(bimproj_site_map* map, const double* vertices, size_t num_vertices,
                                         const uint32_t* triangles, size_t num_triangles,
                                         const uint32_t* triangle_element, const char* const* element_guids,
                                         size_t num_elements) {
  if (!map) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(map, [&] {
    if (auto s = need(map, num_vertices == 0 || vertices, "vertices is NULL")) return s;
    if (auto s = need(map, num_triangles == 0 || triangles, "triangles is NULL")) return s;
    if (auto s = need(map, num_elements == 0 || element_guids, "element_guids is NULL")) return s;
    if (num_vertices > UINT32_MAX || num_triangles > UINT32_MAX || num_elements > UINT32_MAX)
      return map->fail(BIMPROJ_E_OUT_OF_RANGE, "mesh too large for the site-map format");
    bimproj::Mesh m;
    m.vertices.assign(vertices, vertices + 3 * num_vertices);
    m.triangles.assign(triangles, triangles + 3 * num_triangles);
    if (triangle_element) m.triangle_element.assign(triangle_element, triangle_element + num_triangles);
    for (size_t i = 0; i < num_elements; ++i) {
      if (!element_guids[i])
        return map->fail(BIMPROJ_E_INVALID_ARGUMENT, "element GUID " + std::to_string(i) + " is NULL");
      m.element_guids.emplace_back(element_guids[i]);
    }
    return map->done(map->map.set_mesh(std::move(m)));
  });
}

bimproj_status bimproj_site_map_mesh(const bimproj_site_map* map, const double** vertices, size_t* num_vertices,
                                     const uint32_t** triangles, size_t* num_triangles,
                                     const uint32_t** triangle_element) {
  if (!map || !vertices || !num_vertices || !triangles || !num_triangles || !triangle_element)
    return BIMPROJ_E_INVALID_ARGUMENT;
  const bimproj::Mesh& m = map->map.mesh();
  *num_vertices = m.vertices.size() / 3;
  *num_triangles = m.triangles.size() / 3;
  *vertices = m.vertices.empty() ? nullptr : m.vertices.data();
  *triangles = m.triangles.empty() ? nullptr : m.triangles.data();
  *triangle_element = m.triangle_element.empty() ? nullptr : m.triangle_element.data();
  return BIMPROJ_OK;
}

bimproj_status bimproj_site_map_element_count(const bimproj_site_map* map, size_t* count) {
  if (!map || !count) return BIMPROJ_E_INVALID_ARGUMENT;
  *count = map->map.mesh().element_guids.size();
  return BIMPROJ_OK;
}

bimproj_status bimproj_site_map_element_guid(const bimproj_site_map* map, size_t i, const char** guid) {
  if (!map || !guid) return BIMPROJ_E_INVALID_ARGUMENT;
  const auto& g = map->map.mesh().element_guids;
  if (i >= g.size())
    return const_cast<bimproj_site_map*>(map)->fail(
        BIMPROJ_E_OUT_OF_RANGE, "element index " + std::to_string(i) + " >= count " + std::to_string(g.size()));
  *guid = g[i].c_str();
  return BIMPROJ_OK;
}

bimproj_status bimproj_site_map_bounds(const bimproj_site_map* map, double min_xyz[3], double max_xyz[3]) {
  if (!map || !min_xyz || !max_xyz) return BIMPROJ_E_INVALID_ARGUMENT;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = Eigen::Vector3d::Constant(-INFINITY);
  for (const auto& s : map->map.surfaces())
    for (const auto& v : s.polygon.vertices) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
  const auto& mv = map->map.mesh().vertices;
  for (size_t i = 0; i + 2 < mv.size(); i += 3) {
    const Eigen::Vector3d v(mv[i], mv[i + 1], mv[i + 2]);
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  if (!lo.allFinite()) return const_cast<bimproj_site_map*>(map)->fail(BIMPROJ_E_STATE, "site map is empty");
  for (int k = 0; k < 3; ++k) {
    min_xyz[k] = lo[k];
    max_xyz[k] = hi[k];
  }
  return BIMPROJ_OK;
}

}  // extern "C"

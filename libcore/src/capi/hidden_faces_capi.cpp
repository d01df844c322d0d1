// SPDX-License-Identifier: Apache-2.0
// C API of the site-map extraction's hidden-face test (sitemap/hidden_faces.hpp).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <memory>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "bimproj/bimproj.h"
#include "capi/handle.hpp"
#include "sitemap/hidden_faces.hpp"
#include "sitemap/planar_faces.hpp"

struct bimproj_occluders : bimproj::HandleBase {
  bimproj::sitemap::Occluders occ;
};

namespace {

// Most probes per side of a face's grid (grid x grid probes; the message spells the value).
constexpr int kMaxProbeGrid = 64;

// Runs fn(i) for i in [0, n) on up to `threads` workers (0 = the machine's cores), the calling
// thread among them; false when an item threw (only allocation can).
template <class Fn>
bool parallel_for(size_t n, uint32_t threads, Fn&& fn) {
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  auto work = [&]() {
    try {
      for (size_t i; !failed.load(std::memory_order_relaxed) && (i = next.fetch_add(1)) < n;) fn(i);
    } catch (...) { failed = true; }
  };
  unsigned nt = threads ? threads : std::max(1u, std::thread::hardware_concurrency());
  nt = static_cast<unsigned>(std::min<size_t>(nt, n));
  std::vector<std::thread> pool;
  for (unsigned i = 1; i < nt; ++i) {
    try {
      pool.emplace_back(work);
    } catch (const std::system_error&) {
      break;  // fewer threads than asked: the calling thread still does the rest
    }
  }
  work();
  for (auto& th : pool) th.join();
  return !failed;
}

}  // namespace

using bimproj::guarded;

extern "C" {

bimproj_status bimproj_occluders_new(const double* v, size_t nv, const uint32_t* t, size_t nt, const uint32_t* ts,
                                     const uint32_t* key, size_t ns, bimproj_occluders** out) {
  if (!out) return BIMPROJ_E_INVALID_ARGUMENT;
  *out = nullptr;
  try {
    std::unique_ptr<bimproj_occluders> h(new bimproj_occluders());
    if (auto e = bimproj::sitemap::Occluders::build(v, nv, t, nt, ts, key, ns, &h->occ)) return e.status;
    *out = h.release();
    return BIMPROJ_OK;
  } catch (const std::bad_alloc&) { return BIMPROJ_E_NO_MEMORY; } catch (...) {
    return BIMPROJ_E_INTERNAL;
  }
}

void bimproj_occluders_free(bimproj_occluders* occ) { delete occ; }

const char* bimproj_occluders_last_error(const bimproj_occluders* occ) { return occ ? occ->last_error.c_str() : ""; }

bimproj_status bimproj_occluders_hidden_faces(bimproj_occluders* h, const double* normals, const uint32_t* face_key,
                                              size_t nf, const double* points, size_t np, const uint32_t* ring_start,
                                              size_t nr, const uint32_t* face_ring, uint32_t grid, double offset,
                                              uint32_t num_threads, uint32_t* probes, uint32_t* inside,
                                              uint32_t* by_solid) {
  if (!h) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(h, [&]() -> bimproj_status {
    if (nf == 0) return BIMPROJ_OK;
    if (!normals || !face_key || !points || !ring_start || !face_ring || !probes || !inside || !by_solid)
      return h->fail(BIMPROJ_E_INVALID_ARGUMENT, "an input or output array is NULL");
    if (grid < 1 || grid > kMaxProbeGrid)
      return h->fail(BIMPROJ_E_OUT_OF_RANGE, "grid must be 1..64, got " + std::to_string(grid));
    if (!std::isfinite(offset)) return h->fail(BIMPROJ_E_NOT_FINITE, "offset is NaN or infinite");
    for (size_t i = 0; i < 3 * np; ++i)
      if (!std::isfinite(points[i]))
        return h->fail(BIMPROJ_E_NOT_FINITE, "point " + std::to_string(i / 3) + " is NaN or infinite");
    if (ring_start[0] != 0 || ring_start[nr] != np)
      return h->fail(BIMPROJ_E_OUT_OF_RANGE, "ring_start must run from 0 to num_points");
    for (size_t r = 0; r < nr; ++r)
      if (ring_start[r + 1] < ring_start[r])
        return h->fail(BIMPROJ_E_OUT_OF_RANGE, "ring_start decreases at ring " + std::to_string(r));
    if (face_ring[0] != 0 || face_ring[nf] != nr)
      return h->fail(BIMPROJ_E_OUT_OF_RANGE, "face_ring_start must run from 0 to num_rings");
    for (size_t f = 0; f < nf; ++f) {
      if (face_ring[f + 1] < face_ring[f])
        return h->fail(BIMPROJ_E_OUT_OF_RANGE, "face_ring_start decreases at face " + std::to_string(f));
      if (face_ring[f + 1] == face_ring[f])
        return h->fail(BIMPROJ_E_INVALID_ARGUMENT, "face " + std::to_string(f) + " has no ring");
      const uint32_t r0 = face_ring[f];
      if (ring_start[r0 + 1] - ring_start[r0] < 3)
        return h->fail(BIMPROJ_E_INVALID_ARGUMENT,
                       "face " + std::to_string(f) + ": outer ring has fewer than 3 points");
      const Eigen::Vector3d n(normals[3 * f], normals[3 * f + 1], normals[3 * f + 2]);
      if (!n.allFinite())
        return h->fail(BIMPROJ_E_NOT_FINITE, "normal of face " + std::to_string(f) + " is NaN or infinite");
      if (n.squaredNorm() == 0.0)
        return h->fail(BIMPROJ_E_GEOMETRY, "normal of face " + std::to_string(f) + " is zero");
    }

    // Faces are independent: workers take the next face from a shared counter and write only
    // their own face's outputs, so the result does not depend on the thread count.
    std::vector<bimproj::sitemap::FaceAnswer> ans(nf);
    const bool ok = parallel_for(nf, num_threads, [&](size_t f) {
      std::vector<std::vector<Eigen::Vector3d>> rings;
      for (uint32_t r = face_ring[f]; r < face_ring[f + 1]; ++r) {
        rings.emplace_back();
        for (uint32_t k = ring_start[r]; k < ring_start[r + 1]; ++k)
          rings.back().emplace_back(points[3 * k], points[3 * k + 1], points[3 * k + 2]);
      }
      const Eigen::Vector3d n(normals[3 * f], normals[3 * f + 1], normals[3 * f + 2]);
      ans[f] = h->occ.test_face(n, face_key[f], rings, static_cast<int>(grid), offset);
    });
    if (!ok) return h->fail(BIMPROJ_E_NO_MEMORY, "out of memory while testing faces");
    for (size_t f = 0; f < nf; ++f) {
      probes[f] = ans[f].probes;
      inside[f] = ans[f].inside;
      by_solid[f] = ans[f].by;
    }
    return BIMPROJ_OK;
  });
}

}  // extern "C"

// ------------------------------------------------------------------------------ planar faces

struct bimproj_faces : bimproj::HandleBase {
  std::vector<uint32_t> face_element, face_ring{0}, ring_start{0};
  std::vector<double> face_data, points;
  void clear() {
    face_element.clear();
    face_data.clear();
    points.clear();
    face_ring.assign(1, 0);
    ring_start.assign(1, 0);
  }
};

extern "C" {

bimproj_status bimproj_faces_new(bimproj_faces** out) {
  if (!out) return BIMPROJ_E_INVALID_ARGUMENT;
  *out = new (std::nothrow) bimproj_faces();
  return *out ? BIMPROJ_OK : BIMPROJ_E_NO_MEMORY;
}

void bimproj_faces_free(bimproj_faces* f) { delete f; }

const char* bimproj_faces_last_error(const bimproj_faces* f) { return f ? f->last_error.c_str() : ""; }

bimproj_status bimproj_faces_extract(bimproj_faces* h, const double* v, size_t nv, const uint32_t* t, size_t nt,
                                     const uint32_t* evs, const uint32_t* ets, size_t ne, double weld_tol,
                                     double normal_tol, double plane_tol, double min_area, uint32_t num_threads) {
  if (!h) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(h, [&]() -> bimproj_status {
    h->clear();
    if (!evs || !ets) return h->fail(BIMPROJ_E_INVALID_ARGUMENT, "element starts are NULL");
    if ((nv && !v) || (nt && !t)) return h->fail(BIMPROJ_E_INVALID_ARGUMENT, "vertices or triangles are NULL");
    for (double x : {weld_tol, normal_tol, plane_tol})
      if (!std::isfinite(x) || x <= 0)
        return h->fail(BIMPROJ_E_INVALID_ARGUMENT, "tolerances must be positive and finite");
    if (!std::isfinite(min_area)) return h->fail(BIMPROJ_E_INVALID_ARGUMENT, "min_area must be finite");
    if (evs[0] != 0 || evs[ne] != nv || ets[0] != 0 || ets[ne] != nt)
      return h->fail(BIMPROJ_E_OUT_OF_RANGE, "element starts must run from 0 to the vertex and triangle counts");
    // Every start first: only non-decreasing starts ending at the totals keep each element's
    // triangle range inside the caller's array (a start beyond nt in the middle would otherwise
    // be read through before the element after it showed the decrease).
    for (size_t e = 0; e < ne; ++e)
      if (evs[e + 1] < evs[e] || ets[e + 1] < ets[e])
        return h->fail(BIMPROJ_E_OUT_OF_RANGE, "element starts decrease at element " + std::to_string(e));
    for (size_t e = 0; e < ne; ++e) {
      const uint32_t n = evs[e + 1] - evs[e];
      for (size_t i = 3 * size_t{ets[e]}; i < 3 * size_t{ets[e + 1]}; ++i)
        if (t[i] >= n)
          return h->fail(BIMPROJ_E_OUT_OF_RANGE, "element " + std::to_string(e) + ": triangle " +
                                                     std::to_string(i / 3) + " uses vertex " + std::to_string(t[i]) +
                                                     " of " + std::to_string(n));
    }
    for (size_t i = 0; i < 3 * nv; ++i)
      if (!std::isfinite(v[i]))
        return h->fail(BIMPROJ_E_NOT_FINITE, "vertex " + std::to_string(i / 3) + " is NaN or infinite");
    bimproj::sitemap::PlanarSettings s;
    s.weld_tol = weld_tol;
    s.cos_normal_tol = std::cos(normal_tol);
    s.plane_tol = plane_tol;
    s.min_area = min_area;
    std::vector<std::vector<bimproj::sitemap::PlanarFace>> per(ne);
    const bool ok = parallel_for(ne, num_threads, [&](size_t e) {
      per[e] = bimproj::sitemap::planar_faces(v + 3 * size_t{evs[e]}, evs[e + 1] - evs[e], t + 3 * size_t{ets[e]},
                                              ets[e + 1] - ets[e], s);
    });
    if (!ok) return h->fail(BIMPROJ_E_NO_MEMORY, "out of memory while extracting faces");
    for (size_t e = 0; e < ne; ++e) {
      for (const auto& f : per[e]) {
        h->face_element.push_back(static_cast<uint32_t>(e));
        h->face_data.insert(h->face_data.end(), {f.normal.x(), f.normal.y(), f.normal.z(), f.offset, f.area});
        for (const auto& r : f.rings) {
          for (const auto& p : r) h->points.insert(h->points.end(), {p.x(), p.y(), p.z()});
          h->ring_start.push_back(static_cast<uint32_t>(h->points.size() / 3));
        }
        h->face_ring.push_back(static_cast<uint32_t>(h->ring_start.size() - 1));
      }
    }
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_faces_result(const bimproj_faces* h, size_t* nf, const uint32_t** fe, const double** fd,
                                    const uint32_t** fr, size_t* nr, const uint32_t** rs, size_t* np,
                                    const double** pts) {
  if (!h || !nf || !fe || !fd || !fr || !nr || !rs || !np || !pts) return BIMPROJ_E_INVALID_ARGUMENT;
  *nf = h->face_element.size();
  *fe = h->face_element.data();
  *fd = h->face_data.data();
  *fr = h->face_ring.data();
  *nr = h->ring_start.size() - 1;
  *rs = h->ring_start.data();
  *np = h->points.size() / 3;
  *pts = h->points.data();
  return BIMPROJ_OK;
}

}  // extern "C"

// SPDX-License-Identifier: Apache-2.0
// C API of the layout renderer (bimproj_renderer_*): argument checks, then render::GlRenderer.
#include <cmath>
#include <memory>
#include <string>

#include "bimproj/bimproj.h"
#include "capi/handle.hpp"
#include "capi/site_map_handle.hpp"
#include "geometry/tolerances.hpp"
#include "geometry/transform.hpp"
#include "render/gl_renderer.hpp"
#include "render/layout.hpp"
#include "render/projector_model.hpp"

struct bimproj_renderer : bimproj::HandleBase {
  bimproj::render::GlRenderer gl;
};

using bimproj::guarded;

namespace {

// Input limits of the renderer's setters (the messages spell the values): line width [mm],
// minimum line width [px], occluder triangles.
constexpr double kMaxLineWidthMm = 1000.0;
constexpr double kMaxMinLinePx = 16.0;
constexpr size_t kMaxOccluderTriangles = size_t{1} << 28;

bimproj_status need_open(bimproj_renderer* r) {
  if (!r->gl.is_open()) return r->fail(BIMPROJ_E_STATE, "renderer not open: call bimproj_renderer_open first");
  return BIMPROJ_OK;
}

bimproj_status open_impl(bimproj_renderer* r, void* display, int w, int h, const double* K, const double* dist) {
  if (!r) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(r, [&]() -> bimproj_status {
    if (r->gl.is_open())
      return r->fail(BIMPROJ_E_STATE, "renderer already open (make a new one for another projector)");
    bimproj::render::Lens lens;
    if (auto e = bimproj::render::lens_from_arrays(w, h, K, dist, &lens)) return r->fail(e);
    return r->done(r->gl.open(display, lens));
  });
}

}  // namespace

extern "C" {

bimproj_status bimproj_renderer_new(bimproj_renderer** out) {
  if (!out) return BIMPROJ_E_INVALID_ARGUMENT;
  try {
    *out = new bimproj_renderer();
    return BIMPROJ_OK;
  } catch (...) {
    *out = nullptr;
    return BIMPROJ_E_NO_MEMORY;
  }
}

void bimproj_renderer_free(bimproj_renderer* r) { delete r; }

const char* bimproj_renderer_last_error(const bimproj_renderer* r) {
  return r ? r->last_error.c_str() : "invalid handle (NULL)";
}

bimproj_status bimproj_renderer_open(bimproj_renderer* r, int w, int h, const double K[9], const double dist[5]) {
  return open_impl(r, nullptr, w, h, K, dist);
}

bimproj_status bimproj_renderer_open_on_display(bimproj_renderer* r, void* display, int w, int h, const double K[9],
                                                const double dist[5]) {
  if (!r) return BIMPROJ_E_INVALID_ARGUMENT;
  if (!display)
    return r->fail(BIMPROJ_E_INVALID_ARGUMENT, "EGL display is NULL (use bimproj_renderer_open for an own one)");
  return open_impl(r, display, w, h, K, dist);
}

bimproj_status bimproj_renderer_info(const bimproj_renderer* r, int* w, int* h, int* rw, int* rh, const char** name) {
  if (!r) return BIMPROJ_E_INVALID_ARGUMENT;
  if (!r->gl.is_open()) return BIMPROJ_E_STATE;  // const handle: no message to record
  if (w) *w = r->gl.lens().width;
  if (h) *h = r->gl.lens().height;
  if (rw) *rw = r->gl.render_width();
  if (rh) *rh = r->gl.render_height();
  if (name) *name = r->gl.gl_renderer().c_str();
  return BIMPROJ_OK;
}

bimproj_status bimproj_renderer_set_line_width_mm(bimproj_renderer* r, double mm) {
  if (!r) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = need_open(r)) return s;
  if (!std::isfinite(mm)) return r->fail(BIMPROJ_E_NOT_FINITE, "line width is NaN or infinite");
  if (!(mm > 0.0 && mm <= kMaxLineWidthMm))
    return r->fail(BIMPROJ_E_OUT_OF_RANGE, "line width must be in (0, 1000] mm");
  r->gl.line_width = mm * 1e-3;
  r->gl.items_changed();
  return BIMPROJ_OK;
}

bimproj_status bimproj_renderer_set_min_line_px(bimproj_renderer* r, double px) {
  if (!r) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = need_open(r)) return s;
  if (std::isnan(px)) return r->fail(BIMPROJ_E_NOT_FINITE, "minimum line width is NaN");
  if (!(px >= 0.0 && px <= kMaxMinLinePx))
    return r->fail(BIMPROJ_E_OUT_OF_RANGE, "minimum line width must be in [0, 16] px");
  r->gl.min_line_px = px;
  return BIMPROJ_OK;
}

bimproj_status bimproj_renderer_set_brightness(bimproj_renderer* r, int background, int foreground) {
  if (!r) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = need_open(r)) return s;
  if (background < 0 || background > 255 || foreground < 0 || foreground > 255)
    return r->fail(BIMPROJ_E_OUT_OF_RANGE, "gray levels must be in [0, 255]");
  r->gl.background = static_cast<uint8_t>(background);
  r->gl.foreground = static_cast<uint8_t>(foreground);
  return BIMPROJ_OK;
}

bimproj_status bimproj_renderer_set_occluder(bimproj_renderer* r, const double* v, size_t nv, const uint32_t* t,
                                             size_t nt) {
  if (!r) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(r, [&]() -> bimproj_status {
    if (auto s = need_open(r)) return s;
    if (nt > 0 && (!v || !t)) return r->fail(BIMPROJ_E_INVALID_ARGUMENT, "vertices or triangles is NULL");
    if (nt > kMaxOccluderTriangles) return r->fail(BIMPROJ_E_OUT_OF_RANGE, "too many triangles");
    if (nt == 0) {
      r->gl.set_occluder({}, {});
      return BIMPROJ_OK;
    }
    for (size_t i = 0; i < 3 * nv; ++i)
      if (!std::isfinite(v[i]))
        return r->fail(BIMPROJ_E_NOT_FINITE, "occluder vertex " + std::to_string(i / 3) + " is NaN or infinite");
    for (size_t i = 0; i < 3 * nt; ++i)
      if (t[i] >= nv)
        return r->fail(BIMPROJ_E_OUT_OF_RANGE,
                       "occluder triangle " + std::to_string(i / 3) + " has a vertex index beyond the vertices");
    r->gl.set_occluder(std::vector<double>(v, v + 3 * nv), std::vector<uint32_t>(t, t + 3 * nt));
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_renderer_set_site_mesh(bimproj_renderer* r, const bimproj_site_map* map) {
  if (!r) return BIMPROJ_E_INVALID_ARGUMENT;
  if (!map) return r->fail(BIMPROJ_E_INVALID_ARGUMENT, "site map is NULL");
  const double* v = nullptr;
  const uint32_t *t = nullptr, *te = nullptr;
  size_t nv = 0, nt = 0;
  if (auto s = bimproj_site_map_mesh(map, &v, &nv, &t, &nt, &te))
    return r->fail(s, "site map mesh: " + map->last_error);
  if (nt == 0) return r->fail(BIMPROJ_E_STATE, "the site map has no triangle mesh");
  return bimproj_renderer_set_occluder(r, v, nv, t, nt);
}

bimproj_status bimproj_renderer_clear_items(bimproj_renderer* r) {
  if (!r) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = need_open(r)) return s;
  r->gl.items.clear();
  r->gl.items_changed();
  return BIMPROJ_OK;
}

bimproj_status bimproj_renderer_add_outline(bimproj_renderer* r, uint32_t item, const double normal[3],
                                            const double* vertices, size_t nv, const uint32_t* ring_start,
                                            size_t num_rings) {
  if (!r) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(r, [&]() -> bimproj_status {
    if (auto s = need_open(r)) return s;
    if (nv > bimproj::kMaxOutlineVertices) return r->fail(BIMPROJ_E_OUT_OF_RANGE, "too many outline vertices");
    std::vector<bimproj::render::Stroke> st;
    if (auto e = bimproj::render::outline_strokes(normal, vertices, nv, ring_start, num_rings, &st))
      return r->fail(e.status, "outline: " + e.message);
    auto& it = r->gl.items[item];
    it.strokes.insert(it.strokes.end(), st.begin(), st.end());
    r->gl.items_changed();
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_renderer_add_mark(bimproj_renderer* r, uint32_t item, int kind, const double position[3],
                                         const double direction[3], const double normal[3], double size,
                                         const char* text) {
  if (!r) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(r, [&]() -> bimproj_status {
    if (auto s = need_open(r)) return s;
    std::vector<bimproj::render::Stroke> st;
    if (auto e = bimproj::render::mark_strokes(kind, position, direction, normal, size, text, &st))
      return r->fail(e.status, "mark: " + e.message);
    auto& it = r->gl.items[item];
    it.strokes.insert(it.strokes.end(), st.begin(), st.end());
    r->gl.items_changed();
    return BIMPROJ_OK;
  });
}

bimproj_status bimproj_renderer_set_item_visible(bimproj_renderer* r, uint32_t item, int visible) {
  if (!r) return BIMPROJ_E_INVALID_ARGUMENT;
  if (auto s = need_open(r)) return s;
  if (visible != 0 && visible != 1) return r->fail(BIMPROJ_E_INVALID_ARGUMENT, "visible must be 0 or 1");
  auto it = r->gl.items.find(item);
  if (it == r->gl.items.end()) return r->fail(BIMPROJ_E_NOT_FOUND, "no item " + std::to_string(item));
  it->second.visible = visible == 1;
  return BIMPROJ_OK;
}

bimproj_status bimproj_renderer_stats(const bimproj_renderer* r, size_t* num_items, size_t* num_quads) {
  if (!r) return BIMPROJ_E_INVALID_ARGUMENT;
  if (num_items) *num_items = r->gl.items.size();
  if (num_quads) *num_quads = r->gl.num_quads();
  return BIMPROJ_OK;
}

bimproj_status bimproj_renderer_render(bimproj_renderer* r, const double T_bim_projector[16]) {
  if (!r) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(r, [&]() -> bimproj_status {
    if (auto s = need_open(r)) return s;
    if (!T_bim_projector) return r->fail(BIMPROJ_E_INVALID_ARGUMENT, "T_bim_projector is NULL");
    Eigen::Isometry3d T;
    if (auto e = bimproj::transform_from_array(T_bim_projector, bimproj::kRigidTol, &T))
      return r->fail(e.status, "T_bim_projector: " + e.message);
    return r->done(r->gl.render(T));
  });
}

bimproj_status bimproj_renderer_read_gray8(bimproj_renderer* r, uint8_t* out, size_t cap) {
  if (!r) return BIMPROJ_E_INVALID_ARGUMENT;
  return guarded(r, [&]() -> bimproj_status {
    if (auto s = need_open(r)) return s;
    if (!out) return r->fail(BIMPROJ_E_INVALID_ARGUMENT, "output buffer is NULL");
    const size_t want = static_cast<size_t>(r->gl.lens().width) * r->gl.lens().height;
    if (cap < want)
      return r->fail(BIMPROJ_E_BUFFER_TOO_SMALL,
                     "buffer holds " + std::to_string(cap) + " bytes, the frame needs " + std::to_string(want));
    return r->done(r->gl.read_gray8(out));
  });
}

}  // extern "C"

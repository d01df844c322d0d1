// SPDX-License-Identifier: Apache-2.0
#include "layout.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "config.hpp"

namespace bimprojd {

LayoutRenderer::~LayoutRenderer() { bimproj_renderer_free(r_); }

bool LayoutRenderer::fail(bimproj_status st, const char* what, std::string* error) const {
  *error = std::string(what) + ": " + bimproj_status_str(st);
  const char* m = r_ ? bimproj_renderer_last_error(r_) : "";
  if (m && *m) *error += std::string(" (") + m + ")";
  return false;
}

bool LayoutRenderer::open(const Config& c, std::string* error) {
  bimproj_status st = bimproj_renderer_new(&r_);
  if (st != BIMPROJ_OK) return fail(st, "renderer", error);
  const auto& k = c.projector_fx_fy_cx_cy;
  const double K[9] = {k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1};
  w_ = static_cast<int>(c.display_width);
  h_ = static_cast<int>(c.display_height);
  st = bimproj_renderer_open(r_, w_, h_, K, c.projector_distortion.data());
  if (st == BIMPROJ_E_UNSUPPORTED)
    return fail(
        st, "no EGL/OpenGL ES 3 for the layout renderer (Mesa's EGL and a GLES 3 driver, e.g. llvmpipe, are needed)",
        error);
  if (st != BIMPROJ_OK) return fail(st, "opening the layout renderer", error);
  if ((st = bimproj_renderer_set_line_width_mm(r_, c.projector_line_width_mm)) != BIMPROJ_OK)
    return fail(st, "projector.line_width_mm", error);
  return true;
}

bool LayoutRenderer::set_site_mesh(const bimproj_site_map* map, std::string* error) {
  occluder_ = false;
  // Drop the previous site's occluder first: a failure below must not leave it in place.
  bimproj_renderer_set_occluder(r_, nullptr, 0, nullptr, 0);
  const bimproj_status st = bimproj_renderer_set_site_mesh(r_, map);
  if (st == BIMPROJ_E_STATE) {
    *error = "the site map has no triangle mesh: marks cannot be occluded by the walls";
    return false;
  }
  if (st != BIMPROJ_OK) return fail(st, "site map mesh as occluder", error);
  occluder_ = true;
  return true;
}

bool LayoutRenderer::set_goal_items(const bimproj::plan_t& plan, const std::string& goal_id, size_t* num_items,
                                    std::string* error, std::vector<CheckOutline>* outlines) {
  *num_items = 0;
  if (outlines) outlines->clear();
  bimproj_status st = bimproj_renderer_clear_items(r_);
  if (st != BIMPROJ_OK) return fail(st, "clearing the layout", error);
  const bimproj::goal_t* goal = nullptr;
  for (const auto& g : plan.goals)
    if (g.id == goal_id) goal = &g;
  if (!goal) {
    *error = "plan " + plan.plan_id + " has no goal '" + goal_id + "'";
    return false;
  }
  const std::set<std::string> wanted(goal->item_guids.begin(), goal->item_guids.end());
  std::vector<double> xyz;
  std::vector<uint32_t> rings;
  for (size_t i = 0; i < plan.items.size(); ++i) {
    const auto& it = plan.items[i];
    if (!wanted.count(it.guid)) continue;
    const uint32_t id = static_cast<uint32_t>(i);
    for (const auto& o : it.outlines) {
      xyz.clear();
      for (const auto& v : o.vertices) xyz.insert(xyz.end(), v.begin(), v.begin() + 3);
      rings.assign(o.ring_start.begin(), o.ring_start.end());
      st = bimproj_renderer_add_outline(r_, id, o.normal, xyz.data(), o.vertices.size(), rings.data(), rings.size());
      if (st != BIMPROJ_OK) return fail(st, ("item " + it.guid + ": outline on " + o.base_guid).c_str(), error);
      if (outlines) {
        CheckOutline c;
        c.item = id;
        c.guid = it.guid;
        std::copy(o.normal, o.normal + 3, c.normal);
        c.xyz = xyz;
        c.rings = rings;
        outlines->push_back(std::move(c));
      }
    }
    for (const auto& m : it.marks) {
      // A mark lies on one of the item's base planes: the one nearest its anchor.
      const bimproj::outline_t* base = nullptr;
      double best = std::numeric_limits<double>::infinity();
      for (const auto& o : it.outlines) {
        const double d = std::fabs(o.normal[0] * m.position[0] + o.normal[1] * m.position[1] +
                                   o.normal[2] * m.position[2] - o.offset);
        if (d < best) best = d, base = &o;
      }
      if (!base) {
        *error = "item " + it.guid + ": marks but no outline to put them on";
        return false;
      }
      st = bimproj_renderer_add_mark(r_, id, m.kind, m.position, m.direction, base->normal, m.size, m.text.c_str());
      if (st != BIMPROJ_OK) return fail(st, ("item " + it.guid + ": mark").c_str(), error);
    }
    ++*num_items;
  }
  return true;
}

bool LayoutRenderer::set_item_visible(uint32_t item, bool visible, std::string* error) {
  const bimproj_status st = bimproj_renderer_set_item_visible(r_, item, visible ? 1 : 0);
  if (st != BIMPROJ_OK) return fail(st, "item visibility", error);
  return true;
}

bool LayoutRenderer::render(const double T_bim_projector[16], std::vector<uint8_t>* gray, std::string* error) {
  bimproj_status st = bimproj_renderer_render(r_, T_bim_projector);
  if (st != BIMPROJ_OK) return fail(st, "rendering the layout", error);
  gray->resize(static_cast<size_t>(w_) * h_);
  st = bimproj_renderer_read_gray8(r_, gray->data(), gray->size());
  if (st != BIMPROJ_OK) return fail(st, "reading the layout frame back", error);
  return true;
}

const char* LayoutRenderer::gl_renderer() const {
  const char* s = nullptr;
  if (!r_ || bimproj_renderer_info(r_, nullptr, nullptr, nullptr, nullptr, &s) != BIMPROJ_OK || !s) return "?";
  return s;
}

}  // namespace bimprojd

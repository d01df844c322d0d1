// SPDX-License-Identifier: Apache-2.0
// The daemon's side of the layout renderer (libcore bimproj_renderer_*, docs/render.md):
// a projector profile from config, the site map's mesh as occluder, the items of the goal
// being served, and one gray8 frame per projector pose (DESIGN.md §4.6).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <bimproj/plan_t.hpp>

#include "bimproj/bimproj.h"
#include "frame_check.hpp"

namespace bimprojd {

struct Config;

class LayoutRenderer {
 public:
  LayoutRenderer() = default;
  ~LayoutRenderer();
  LayoutRenderer(const LayoutRenderer&) = delete;
  LayoutRenderer& operator=(const LayoutRenderer&) = delete;

  /// Own surfaceless EGL context, projector intrinsics/distortion, line width. False with a
  /// message naming the EGL step that failed (no Mesa/GPU) or the bad profile value.
  bool open(const Config& c, std::string* error);
  /// The site map's triangle mesh becomes the depth-only occluder; a map without a mesh
  /// leaves none (has_occluder() false) and says why.
  bool set_site_mesh(const bimproj_site_map* map, std::string* error);
  bool has_occluder() const { return occluder_; }
  /// Replaces the items with those of `goal_id` in `plan` (item id = index in plan.items):
  /// every outline with its holes, and every mark on the base plane it lies on.
  /// `outlines` (may be null) gets every outline exactly as the renderer got it, with its
  /// item's GUID: what the camera check looks for. Every item starts visible.
  bool set_goal_items(const bimproj::plan_t& plan, const std::string& goal_id, size_t* num_items, std::string* error,
                      std::vector<CheckOutline>* outlines = nullptr);
  /// Hides (or shows) every outline and mark of item `item` from the next render on.
  bool set_item_visible(uint32_t item, bool visible, std::string* error);
  /// Renders from T_bim_projector and reads the frame back into `gray` (width*height bytes).
  bool render(const double T_bim_projector[16], std::vector<uint8_t>* gray, std::string* error);
  const char* gl_renderer() const;

 private:
  bool fail(bimproj_status st, const char* what, std::string* error) const;
  bimproj_renderer* r_ = nullptr;
  int w_ = 0, h_ = 0;
  bool occluder_ = false;
};

}  // namespace bimprojd

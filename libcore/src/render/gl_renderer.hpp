// SPDX-License-Identifier: Apache-2.0
// The layout renderer on OpenGL ES 3 through EGL (offscreen: surfaceless Mesa or a display
// the caller owns). One pass draws the site mesh depth-only, then the layout quads, with the
// lens distortion applied per vertex (geometry cut finely enough); for a lens the vertex model
// cannot follow (folds inside the image) pass 1 draws an ideal pinhole image and pass 2 remaps
// it into the projector image.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/error.hpp"
#include "render/layout.hpp"
#include "render/projector_model.hpp"

namespace bimproj::render {

struct GlState;  // EGL + GL objects, defined in gl_renderer.cpp (keeps EGL/GL headers private)

class GlRenderer {
 public:
  GlRenderer();
  ~GlRenderer();
  GlRenderer(const GlRenderer&) = delete;
  GlRenderer& operator=(const GlRenderer&) = delete;

  /// `display`: an initialised EGLDisplay, or nullptr for an own surfaceless Mesa display.
  Error open(void* display, const Lens& lens);
  bool is_open() const;

  const Lens& lens() const { return lens_; }
  int render_width() const;
  int render_height() const;
  const std::string& gl_renderer() const { return gl_renderer_; }

  double line_width = 0.003;  ///< [m]
  double min_line_px = 1.0;   ///< lines are widened to at least this many ideal-image pixels (0: never)
  double lift = 0.002;        ///< depth of the marks this far in front of their surface [m] (pixels unchanged)
  uint8_t background = 0, foreground = 255;
  Items items;

  void set_occluder(std::vector<double> vertices, std::vector<uint32_t> triangles);
  void items_changed() { geometry_dirty_ = true; }
  size_t num_quads() const;

  Error render(const Eigen::Isometry3d& T_bim_projector);
  Error read_gray8(uint8_t* out);
  bool has_frame() const { return has_frame_; }

 private:
  Error upload();
  Lens lens_;
  std::unique_ptr<GlState> gl_;
  std::string gl_renderer_;
  std::vector<double> mesh_v_;
  std::vector<uint32_t> mesh_t_;
  bool geometry_dirty_ = true, has_frame_ = false;
};

}  // namespace bimproj::render

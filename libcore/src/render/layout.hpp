// SPDX-License-Identifier: Apache-2.0
// Layout geometry as flat triangles for the GPU: every outline segment, cross stroke and
// glyph stroke becomes a quad lying in its base plane, so its width is constant on the
// surface whatever the projector's distance or incidence.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/error.hpp"

namespace bimproj::render {

/// One stroke: a segment on a plane with unit normal n, drawn `width` wide (square caps).
struct Stroke {
  Eigen::Vector3d a, b, n;
  double width = 0;  ///< [m]; <= 0: the renderer's line width
};

struct Item {
  std::vector<Stroke> strokes;
  bool visible = true;
};

/// Items by caller id; std::map so the draw order (and so the frame) is deterministic.
using Items = std::map<uint32_t, Item>;

/// Strokes of closed rings (`ring_start` as in the C API; empty = one ring).
Error outline_strokes(const double* normal, const double* vertices, size_t num_vertices, const uint32_t* ring_start,
                      size_t num_rings, std::vector<Stroke>* out);

/// Strokes of a cross (kind 1), label (2) or element id (3).
Error mark_strokes(int kind, const double* position, const double* direction, const double* normal, double size,
                   const char* text, std::vector<Stroke>* out);

/// Vertex of the item triangles: a point on the stroke's (cap-extended) centre line relative
/// to `origin` (float precision near a georeferenced site far from 0), the surface normal,
/// the in-plane offset to the quad's edge (the shader may widen it to a pixel minimum) and
/// half a width along the stroke (so the shader knows the stroke's direction on screen), and
/// where the corner sits on the stroke: side (-1/+1), end (-1 at a, +1 at b) and the
/// cap-extended length in half widths (the shader's anti-aliasing measures from its edges).
struct GpuVertex {
  float p[3];
  float n[3];
  float side[3];
  float along[3];
  float edge[3];  ///< end is 0 on the pieces' inner joints (no cap extension there)
  float u;        ///< position along the stroke from the cap at a [half widths]: 0 at a, edge[2] at b
};

/// Two triangles per stroke, or per piece when `max_piece` > 0: the stroke is then cut into
/// pieces no longer than `max_piece` [m] (for per-vertex lens distortion, which bends a line
/// only at its vertices).
void stroke_quads(const Stroke& s, double default_width, const Eigen::Vector3d& origin, std::vector<GpuVertex>* out,
                  double max_piece = 0.0);

}  // namespace bimproj::render

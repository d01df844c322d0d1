// SPDX-License-Identifier: Apache-2.0
// The projector's lens model (OpenCV pinhole + k1 k2 p1 p2 k3) and the remap that pre-applies
// its distortion: the renderer draws an ideal pinhole image, then every output pixel samples it
// at the ideal image point whose ray the distorted lens sends through that pixel.
#pragma once

#include <vector>

#include "core/error.hpp"

namespace bimproj::render {

/// Largest image side a lens may have, and the cap on the remap's ideal image [px]: beyond
/// what a projector or a GLES 3 context's render buffers offer (lens_from_arrays' message
/// spells the value).
constexpr int kMaxImageSidePx = 8192;
/// Cell of the remap's warp grid [px] (its accuracy is in Remap's comment).
constexpr int kRemapStepPx = 16;

struct Lens {
  int width = 0, height = 0;              ///< [px]
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< [px], OpenCV: pixel centres at integer coordinates
  double dist[5] = {0, 0, 0, 0, 0};       ///< k1, k2, p1, p2, k3
  bool distorted() const { return dist[0] || dist[1] || dist[2] || dist[3] || dist[4]; }
};

/// Checks size, K layout (zero skew, last row 0 0 1) and finiteness; fills `out`.
Error lens_from_arrays(int width, int height, const double* K, const double* dist, Lens* out);

/// Normalised ideal (x, y) -> distorted normalised (xd, yd), exactly as cv::projectPoints.
void distort(const Lens& l, double x, double y, double* xd, double* yd);

/// Inverse of distort by Newton's method from (x, y) as the first guess. False when it does
/// not converge or lands where the model folds over (Jacobian determinant <= 0).
bool undistort(const Lens& l, double xd, double yd, double* x, double* y);

/// The ideal pinhole camera the first pass renders with, and the warp mesh of the second:
/// a grid over the output image (nodes on pixel edges every `step` px) whose nodes carry
/// the ideal-image texture coordinate of their exact (distorted-lens) ray. Interpolating
/// inside a 16 px cell stays within ~0.06 px of the exact map even for a strong lens
/// (k1 = -0.18 at the corners; tested), and costs the GPU one texture fetch per pixel
/// instead of a per-pixel map lookup plus a fetch.
struct Remap {
  int width = 0, height = 0;              ///< ideal image size [px]
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< ideal camera [px]
  int step = kRemapStepPx;                ///< grid cell [px]
  std::vector<float> nodes;               ///< per node: x_ndc, y_ndc, s, t (s = t = -1: no valid ray)
  int cells_u = 0, cells_v = 0;           ///< grid cells across and down
  std::vector<char> cell_valid;           ///< cells whose four nodes all have a ray
  std::vector<uint32_t> triangles;        ///< the valid cells, 6 indices each, row-major
};

/// `max_size` caps the ideal image (a GL limit); beyond it the ideal focal length shrinks.
Error compute_remap(const Lens& l, int max_size, Remap* out);

/// Ideal-image texture coordinate of output pixel (u, v) by the exact per-pixel inverse
/// (for tests of the grid's accuracy). False where the lens gives no ray.
bool remap_exact(const Lens& l, const Remap& r, double u, double v, double* s, double* t);

}  // namespace bimproj::render

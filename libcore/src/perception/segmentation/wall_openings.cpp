// SPDX-License-Identifier: Apache-2.0
#include "perception/segmentation/wall_openings.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace bimproj {

namespace {

// Fewest points of a wall worth looking for openings in.
constexpr size_t kMinWallPoints = 10;
// A raster cell holds about this many points at the wall's density, so sparse sampling does not
// read as voids (a far wall in a LiDAR map has a few hundred points per m^2).
constexpr double kPointsPerCell = 6.0;
// Smallest extent the density is computed over [m^2] (a degenerate wall, all points on a line).
constexpr double kMinExtentM2 = 1e-6;
// Raster limits: at least 3 cells a side (an opening needs wall around it), at most 4e6 cells
// (a guard on memory and time for a huge, finely rastered wall).
constexpr int kMinRasterCells = 3;
constexpr double kMaxRasterCells = 4e6;
// A void filling less than 1/kMinVoidFill of its bounding box is ragged gaps from occlusion,
// not a rectangular opening (integer division: cells < box / 2).
constexpr int kMinVoidFill = 2;

}  // namespace

void classify_openings(const float* pts, const std::vector<uint32_t>& idx, double floor_z,
                       const PlaneSegmentationSettings& s, DetectedPlane* plane) {
  plane->openings.clear();
  plane->opening_mask = 0;
  if (idx.size() < kMinWallPoints) return;
  const Eigen::Vector3d c = plane->centroid;
  double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
  std::vector<Eigen::Vector2d> uv(idx.size());
  for (size_t k = 0; k < idx.size(); ++k) {
    const Eigen::Vector3d p = Eigen::Vector3d(pts[3 * idx[k]], pts[3 * idx[k] + 1], pts[3 * idx[k] + 2]) - c;
    uv[k] = {plane->axis_u.dot(p), plane->axis_v.dot(p)};
    umin = std::min(umin, uv[k].x());
    umax = std::max(umax, uv[k].x());
    vmin = std::min(vmin, uv[k].y());
    vmax = std::max(vmax, uv[k].y());
  }
  const double density = double(idx.size()) / std::max(kMinExtentM2, (umax - umin) * (vmax - vmin));
  const double cell = std::max(s.opening_cell, std::sqrt(kPointsPerCell / density));
  const int W = static_cast<int>(std::floor((umax - umin) / cell)) + 1;
  const int H = static_cast<int>(std::floor((vmax - vmin) / cell)) + 1;
  if (W < kMinRasterCells || H < kMinRasterCells || double(W) * H > kMaxRasterCells) return;
  std::vector<int> grid(size_t(W) * H, 0);  // 0 empty, 1 occupied, >1 component id + 2
  for (const auto& q : uv) {
    const int i = std::min(W - 1, static_cast<int>((q.x() - umin) / cell));
    const int j = std::min(H - 1, static_cast<int>((q.y() - vmin) / cell));
    grid[size_t(j) * W + i] = 1;
  }
  if (!std::isfinite(floor_z)) floor_z = c.z() + vmin * plane->axis_v.z();
  std::vector<int> stack;
  int comp = 2;
  for (int j0 = 0; j0 < H; ++j0)
    for (int i0 = 0; i0 < W; ++i0) {
      if (grid[size_t(j0) * W + i0] != 0) continue;
      // Flood fill one void (4-connected); record its box and which borders it touches.
      int i_lo = i0, i_hi = i0, j_lo = j0, j_hi = j0, cells = 0;
      bool side = false, top = false;
      stack.assign(1, j0 * W + i0);
      grid[size_t(j0) * W + i0] = comp;
      while (!stack.empty()) {
        const int at = stack.back();
        stack.pop_back();
        const int i = at % W, j = at / W;
        ++cells;
        i_lo = std::min(i_lo, i), i_hi = std::max(i_hi, i), j_lo = std::min(j_lo, j), j_hi = std::max(j_hi, j);
        if (i == 0 || i == W - 1) side = true;
        if (j == H - 1) top = true;
        const int nb[4][2] = {{i - 1, j}, {i + 1, j}, {i, j - 1}, {i, j + 1}};
        for (const auto& q : nb) {
          if (q[0] < 0 || q[0] >= W || q[1] < 0 || q[1] >= H) continue;
          int& g = grid[size_t(q[1]) * W + q[0]];
          if (g == 0) {
            g = comp;
            stack.push_back(q[1] * W + q[0]);
          }
        }
      }
      ++comp;
      // A void reaching the sides or the top of the wall's extent is the wall's outline,
      // not an opening; a door may (must) reach the bottom.
      if (side || top) continue;
      const int box = (i_hi - i_lo + 1) * (j_hi - j_lo + 1);
      if (cells < box / kMinVoidFill) continue;
      Opening o;
      o.uv_min = {umin + i_lo * cell, vmin + j_lo * cell};
      o.uv_max = {umin + (i_hi + 1) * cell, vmin + (j_hi + 1) * cell};
      o.width = o.uv_max.x() - o.uv_min.x();
      o.height = o.uv_max.y() - o.uv_min.y();
      const double bottom_z = c.z() + o.uv_min.y() * plane->axis_v.z();
      o.sill = std::max(0.0, bottom_z - floor_z);
      const bool at_floor = j_lo == 0 || o.sill <= s.door_floor_tolerance;
      if (at_floor) {
        if (o.width < s.door_min_width || o.width > s.door_max_width) continue;
        if (o.height < s.door_min_height || o.height > s.door_max_height) continue;
        o.type = kOpeningDoor;
      } else {
        if (o.sill < s.window_min_sill) continue;
        if (o.width < s.window_min_width || o.width > s.window_max_width) continue;
        if (o.height < s.window_min_height || o.height > s.window_max_height) continue;
        o.type = kOpeningWindow;
      }
      plane->opening_mask |= opening_bit(o.type);
      plane->openings.push_back(o);
    }
}

}  // namespace bimproj

// SPDX-License-Identifier: Apache-2.0
#include "perception/segmentation/voxel_grid.hpp"

#include <cmath>
#include <cstdlib>
#include <string>

#include "perception/voxel_hash.hpp"

namespace bimproj::segmentation {

namespace {

// Points grouped by voxel (counting sort), so each voxel's points are contiguous in `order`.
void group_points_by_cell(const std::vector<uint32_t>& cell_of, VoxelGrid* g) {
  uint32_t acc = 0;
  for (VoxelCell& c : g->cells) {
    c.begin = acc;
    acc += c.count;
    c.count = 0;
  }
  g->order.assign(acc, 0);
  for (size_t i = 0; i < cell_of.size(); ++i)
    if (cell_of[i] != VoxelHash::kNone) {
      VoxelCell& c = g->cells[cell_of[i]];
      g->order[c.begin + c.count++] = static_cast<uint32_t>(i);
    }
}

void link_neighbourhoods(const VoxelHash& hash, VoxelGrid* g) {
  const auto& cells = g->cells;
  g->nb_begin.assign(cells.size() + 1, 0);
  g->nb_cells.clear();
  g->nb_cells.reserve(cells.size() * 12);
  for (size_t ci = 0; ci < cells.size(); ++ci) {
    const VoxelCell& c = cells[ci];
    g->nb_begin[ci] = static_cast<uint32_t>(g->nb_cells.size());
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const uint32_t nb = hash.find(voxel_key(c.x + dx, c.y + dy, c.z + dz));
          if (nb != VoxelHash::kNone) g->nb_cells.push_back(nb);
        }
  }
  g->nb_begin[cells.size()] = static_cast<uint32_t>(g->nb_cells.size());
}

}  // namespace

Eigen::Vector3d VoxelGrid::centroid() const {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const VoxelCell& v : cells) c += v.own.s;
  return c / double(order.size());
}

Error build_voxel_grid(const float* points, size_t n, double voxel_size, VoxelGrid* g) {
  *g = VoxelGrid();
  bool have_origin = false;
  std::vector<uint8_t> finite(n, 0);
  for (size_t i = 0; i < n; ++i) {
    const float* p = points + 3 * i;
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      ++g->non_finite;
      continue;
    }
    finite[i] = 1;
    if (!have_origin) {
      g->origin = Eigen::Vector3d(p[0], p[1], p[2]);
      have_origin = true;
    }
  }
  if (!have_origin) return make_error(BIMPROJ_E_NOT_FINITE, "all " + std::to_string(n) + " points are NaN/Inf");

  const Eigen::Vector3d o = g->origin;
  const double inv = 1.0 / voxel_size;
  VoxelHash hash;
  hash.reserve(n / 8 + 64);
  auto& cells = g->cells;
  std::vector<uint32_t> cell_of(n, VoxelHash::kNone);
  for (size_t i = 0; i < n; ++i) {
    if (!finite[i]) continue;
    const Eigen::Vector3d p = Eigen::Vector3d(points[3 * i], points[3 * i + 1], points[3 * i + 2]) - o;
    const int64_t x = voxel_coord(p.x(), inv), y = voxel_coord(p.y(), inv), z = voxel_coord(p.z(), inv);
    if (std::abs(x) >= kMaxVoxelCoord || std::abs(y) >= kMaxVoxelCoord || std::abs(z) >= kMaxVoxelCoord)
      return make_error(BIMPROJ_E_OUT_OF_RANGE, "the cloud spans too many voxels for voxel_size");
    const uint32_t c = hash.insert(voxel_key(x, y, z), static_cast<uint32_t>(cells.size()));
    if (c == cells.size()) {
      VoxelCell nc;
      nc.x = int32_t(x), nc.y = int32_t(y), nc.z = int32_t(z);
      cells.push_back(nc);
    }
    cells[c].own.add(p);
    ++cells[c].count;
    cell_of[i] = c;
  }
  group_points_by_cell(cell_of, g);
  link_neighbourhoods(hash, g);
  return Error::ok();
}

}  // namespace bimproj::segmentation

// SPDX-License-Identifier: Apache-2.0
#include "perception/segmentation/region_growing.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace bimproj::segmentation {

namespace {

// Two touching regions merge when their normals agree within this share of the growing angle
// and each one's centroid lies within this share of the distance gate of the other's plane:
// stricter than growth itself.
constexpr double kMergeGateShare = 0.5;

int find_root(std::vector<int>& parent, int a) {
  while (parent[a] != a) a = parent[a] = parent[parent[a]];
  return a;
}

}  // namespace

Regions grow_regions(const VoxelGrid& g, const NormalField& nf, const PlaneSegmentationSettings& s) {
  const auto& cells = g.cells;
  std::vector<uint32_t> seeds;
  for (uint32_t i = 0; i < cells.size(); ++i)
    if (nf.curvature[i] < s.max_curvature) seeds.push_back(i);
  std::sort(seeds.begin(), seeds.end(), [&](uint32_t a, uint32_t b) { return nf.curvature[a] < nf.curvature[b]; });
  const double cos_angle = std::cos(s.normal_angle);
  // A voxel of a region rejected for its size is `tried`: not a seed again, but still free to
  // be grown into by a later region.
  std::vector<int> region(cells.size(), -1);
  std::vector<uint8_t> tried(cells.size(), 0);
  Regions out;
  auto& contacts = out.contacts;
  std::vector<uint32_t> queue;
  for (uint32_t seed : seeds) {
    if (region[seed] >= 0 || tried[seed]) continue;
    const int rid = static_cast<int>(out.plane.size());
    // Contacts found while growing name `rid`; a region rejected below gives its id to the
    // next one, so its contacts must go with it.
    const size_t contacts_before = contacts.size();
    PlaneFit f;
    f.n = nf.normal[seed];
    f.c = cells[seed].own.mean();
    f.d = f.n.dot(f.c);
    Moments acc = cells[seed].own;
    std::vector<uint32_t> members{seed};
    size_t last_fit = 1;
    region[seed] = rid;
    queue.assign(1, seed);
    for (size_t qi = 0; qi < queue.size(); ++qi) {
      const uint32_t ci = queue[qi];
      for (uint32_t k = g.nb_begin[ci]; k < g.nb_begin[ci + 1]; ++k) {
        const uint32_t nb = g.nb_cells[k];
        if (nb == ci) continue;
        if (region[nb] == rid) continue;
        if (region[nb] >= 0) {
          contacts.emplace_back(region[nb], rid);
          continue;
        }
        const VoxelCell& m = cells[nb];
        if (nf.curvature[nb] > s.max_curvature || std::abs(nf.normal[nb].dot(f.n)) < cos_angle) continue;
        if (std::abs(f.n.dot(m.own.mean()) - f.d) > s.distance_threshold) continue;
        region[nb] = rid;
        queue.push_back(nb);
        members.push_back(nb);
        acc.add(m.own);
        // Refit as the region doubles: its plane follows the surface, at a log cost.
        if (members.size() >= 2 * last_fit) {
          Eigen::Vector3d nn, cc;
          acc.fit(&nn, &cc);
          if (nn.dot(f.n) < 0) nn = -nn;
          f.n = nn, f.c = cc, f.d = nn.dot(cc);
          last_fit = members.size();
        }
      }
    }
    if (acc.n < s.min_inliers) {
      for (uint32_t m : members) {
        region[m] = -1;
        tried[m] = 1;
      }
      contacts.resize(contacts_before);
      continue;
    }
    out.plane.push_back(f);
    out.cells.push_back(std::move(members));
  }
  return out;
}

RegionGroups merge_coplanar_regions(const Regions& regions, size_t num_cells, const PlaneSegmentationSettings& s) {
  const size_t nr = regions.plane.size();
  std::vector<int> parent(nr);
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<std::pair<int, int>> contacts = regions.contacts;
  std::sort(contacts.begin(), contacts.end());
  contacts.erase(std::unique(contacts.begin(), contacts.end()), contacts.end());
  for (const auto& [a, b] : contacts) {
    const PlaneFit &A = regions.plane[a], &B = regions.plane[b];
    if (std::abs(A.n.dot(B.n)) < std::cos(kMergeGateShare * s.normal_angle)) continue;
    if (std::abs(A.n.dot(B.c) - A.d) > kMergeGateShare * s.distance_threshold ||
        std::abs(B.n.dot(A.c) - B.d) > kMergeGateShare * s.distance_threshold)
      continue;
    parent[find_root(parent, a)] = find_root(parent, b);
  }
  RegionGroups out;
  out.cells.resize(nr);
  out.group_of_cell.assign(num_cells, -1);
  for (size_t r = 0; r < nr; ++r) {
    auto& g = out.cells[find_root(parent, static_cast<int>(r))];
    g.insert(g.end(), regions.cells[r].begin(), regions.cells[r].end());
  }
  for (size_t r = 0; r < nr; ++r)
    for (uint32_t c : out.cells[r]) out.group_of_cell[c] = static_cast<int>(r);
  return out;
}

}  // namespace bimproj::segmentation

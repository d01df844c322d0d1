// SPDX-License-Identifier: Apache-2.0
// The stages of plane segmentation (perception/segmentation/), each on its own on small
// clouds built in code: what each stage must hand the next, independent of the whole pipeline
// (test_perception.cpp judges that on synthetic rooms).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>

#include "perception/segmentation/cluster_split.hpp"
#include "perception/segmentation/inlier_assignment.hpp"
#include "perception/segmentation/normal_field.hpp"
#include "perception/segmentation/plane_description.hpp"
#include "perception/segmentation/plane_fit.hpp"
#include "perception/segmentation/region_growing.hpp"
#include "perception/segmentation/sliver_filter.hpp"
#include "perception/segmentation/surface_labels.hpp"
#include "perception/segmentation/voxel_grid.hpp"
#include "perception/segmentation/wall_openings.hpp"

using namespace bimproj;
using namespace bimproj::segmentation;

namespace {

// Points on the parallelogram o + a*s + b*t, s, t in [0, 1), on a `step` grid in each direction,
// with Gaussian noise `sigma` along `n` (0: exact).
void patch(std::vector<float>* pts, const Eigen::Vector3d& o, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
           double step, double sigma = 0.0, uint32_t seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma > 0 ? sigma : 1.0);
  const Eigen::Vector3d n = a.cross(b).normalized();
  const int na = static_cast<int>(a.norm() / step), nb = static_cast<int>(b.norm() / step);
  for (int i = 0; i < na; ++i)
    for (int j = 0; j < nb; ++j) {
      Eigen::Vector3d p = o + a * ((i + 0.5) / na) + b * ((j + 0.5) / nb);
      if (sigma > 0) p += n * noise(rng);
      pts->insert(pts->end(), {float(p.x()), float(p.y()), float(p.z())});
    }
}

// The DetectedPlane of all of `pts[first, last)` (a plane given by its points).
DetectedPlane plane_of(const std::vector<float>& pts, uint32_t first, uint32_t last, const PlaneSegmentationSettings& s,
                       std::vector<uint32_t>* idx_out = nullptr) {
  std::vector<uint32_t> idx;
  for (uint32_t i = first; i < last; ++i) idx.push_back(i);
  const Eigen::Vector3d o = Eigen::Vector3d::Zero();
  double rms = 0;
  const PlaneFit f = lsq_fit(pts.data(), o, idx, &rms);
  DetectedPlane dp;
  EXPECT_TRUE(describe_plane(pts.data(), nullptr, o, Eigen::Vector3d(0, 2, 1.2), idx, f, rms, s, &dp));
  if (idx_out) *idx_out = idx;
  return dp;
}

}  // namespace

TEST(SegmentationVoxelGrid, GroupsPointsPerCellAboutTheFirstFinitePoint) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // Origin (first finite point) at (10, 10, 10); voxel 0.1: points 0 and 3 share a voxel, 2 is
  // the next voxel in x, 4 is far away; 1 is skipped.
  std::vector<float> pts = {10.0f, 10.0f,  10.0f,  nan,    0.0f,  0.0f,  10.15f, 10.0f,
                            10.0f, 10.05f, 10.05f, 10.05f, 11.0f, 11.0f, 11.0f};
  VoxelGrid g;
  ASSERT_FALSE(build_voxel_grid(pts.data(), 5, 0.1, &g));
  EXPECT_EQ(g.origin, Eigen::Vector3d(10, 10, 10));
  EXPECT_EQ(g.non_finite, 1u);
  ASSERT_EQ(g.cells.size(), 3u);
  ASSERT_EQ(g.order.size(), 4u);
  // Cells in order of first point, each cell's points contiguous in `order`, in input order.
  EXPECT_EQ(g.cells[0].count, 2u);
  EXPECT_EQ(g.order[g.cells[0].begin], 0u);
  EXPECT_EQ(g.order[g.cells[0].begin + 1], 3u);
  EXPECT_EQ(g.cells[1].count, 1u);
  EXPECT_EQ(g.order[g.cells[1].begin], 2u);
  EXPECT_EQ(g.cells[2].count, 1u);
  EXPECT_EQ(g.order[g.cells[2].begin], 4u);
  EXPECT_EQ(g.cells[0].own.n, 2.0);
  EXPECT_NEAR(g.cells[0].own.mean().x(), 0.025, 1e-6);  // origin-relative
  // Neighbourhoods: cells 0 and 1 are adjacent (each includes itself), cell 2 is alone.
  auto nbs = [&](size_t c) {
    return std::set<uint32_t>(g.nb_cells.begin() + g.nb_begin[c], g.nb_cells.begin() + g.nb_begin[c + 1]);
  };
  EXPECT_EQ(nbs(0), (std::set<uint32_t>{0, 1}));
  EXPECT_EQ(nbs(1), (std::set<uint32_t>{0, 1}));
  EXPECT_EQ(nbs(2), (std::set<uint32_t>{2}));
  EXPECT_NEAR(g.centroid().x(), (0.0 + 0.15 + 0.05 + 1.0) / 4, 1e-6);
}

TEST(SegmentationVoxelGrid, Errors) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<float> all_nan(9, nan);
  VoxelGrid g;
  EXPECT_EQ(build_voxel_grid(all_nan.data(), 3, 0.1, &g).status, BIMPROJ_E_NOT_FINITE);
  std::vector<float> far = {0, 0, 0, 2e5f, 0, 0};  // 2e6 voxels of 0.1 m: beyond the key's range
  EXPECT_EQ(build_voxel_grid(far.data(), 2, 0.1, &g).status, BIMPROJ_E_OUT_OF_RANGE);
}

TEST(SegmentationNormalField, NormalOfAPlanesVoxelsIsItsNormal) {
  std::vector<float> pts;
  const Eigen::Vector3d a(2, 0, 0.6), b(0, 2, 0);  // tilted 16.7 deg about y
  patch(&pts, {0, 0, 0}, a, b, 0.02, 0.002);
  const size_t n_plane = pts.size() / 3;
  pts.insert(pts.end(), {5.0f, 5.0f, 5.0f});  // alone: too few points for a normal
  VoxelGrid g;
  ASSERT_FALSE(build_voxel_grid(pts.data(), pts.size() / 3, 0.1, &g));
  const NormalField f = estimate_normal_field(g);
  ASSERT_EQ(f.normal.size(), g.cells.size());
  const Eigen::Vector3d n = a.cross(b).normalized();
  for (size_t c = 0; c + 1 < g.cells.size(); ++c) {
    EXPECT_GT(std::abs(f.normal[c].dot(n)), std::cos(2.0 * M_PI / 180)) << c;
    EXPECT_LT(f.curvature[c], 0.01) << c;
  }
  ASSERT_EQ(g.order[g.cells.back().begin], n_plane);
  EXPECT_EQ(f.normal.back(), Eigen::Vector3d::UnitZ());
  EXPECT_EQ(f.curvature.back(), 1.0);
}

TEST(SegmentationRegionGrowing, TwoPerpendicularPlanesAreTwoRegionsNotMerged) {
  std::vector<float> pts;
  patch(&pts, {0, 0, 0}, {3, 0, 0}, {0, 2, 0}, 0.03, 0.003, 1);  // floor
  const uint32_t n_floor = static_cast<uint32_t>(pts.size() / 3);
  patch(&pts, {0, 0, 0}, {3, 0, 0}, {0, 0, 2}, 0.03, 0.003, 2);  // wall on it
  VoxelGrid g;
  ASSERT_FALSE(build_voxel_grid(pts.data(), pts.size() / 3, 0.1, &g));
  PlaneSegmentationSettings s;
  const Regions r = grow_regions(g, estimate_normal_field(g), s);
  ASSERT_EQ(r.plane.size(), 2u);
  const RegionGroups groups = merge_coplanar_regions(r, g.cells.size(), s);
  int ngroups = 0;
  for (const auto& c : groups.cells) ngroups += !c.empty();
  EXPECT_EQ(ngroups, 2);
  // One region is the floor, the other the wall: each region's voxels hold (nearly) only the
  // points of one surface; the corner's voxels, blending both, are in neither.
  int floors = 0, walls = 0;
  for (size_t k = 0; k < 2; ++k) {
    size_t on_floor = 0, total = 0;
    for (uint32_t c : r.cells[k])
      for (uint32_t j = g.cells[c].begin; j < g.cells[c].begin + g.cells[c].count; ++j, ++total)
        on_floor += g.order[j] < n_floor;
    ASSERT_GT(total, 1000u);
    if (on_floor > 0.99 * total) {
      ++floors;
      EXPECT_GT(std::abs(r.plane[k].n.z()), 0.99);
    } else if (on_floor < 0.01 * total) {
      ++walls;
      EXPECT_GT(std::abs(r.plane[k].n.y()), 0.99);
    }
    // The voxels of a region are its group's.
    EXPECT_GE(groups.group_of_cell[r.cells[k][0]], 0);
  }
  EXPECT_EQ(floors, 1);
  EXPECT_EQ(walls, 1);
}

TEST(SegmentationRegionGrowing, MergesTouchingCoplanarRegionsOnly) {
  PlaneSegmentationSettings s;
  Regions r;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ(), y = Eigen::Vector3d::UnitY();
  r.plane = {{z, {0, 0, 0}, 0.0}, {z, {1, 0, 0.01}, 0.01}, {y, {0, 0, 0}, 0.0}, {z, {5, 0, 0}, 0.0}};
  r.cells = {{0, 1}, {2}, {3}, {4}};
  // 1 touches 0 (coplanar: merged), 2 touches 0 (perpendicular: kept apart), 3 touches nobody.
  r.contacts = {{0, 1}, {0, 1}, {0, 2}};
  const RegionGroups g = merge_coplanar_regions(r, 5, s);
  EXPECT_EQ(g.group_of_cell[0], g.group_of_cell[2]);
  EXPECT_EQ(g.group_of_cell[1], g.group_of_cell[2]);
  EXPECT_NE(g.group_of_cell[3], g.group_of_cell[0]);
  EXPECT_NE(g.group_of_cell[4], g.group_of_cell[0]);
  EXPECT_EQ(g.cells[g.group_of_cell[0]].size(), 3u);
  int ngroups = 0;
  for (const auto& c : g.cells) ngroups += !c.empty();
  EXPECT_EQ(ngroups, 3);
}

TEST(SegmentationPlaneFit, RansacIgnoresVoxelsOffThePlane) {
  std::vector<float> pts;
  patch(&pts, {0, 0, 0}, {2, 0, 0}, {0, 2, 0}, 0.02, 0.002);  // z = 0
  patch(&pts, {0, 0, 0.3}, {0.4, 0, 0}, {0, 0.4, 0}, 0.02);   // a lid 0.3 m above one corner
  VoxelGrid g;
  ASSERT_FALSE(build_voxel_grid(pts.data(), pts.size() / 3, 0.1, &g));
  RegionGroups groups;  // every voxel in one group
  groups.cells.resize(1);
  for (uint32_t c = 0; c < g.cells.size(); ++c) groups.cells[0].push_back(c);
  groups.group_of_cell.assign(g.cells.size(), 0);
  PlaneSegmentationSettings s;
  const GroupPlanes fit = fit_group_planes(g, groups, s);
  ASSERT_EQ(fit.ids, std::vector<int>{0});
  EXPECT_GT(std::abs(fit.plane[0].n.z()), 0.9999);
  const double z0 = -g.origin.z();  // z = 0 in origin-relative coordinates
  EXPECT_NEAR(fit.plane[0].n.dot(Eigen::Vector3d(0, 0, z0)) - fit.plane[0].d, 0.0, 0.002);
  // Least squares over everything is pulled towards the lid.
  std::vector<uint32_t> all(pts.size() / 3);
  for (uint32_t i = 0; i < all.size(); ++i) all[i] = i;
  const PlaneFit lsq = lsq_fit(pts.data(), g.origin, all, nullptr);
  EXPECT_GT(std::abs(lsq.n.dot(Eigen::Vector3d(0, 0, z0)) - lsq.d), 0.005);
}

TEST(SegmentationInlierAssignment, EachPointGoesToTheNearestPlaneOfItsNeighbourhood) {
  // Voxels of 0.2 m: {0, 1, 2} at the origin, {3} two voxels up, {4} beside the first.
  std::vector<float> pts = {0.0f,  0.0f,  0.0f, 0.02f, 0.0f,  0.01f, 0.03f, 0.0f,
                            0.08f, 0.04f, 0.0f, 0.5f,  0.25f, 0.0f,  0.0f};
  VoxelGrid g;
  ASSERT_FALSE(build_voxel_grid(pts.data(), 5, 0.2, &g));
  ASSERT_EQ(g.cells.size(), 3u);
  // Two parallel planes 0.1 m apart: group 0 at z = 0 owns the first voxel, group 1 at z = 0.1
  // the third; the second voxel is in no group and has none beside it.
  RegionGroups groups;
  groups.cells = {{0}, {2}};
  groups.group_of_cell = {0, -1, 1};
  GroupPlanes planes;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  planes.plane = {{z, {0, 0, 0}, 0.0}, {z, {0, 0, 0.1}, 0.1}};
  planes.ids = {0, 1};
  const auto in = assign_inliers(pts.data(), g, groups, planes, 0.06);
  ASSERT_EQ(in.size(), 2u);
  // Point 2 (z = 0.08) is 0.08 from group 0 and 0.02 from group 1; point 4, in group 1's voxel,
  // lies on group 0's plane; point 3 (z = 0.5) is nobody's.
  EXPECT_EQ(in[0], (std::vector<uint32_t>{0, 1, 4}));
  EXPECT_EQ(in[1], (std::vector<uint32_t>{2}));
}

TEST(SegmentationClusterSplit, CoplanarPatchesApartAreTwoClusters) {
  std::vector<float> pts;
  patch(&pts, {0, 0, 0}, {1, 0, 0}, {0, 0, 2}, 0.05);  // wall piece x in [0, 1]
  const size_t first = pts.size() / 3;
  patch(&pts, {2, 0, 0}, {1, 0, 0}, {0, 0, 2}, 0.05);  // and x in [2, 3], a door's width apart
  std::vector<uint32_t> idx(pts.size() / 3);
  for (uint32_t i = 0; i < idx.size(); ++i) idx[i] = i;
  const Eigen::Vector3d o = Eigen::Vector3d::Zero();
  const PlaneFit f = lsq_fit(pts.data(), o, idx, nullptr);
  Eigen::Vector3d u, v;
  in_plane_axes(f.n, 0.1745, &u, &v);
  EXPECT_NEAR(std::abs(u.x()), 1.0, 1e-9);
  EXPECT_NEAR(v.z(), 1.0, 1e-9);
  const auto parts = split_clusters(pts.data(), o, idx, f, u, v, 0.2);
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0].size(), first);
  EXPECT_EQ(parts[1].size(), idx.size() - first);
  EXPECT_EQ(split_clusters(pts.data(), o, idx, f, u, v, 1.5).size(), 1u);
}

TEST(SegmentationPlaneDescription, WallPatchFacesTheCloudAndHasItsArea) {
  std::vector<float> pts;
  patch(&pts, {0, 0, 0}, {2, 0, 0}, {0, 0, 1}, 0.02);  // 2 m x 1 m at y = 0
  PlaneSegmentationSettings s;
  const DetectedPlane dp = plane_of(pts, 0, static_cast<uint32_t>(pts.size() / 3), s);
  EXPECT_EQ(dp.orientation, kPlaneVertical);
  EXPECT_GT(dp.normal.y(), 0.999);  // towards the centre given, at y = 2
  EXPECT_NEAR(dp.area, 2.0, 0.1);   // the hull of the points, a half step inside the patch
  EXPECT_NEAR(dp.offset, 0.0, 1e-6);
  EXPECT_EQ(dp.num_inliers, pts.size() / 3);
  EXPECT_NEAR(dp.axis_v.z(), 1.0, 1e-9);
  // Support: one point per occupied 0.2 m cell (about 10 x 5 of them), each on the plane.
  EXPECT_GE(dp.support.size(), 50u);
  EXPECT_LE(dp.support.size(), 66u);
  for (const auto& q : dp.support) EXPECT_NEAR(dp.normal.dot(q) - dp.offset, 0.0, 1e-6);
  // Too small for min_area.
  s.min_area = 3.0;
  std::vector<uint32_t> idx(pts.size() / 3);
  for (uint32_t i = 0; i < idx.size(); ++i) idx[i] = i;
  DetectedPlane small;
  EXPECT_FALSE(describe_plane(pts.data(), nullptr, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 2, 0), idx,
                              lsq_fit(pts.data(), Eigen::Vector3d::Zero(), idx, nullptr), 0.0, s, &small));
}

TEST(SegmentationSliverFilter, DropsATiltedStripTwoPlanesExplainAndKeepsARealSmallFace) {
  PlaneSegmentationSettings s;
  std::vector<float> pts;
  patch(&pts, {0, 0, 0}, {4, 0, 0}, {0, 0, 2.5}, 0.05);  // wall y = 0
  const uint32_t wall_end = static_cast<uint32_t>(pts.size() / 3);
  patch(&pts, {0, 0, 0}, {4, 0, 0}, {0, 3, 0}, 0.05);  // floor z = 0
  const uint32_t floor_end = static_cast<uint32_t>(pts.size() / 3);
  // The sliver: a strip along the wall / floor corner, tilted 45 deg, 4 cm wide.
  patch(&pts, {0, 0, 0.04}, {4, 0, 0}, {0, 0.04, -0.04}, 0.01);
  const uint32_t sliver_end = static_cast<uint32_t>(pts.size() / 3);
  // A real face: a 1 m x 0.6 m box side standing on the floor, away from the wall.
  patch(&pts, {1, 1.5, 0}, {1, 0, 0}, {0, 0, 0.6}, 0.02);
  const uint32_t face_end = static_cast<uint32_t>(pts.size() / 3);
  s.min_area = 0.1;
  PlaneSet in;
  const std::pair<uint32_t, uint32_t> spans[4] = {
      {0, wall_end}, {wall_end, floor_end}, {floor_end, sliver_end}, {sliver_end, face_end}};
  for (const auto& [a, b] : spans) {
    std::vector<uint32_t> idx;
    in.planes.push_back(plane_of(pts, a, b, s, &idx));
    in.inliers.push_back(idx);
  }
  ASSERT_GT(in.planes[0].num_inliers, in.planes[2].num_inliers);
  ASSERT_GT(in.planes[1].num_inliers, in.planes[2].num_inliers);
  const auto rank = rank_largest_first(in.planes, 500);
  ASSERT_EQ(rank.size(), 4u);
  EXPECT_EQ(rank[0], 1u);  // floor: most points
  PlaneSet out;
  EXPECT_EQ(drop_corner_slivers(pts.data(), rank, &in, s, &out), 1u);
  ASSERT_EQ(out.planes.size(), 3u);
  for (const auto& p : out.planes) EXPECT_GT(std::max(std::abs(p.normal.y()), std::abs(p.normal.z())), 0.999);
  EXPECT_EQ(out.inliers.size(), 3u);
  // The cap keeps the largest.
  EXPECT_EQ(rank_largest_first(out.planes, 2).size(), 2u);
}

TEST(SegmentationSurfaceLabels, LowestUpFacingIsFloorHighestDownFacingIsCeiling) {
  auto plane = [](int orientation, double nz, double z) {
    DetectedPlane p;
    p.orientation = orientation;
    p.normal = orientation == kPlaneVertical ? Eigen::Vector3d::UnitX() : Eigen::Vector3d(0, 0, nz);
    p.centroid = Eigen::Vector3d(0, 0, z);
    return p;
  };
  std::vector<DetectedPlane> p = {plane(kPlaneHorizontal, 1, 0.75), plane(kPlaneHorizontal, 1, 0.02),
                                  plane(kPlaneHorizontal, 1, 0.2),  plane(kPlaneHorizontal, -1, 2.8),
                                  plane(kPlaneHorizontal, -1, 2.0), plane(kPlaneVertical, 0, 1.4),
                                  plane(kPlaneOther, 0.5, 1.0)};
  p[6].normal = Eigen::Vector3d(0, 0.8, 0.6);
  EXPECT_DOUBLE_EQ(label_surfaces(&p, 0.3), 0.02);
  EXPECT_EQ(p[0].label, BIMPROJ_LABEL_OTHER);  // a table
  EXPECT_EQ(p[1].label, BIMPROJ_LABEL_FLOOR);
  EXPECT_EQ(p[2].label, BIMPROJ_LABEL_FLOOR);  // within floor_band of the lowest
  EXPECT_EQ(p[3].label, BIMPROJ_LABEL_CEILING);
  EXPECT_EQ(p[4].label, BIMPROJ_LABEL_OTHER);  // a shelf's underside
  EXPECT_EQ(p[5].label, BIMPROJ_LABEL_WALL);
  EXPECT_EQ(p[6].label, BIMPROJ_LABEL_OTHER);
  std::vector<DetectedPlane> walls = {plane(kPlaneVertical, 0, 1)};
  EXPECT_TRUE(std::isinf(label_surfaces(&walls, 0.3)));
}

TEST(SegmentationWallOpenings, DoorAtTheFloorWindowAboveTheSill) {
  // A 6 m x 2.6 m wall at y = 0 on a 2 cm grid, minus a 0.9 x 2.1 m door from the floor at
  // x = 1 and a 1.2 x 1.1 m window with a 0.9 m sill at x = 3.5.
  std::vector<float> pts;
  for (double x = 0.01; x < 6.0; x += 0.02)
    for (double z = 0.01; z < 2.6; z += 0.02) {
      if (x > 1.0 && x < 1.9 && z < 2.1) continue;
      if (x > 3.5 && x < 4.7 && z > 0.9 && z < 2.0) continue;
      pts.insert(pts.end(), {float(x), 0.0f, float(z)});
    }
  PlaneSegmentationSettings s;
  DetectedPlane wall = plane_of(pts, 0, static_cast<uint32_t>(pts.size() / 3), s);
  std::vector<uint32_t> idx(pts.size() / 3);
  for (uint32_t i = 0; i < idx.size(); ++i) idx[i] = i;
  classify_openings(pts.data(), idx, 0.0, s, &wall);
  EXPECT_EQ(wall.opening_mask, opening_bit(kOpeningDoor) | opening_bit(kOpeningWindow));
  ASSERT_EQ(wall.openings.size(), 2u);
  for (const auto& o : wall.openings) {
    if (o.type == kOpeningDoor) {
      EXPECT_NEAR(o.width, 0.9, 0.2);
      EXPECT_NEAR(o.height, 2.1, 0.2);
      EXPECT_LT(o.sill, 0.2);
    } else {
      EXPECT_NEAR(o.width, 1.2, 0.2);
      EXPECT_NEAR(o.height, 1.1, 0.2);
      EXPECT_NEAR(o.sill, 0.9, 0.15);
    }
  }
  // A solid wall has none.
  std::vector<float> solid;
  patch(&solid, {0, 0, 0}, {6, 0, 0}, {0, 0, 2.6}, 0.02);
  DetectedPlane w2 = plane_of(solid, 0, static_cast<uint32_t>(solid.size() / 3), s);
  std::vector<uint32_t> all(solid.size() / 3);
  for (uint32_t i = 0; i < all.size(); ++i) all[i] = i;
  classify_openings(solid.data(), all, 0.0, s, &w2);
  EXPECT_EQ(w2.opening_mask, 0u);
  EXPECT_TRUE(w2.openings.empty());
}

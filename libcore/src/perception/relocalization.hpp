// SPDX-License-Identifier: Apache-2.0
// Re-localisation at the stand (DESIGN.md §4.5, paper §3.2.2): T_bim_base from a static scan
// registered point-to-plane to the site map's surfaces, coarse to fine, with a Geman-McClure
// kernel, then checked (inliers, RMS, degeneracy) before anything may be projected from it.
//
// Three stages, each its own unit:
//   SurfaceIndex      — built once per site map: a sparse voxel grid whose cells list the
//                       surfaces whose polygon lies within the widest gate of the cell
//   register_scan     — Gauss-Newton over levels (voxel size, gate and kernel scale shrink)
//   check_registration — inlier ratio, RMS, scaled Hessian eigenvalues, covariance,
//                       per-surface residuals, the verdict
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/error.hpp"
#include "perception/settings_table.hpp"
#include "perception/voxel_hash.hpp"
#include "sitemap/site_map.hpp"

namespace bimproj {

struct RelocalizationSettings {
  // Index (applied by SurfaceIndex::build)
  double cell = 0.25;     ///< index voxel edge [m]
  double max_gate = 0.6;  ///< widest correspondence gate the index serves [m]
  // Registration levels, coarse to fine (geometric steps between the two ends)
  double levels = 3;
  double voxel_coarse = 0.3, voxel_fine = 0.07;      ///< downsampling voxel [m]
  double gate_coarse = 0.6, gate_fine = 0.06;        ///< |point-to-plane| correspondence gate [m]
  double kernel_coarse = 0.15, kernel_fine = 0.015;  ///< Geman-McClure scale [m]
  double polish_min_scale = 0.02;                    ///< smallest Tukey scale of the final polish [m]
  double polish_points = 10000;                      ///< raw points (strided) the polish runs on, at least ...
  double polish_share = 0.2;                         ///< ... or this share of the scan when that is more
  double iterations = 12;                            ///< Gauss-Newton steps per level at most
  double convergence = 5e-5;                         ///< step below this (m and rad) ends a level
  double min_range = 0.5, max_range = 40.0;          ///< points outside are skipped [m]
  // The LiDAR's origin in the base frame: a surface is seen only from its normal side (site-map
  // normals point out of the element, into free space), so a point on a wall's room face never
  // pairs with the wall's other face. A candidate with (sensor - q) . n below -visibility_margin
  // is not a correspondence.
  double sensor_x = 0, sensor_y = 0, sensor_z = 0;  ///< [m]
  double visibility_margin = 0.1;                   ///< [m]
  double max_points = 60000;                        ///< at the fine level; beyond it the voxel grows
  // Checks
  double inlier_distance = 0.045;  ///< |residual| of an inlier at the end [m]
  double min_inlier_ratio = 0.4;
  double max_rms = 0.03;               ///< RMS of inliers [m]
  double min_points = 200;             ///< points used and inliers, at least
  double min_constraint = 0.02;        ///< smallest scaled Hessian eigenvalue per inlier
  double max_prior_translation = 1.0;  ///< estimate farther from the prior = poor fit [m]
  double max_prior_rotation = 0.35;    ///< [rad]
  double surface_gate = 0.15;          ///< points within this of a surface count in its report [m]
  double deviation = 0.02;             ///< |mean residual| above this flags the surface [m]
  double deviation_min_points = 30;
  double prior_sigma =
      0.02;  ///< 1 sigma of the prior's position (the alignment's) [m]: decides between explanations within 3 sigma

  std::vector<SettingEntry> table();
};

/// Sparse voxel grid of candidate surfaces (bim frame, relative to an origin so that
/// georeferenced models keep their precision).
class SurfaceIndex {
 public:
  struct IndexPlane {
    Eigen::Vector3d normal;  ///< unit
    double offset;           ///< n . (p - origin) = offset, p in bim
  };
  Error build(const SiteMap& site, double cell, double max_gate);
  bool empty() const { return planes_.empty(); }
  const Eigen::Vector3d& origin() const { return origin_; }
  /// The last cell a caller looked up: consecutive scan points mostly share a cell, and the
  /// hash probe is the costliest part of a look-up.
  struct LookupCache {
    uint64_t key = ~uint64_t(0);  // never a voxel_key
    const uint32_t* begin = nullptr;
    const uint32_t* end = nullptr;
  };
  /// Candidates of the cell holding `p` (relative to origin): [begin, end) into candidates().
  void lookup(const Eigen::Vector3d& p, const uint32_t** begin, const uint32_t** end,
              LookupCache* cache = nullptr) const;
  const std::vector<IndexPlane>& planes() const { return planes_; }
  /// Candidate entries carry this bit when their cell touches the polygon's boundary (an
  /// outer edge or a hole: a door, a window): only there is the exact extent tested.
  static constexpr uint32_t kEdge = 0x80000000u;
  /// Whether q (relative bim) projects into plane i's polygon, holes excluded, or within
  /// `slack` of its boundary [m].
  bool within_extent(size_t i, const Eigen::Vector3d& q, double slack) const;
  /// Index into the site map's surfaces of local plane i.
  size_t surface_of(size_t i) const { return surface_index_[i]; }
  /// Element (distinct GUID) number of local plane i: a wall's faces share one.
  uint32_t element_of(size_t i) const { return element_[i]; }
  size_t cells() const { return hash_.size(); }

 private:
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double inv_cell_ = 4.0;
  VoxelHash hash_;                    // cell key -> cell number
  std::vector<uint32_t> cell_begin_;  // CSR offsets per cell number (+1 at the end)
  std::vector<uint32_t> candidates_;
  std::vector<IndexPlane> planes_;
  struct Region {  // the polygon in its plane's 2-D basis, for within_extent
    Eigen::Vector3d o, u, v;
    std::vector<Eigen::Vector2d> pts;
    std::vector<uint32_t> ring_start;
  };
  std::vector<Region> regions_;
  std::vector<size_t> surface_index_;
  std::vector<uint32_t> element_;
};

enum RelocOutcome { kRelocOk = 0, kRelocDegenerate = 1, kRelocPoorFit = 2, kRelocNoData = 3 };

struct SurfaceResidual {
  size_t surface_index = 0;  ///< into the site map
  size_t local = 0;          ///< into SurfaceIndex::planes()
  size_t points = 0;
  double mean = 0, rms = 0;  ///< [m]
  bool flagged = false;
};

struct DegenerateDirection {
  Eigen::Vector3d direction;  ///< unit, bim
  int kind = 0;               ///< 0 translation along, 1 rotation about
};

struct RelocalizationResult {
  int outcome = kRelocNoData;
  std::string reason;
  bool has_estimate = false;
  Eigen::Isometry3d T_bim_base = Eigen::Isometry3d::Identity();
  Eigen::Matrix<double, 6, 6> covariance =
      Eigen::Matrix<double, 6, 6>::Zero();  ///< (x y z rx ry rz), about the base origin
  Eigen::Matrix<double, 6, 1> eigenvalues = Eigen::Matrix<double, 6, 1>::Zero();
  std::vector<DegenerateDirection> degenerate;
  std::vector<SurfaceResidual> surfaces;
  size_t points_in = 0, points_used = 0, inliers = 0, iterations = 0;
  double inlier_ratio = 0, rms = 0, time_s = 0;
  double prior_translation = 0, prior_rotation = 0;
  bool converged = false;
  bool ambiguous = false;  ///< two poses explain the scan with different surfaces off; the prior cannot tell
  std::string ambiguity;   ///< which surfaces, by how much
};

/// Registers `n` base-frame points (xyz floats; non-finite skipped) from `T_bim_base_prior`.
Error relocalize(const SurfaceIndex& index, const float* points_base, size_t n,
                 const Eigen::Isometry3d& T_bim_base_prior, const RelocalizationSettings& s, RelocalizationResult* out);

}  // namespace bimproj

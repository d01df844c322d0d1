// SPDX-License-Identifier: Apache-2.0
// Semantic plane-based BIM-SLAM alignment (DESIGN.md §4.3, paper §3.2.1 eqs. 3-5):
// T_bim_map from map planes and the site map's surfaces with no initial guess.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/error.hpp"
#include "perception/plane_segmentation.hpp"
#include "perception/settings_table.hpp"
#include "sitemap/site_map.hpp"

namespace bimproj {

struct AlignmentSettings {
  double min_cos = 0.98;               ///< eq. 4 gate on cos(theta) between normals
  double max_distance = 0.2;           ///< point-to-plane gate (map centroid to BIM plane) [m]
  double lambda = 0.6;                 ///< eq. 5 weight of semantic agreement
  double min_pair_angle = 0.5236;      ///< pairs of walls closer to parallel than this give no hypothesis [rad]
  double extent_tolerance = 0.5;       ///< BIM extents are grown by this before overlap tests [m]
  double min_overlap = 0.5;            ///< share of a map plane's extent that must lie on its BIM surface
  double max_pair_planes = 12;         ///< hypotheses come from pairs of the largest this-many walls
  double max_hypotheses = 24;          ///< distinct hypotheses carried to full scoring and refinement
  double ambiguity_margin = 1.0;       ///< best - runner-up score below this = ambiguous
  double min_score = 3.0;              ///< best score below this = refused
  double min_match_ratio = 0.6;        ///< matched walls / detected walls below this = refused (verify = 0 only)
  double distinct_yaw = 0.0873;        ///< hypotheses closer than this in yaw [rad] ...
  double distinct_translation = 0.5;   ///< ... and translation [m] are the same solution
  double refine_iterations = 10;       ///< Gauss-Newton iterations of the final least squares
  double refine_robust_scale = 0.02;   ///< Cauchy scale of the last refinement round [m]; 0 = plain least squares
  double vertical_tolerance = 0.1745;  ///< BIM surface within this of vertical/horizontal [rad]
  double door_floor_tolerance = 0.2;   ///< a BIM hole starting this close to the wall bottom is a door [m]
  // Verification (decides; S stays the reported score): every hypothesis is checked by where
  // the map's observed plane area lands in the BIM: on a surface of compatible normal (support)
  // or not (contradiction: free space, behind a wall, in a door or window opening).
  double verify = 1;                  ///< 1 = decide on verified evidence; 0 = on S and its margin alone (the paper)
  double verify_distance = 0.06;      ///< a sample supports a BIM surface within this of its plane [m]
  double verify_edge = 0.1;           ///< ... and within this of its polygon; holes are not surface [m]
  double verify_cell = 0.2;           ///< sample grid over the hull of planes without support samples [m]
  double verify_max_samples = 1500;   ///< per plane; beyond it samples are strided (weights kept)
  double verify_angle = 0.0524;       ///< BIM surface normal within this of the aligned map normal [rad]
  double verify_coarse_samples = 64;  ///< per plane in the first pass over every hypothesis
  double verify_full = 6;             ///< hypotheses (best by the coarse pass) verified with every sample
  double semantic_area = 1.5;         ///< contradiction of a hand-given wall whose opening mask disagrees [m^2]
  double min_support = 0.75;    ///< verified share of the observed area below this = refused (replaces min_match_ratio)
  double ambiguity_area = 0.5;  ///< runner-up must be contradicted by this much more area than the best [m^2]
  double ambiguity_ratio = 0.005;  ///< ... and by at least this share of the observed area
  // Work-zone prior (AlignmentZone): when the robot's floor counts as a region's floor.
  double zone_floor_tolerance = 0.5;  ///< map floor under the robot within this of the region's floor_z [m]
  double zone_max_base_height = 2.5;  ///< no floor plane under the robot: base at most this above floor_z [m]

  std::vector<SettingEntry> table();
};

/// One region of a work zone or hint: a simple polygon in bim xy on one floor.
struct ZoneRegion {
  double floor_z = 0;                    ///< [m, bim]
  bool any_floor = false;                ///< floor_z not given: any height
  std::vector<Eigen::Vector2d> polygon;  ///< >= 3 vertices, either orientation
};

/// The prior on where the robot is (DESIGN.md §4.3 "Work zone"): hypotheses whose robot
/// position is outside it are discarded before the best and runner-up are chosen.
struct AlignmentZone {
  std::vector<ZoneRegion> work;  ///< the plan's work zone; empty = the whole site
  std::vector<ZoneRegion> hint;  ///< an operator's hint; empty = none
  bool has_yaw = false;          ///< heading hint: robot yaw in bim within yaw_tolerance of yaw
  double yaw = 0, yaw_tolerance = 0;
  bool has_robot = false;  ///< the robot at the attempt, map frame
  Eigen::Vector3d robot_map = Eigen::Vector3d::Zero();
  double robot_yaw_map = 0;
  bool active() const { return !work.empty() || !hint.empty() || has_yaw; }
};

enum AlignmentOutcome { kAligned = 0, kAmbiguous = 1, kRefusedLowScore = 2, kInsufficient = 3 };

struct PlaneMatch {
  size_t plane_index = 0;    ///< into the map planes
  size_t surface_index = 0;  ///< into the site map's surfaces
  double distance = 0;       ///< |point-to-plane| of the map centroid after alignment [m]
  double angle = 0;          ///< normal error [rad]
  bool semantic = false;     ///< labels/openings agree
};

struct AlignmentHypothesis {
  bool valid = false;
  Eigen::Isometry3d T_bim_map = Eigen::Isometry3d::Identity();
  double score = 0;
  size_t n_geom = 0, n_sem = 0;
  double support = 0, conflict = 0;  ///< observed map area on / off the BIM surfaces [m^2] (verify = 1)
};

/// Table-1 metrics over the matched pairs.
struct AlignmentMetrics {
  size_t detected = 0, matched = 0;
  double ratio = 0;
  double dist_mean = 0, dist_rmse = 0, dist_max = 0;        ///< [m]
  double normal_mean = 0, normal_rmse = 0, normal_max = 0;  ///< [rad]
};

struct AlignmentResult {
  int outcome = kInsufficient;
  std::string reason;
  AlignmentHypothesis best, second;
  /// On kAmbiguous only: best, runner-up and every further distinct hypothesis the evidence does
  /// not rule out either (verified like the best, contradicted by less than the ambiguity rule's
  /// margin more than it; verify = 0: S within ambiguity_margin), best first, at most
  /// kMaxContenders. What active disambiguation has to tell apart.
  std::vector<AlignmentHypothesis> contenders;
  static constexpr size_t kMaxContenders = 4;
  std::vector<PlaneMatch> matches;  ///< of the best hypothesis
  AlignmentMetrics metrics;
  double observed_area = 0;   ///< map wall/floor/ceiling area the verification weighed [m^2]
  size_t hypotheses = 0;      ///< pair hypotheses generated
  size_t zone_discarded = 0;  ///< hypotheses discarded by the zone / hint (distinct poses and heights)
};

/// `zone` may be null (or inactive): the whole site is searched, as the paper does. An active
/// zone without has_robot is an error (a configured prior is never silently off).
Error align_planes(const std::vector<DetectedPlane>& planes, const SiteMap& site, const AlignmentSettings& s,
                   AlignmentResult* out, const AlignmentZone* zone = nullptr);

}  // namespace bimproj

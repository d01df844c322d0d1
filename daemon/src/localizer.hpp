// SPDX-License-Identifier: Apache-2.0
// The seam between the service loop and libcore perception (DESIGN.md §4.1-4.3, §4.5).
//
// The loop owns time, messages and the state machine; a Localizer owns the algorithms:
// the local map built from scans + odometry, plane segmentation, BIM-SLAM alignment and
// re-localisation on a static scan. The daemon calls it only with validated inputs
// (finite points, rigid poses, a site map that passed libcore's checks).
//
// make_localizer() returns PerceptionLocalizer (perception_localizer.hpp), which runs
// libbimproj's local map, plane segmentation and alignment through the C API.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bimproj/bimproj.h"

namespace bimprojd {

struct Config;

/// Verdict of one alignment attempt: ::bimproj_alignment_outcome, plus kAlignFailed of the daemon's
/// own; values equal alignment_t.OUTCOME_* (static_asserts in publisher.cpp).
enum AlignOutcome : int8_t {
  kAlignOk = BIMPROJ_ALIGN_OK,                      ///< T_bim_map is trustworthy
  kAlignAmbiguous = BIMPROJ_ALIGN_AMBIGUOUS,        ///< runner-up within the ambiguity margin (symmetric room)
  kAlignRefused = BIMPROJ_ALIGN_REFUSED,            ///< score or matched-wall ratio too low (another building?)
  kAlignInsufficient = BIMPROJ_ALIGN_INSUFFICIENT,  ///< too little map to try (empty map, one wall, no floor ...)
  kAlignFailed = 4,                                 ///< could not run (no site map, a library error): see message
};
static_assert(kAlignFailed > kAlignInsufficient, "kAlignFailed must not take a bimproj_alignment_outcome value");
const char* align_outcome_name(int outcome);

/// One plane of the local map, map frame [m].
struct MapPlane {
  struct Opening {
    int type = 0;                                                 ///< ::bimproj_opening
    double corner_min[3] = {0, 0, 0}, corner_max[3] = {0, 0, 0};  ///< box, map [m]
    double width = 0, height = 0, sill = 0;                       ///< [m]
  };
  double centroid[3] = {0, 0, 0};
  double normal[3] = {0, 0, 1};  ///< unit, facing the sensor side
  double offset = 0;             ///< normal . p = offset [m]
  int orientation = 0;           ///< ::bimproj_plane_orientation
  int label = 0;                 ///< ::bimproj_label (WALL, FLOOR, CEILING, OTHER)
  uint64_t num_inliers = 0;
  double rms = 0;             ///< fit RMS [m]
  double area = 0;            ///< extent area [m^2]
  uint32_t opening_mask = 0;  ///< bits (1 << ::bimproj_opening)
  std::vector<double> hull;   ///< extent polygon, 3 per vertex, CCW about the normal
  std::vector<Opening> openings;
};

/// A matched (map plane, site-map surface) pair of the best hypothesis.
struct PlaneMatch {
  uint32_t plane_index = 0;    ///< into AlignmentResult::planes
  uint32_t surface_index = 0;  ///< into the site map's surfaces (site_map_t.surfaces)
  std::string surface_guid;
  int surface_label = 0;  ///< ::bimproj_label of the surface
  double distance = 0;    ///< aligned map centroid to the BIM plane [m]
  double angle = 0;       ///< normal error [rad]
  bool semantic = false;  ///< labels / openings agree
};

/// Whether the map covers enough of the site to try aligning unasked (DESIGN.md §4.3):
/// at least align.auto_min_walls wall planes of align.auto_min_wall_area_m2 each, two of
/// them non-parallel (>= 30 deg apart), a floor, and (when align.min_wall_fill > 0) walls
/// filled at least that densely. The fill is reported either way; libcore's aligner itself
/// refuses to claim a pose the openings it saw cannot tell from its mirror image.
struct Coverage {
  bool ready = false;
  int walls = 0;       ///< wall planes large enough
  int directions = 0;  ///< 0, 1, or 2 = at least one non-parallel pair among them
  bool floor = false;
  double wall_fill = 0;    ///< occupied voxel area / extent area over those walls [0, 1]
  double wall_area = 0;    ///< extent area of those walls [m^2]
  double max_angle = 0;    ///< widest angle between two of their normals, 0..pi/2 [rad]
  int64_t map_points = 0;  ///< voxels in the local map when checked
  std::string why;         ///< what is missing, "" when ready
};

/// The non-parallel pair the coverage rule wants: the aligner's min_pair_angle (30 deg).
constexpr double kCoverageMinPairAngle = 0.5236;

/// One hypothesis of T_bim_map an attempt left standing.
struct AlignHypothesis {
  double T_bim_map[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  double score = 0;  ///< S
};

struct AlignmentResult {
  bool ok = false;             ///< a trustworthy, unambiguous alignment (outcome kAlignOk)
  int outcome = kAlignFailed;  ///< AlignOutcome
  std::string message;         ///< why not ok ("" when ok)
  bool has_best = false;       ///< a best hypothesis exists (whatever the verdict)
  double T_bim_map[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};  ///< best hypothesis
  double score = 0;  ///< S = N_geom + lambda N_sem of the best hypothesis
  int32_t n_geom = 0, n_sem = 0;
  bool has_runner_up = false;
  double T_bim_map_runner_up[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  double runner_up = 0;    ///< S of the second best (near-tie = ambiguous)
  int32_t hypotheses = 0;  ///< wall-pair hypotheses generated
  // Table 1 of the paper over the matched pairs.
  int32_t planes_detected = 0;  ///< walls + floors + ceilings in the map
  int32_t planes_matched = 0;
  double matched_ratio = 0;
  double distance_mean = 0, distance_rmse = 0, distance_max = 0;  ///< [m]
  double normal_mean = 0, normal_rmse = 0, normal_max = 0;        ///< [rad]
  std::vector<MapPlane> planes;                                   ///< every segmented plane, map frame
  std::vector<PlaneMatch> matches;
  int64_t map_points = 0;             ///< voxels in the local map when segmented
  double segment_s = 0, align_s = 0;  ///< compute time of segmentation and alignment [s]
  Coverage coverage;                  ///< the coverage rule on the map this attempt ran on
  int32_t zone_discarded = 0;         ///< hypotheses discarded by the zone / hint
  /// Ambiguous only: best, runner-up and any further hypothesis the evidence leaves standing
  /// (libcore's ranks 0..3), what active disambiguation tells apart (disambiguate.hpp).
  std::vector<AlignHypothesis> contenders;
};

/// Several sweeps collected by the loop while the robot stood still at a goal.
struct StaticScan {
  std::vector<float> points_lidar;       ///< xyz-interleaved, all sweeps, lidar frame [m]
  std::vector<size_t> sweep_start;       ///< index (in points) of each sweep's first point
  std::vector<int64_t> sweep_utime;      ///< [us]
  std::vector<double> sweep_T_map_base;  ///< 16 per sweep: the odometry pose when it arrived
  std::vector<int32_t> time_offset_us;   ///< per point, from its sweep's utime (empty: all at utime)
  std::vector<int64_t> odom_utime;       ///< odometry around the collection, in time order ...
  std::vector<double> odom_T_map_base;   ///< ... 16 per sample: each point is deskewed with the pose at its time
  double T_map_base[16];                 ///< odometry pose of the stand (the last sweep's)
};

/// Verdict of one re-localisation: ::bimproj_reloc_outcome, plus kRelocFailed of the daemon's own;
/// values equal relocalization_t.OUTCOME_* (static_asserts in publisher.cpp).
enum RelocOutcome : int8_t {
  kRelocOk = BIMPROJ_RELOC_OK,
  kRelocDegenerate = BIMPROJ_RELOC_DEGENERATE,
  kRelocPoorFit = BIMPROJ_RELOC_POOR_FIT,
  kRelocNoData = BIMPROJ_RELOC_NO_DATA,
  kRelocFailed = 4,  ///< could not run (no site map, a library error)
};
static_assert(kRelocFailed > kRelocNoData, "kRelocFailed must not take a bimproj_reloc_outcome value");
const char* reloc_outcome_name(int outcome);

struct SurfaceResidual {
  uint32_t surface_index = 0;
  std::string surface_guid;
  int surface_label = 0;
  int64_t points = 0;
  double mean = 0, rms = 0;  ///< [m]
  bool flagged = false;
};

struct RelocResult {
  bool ok = false;             ///< passed residual, inlier, degeneracy and ambiguity checks
  int outcome = kRelocFailed;  ///< RelocOutcome
  std::string message;         ///< why not ok
  bool has_estimate = false;
  double T_bim_base_prior[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  double T_bim_base[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};  ///< estimate
  double T_bim_map[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};   ///< T_bim_base * T_map_base^-1
  double covariance[36] = {0};                                               ///< x y z rx ry rz, bim
  double eigenvalues[6] = {0};
  std::vector<std::array<double, 3>> degenerate_directions;
  std::vector<int8_t> degenerate_kinds;  ///< 0 translation along, 1 rotation about
  std::vector<SurfaceResidual> surfaces;
  int32_t sweeps = 0, points_in = 0, points_used = 0, inliers = 0, iterations = 0;
  double rmse = 0;                      ///< point-to-plane RMS of inliers [m]
  double inlier_ratio = 0;              ///< [0, 1]
  double register_s = 0, planes_s = 0;  ///< compute time [s]
  // The static scan's planes (base frame) and their site-map surfaces under T_bim_base.
  std::vector<MapPlane> planes;
  std::vector<PlaneMatch> matches;
  int32_t planes_detected = 0, planes_matched = 0;
  double matched_ratio = 0;
  double distance_mean = 0, distance_rmse = 0, distance_max = 0;
  double normal_mean = 0, normal_rmse = 0, normal_max = 0;
};

/// The prior on where the robot is for one attempt (DESIGN.md §4.3 "Work zone"): the plan's
/// regions (align.zone = plan) and an operator's hint (`align near=... radius=...`); libcore
/// discards hypotheses that put the robot outside them. Empty work and hint: the whole site.
struct AlignZone {
  struct Region {
    double floor_z = 0;      ///< [m, bim]
    bool any_floor = false;  ///< a hint at x,y names no floor
    std::vector<double> xy;  ///< polygon, x y pairs, bim [m]
  };
  std::vector<Region> work, hint;
  bool has_yaw = false;  ///< heading hint [rad, bim] within yaw_tolerance
  double yaw = 0, yaw_tolerance = 0;
  bool has_robot = false;  ///< the robot at the attempt, map frame
  double robot_map[3] = {0, 0, 0};
  double robot_yaw_map = 0;
  std::string text;  ///< "plan zone (2 regions) + hint near Kitchen r 2.0 m", "" = whole site
  bool active() const { return !work.empty() || !hint.empty() || has_yaw; }
};

class Localizer {
 public:
  virtual ~Localizer() = default;
  virtual const char* name() const = 0;
  /// A new site map (borrowed; valid until the next call of set_site_map or destruction).
  virtual void set_site_map(const bimproj_site_map* site_map) = 0;
  /// T_map_base at `utime` [us], rigid, in time order. Returns "" or a one-line problem
  /// (an odometry jump, a sweep that could not be placed) for STATUS.
  virtual std::string add_odometry(int64_t utime, const double T_map_base[16]) = 0;
  /// One sweep, finite points only, in the lidar frame; T_base_lidar comes from config.
  /// `time_offset_us` is per point or nullptr. Returns "" or a one-line problem.
  virtual std::string add_scan(int64_t utime, const float* points_lidar, size_t n, const int32_t* time_offset_us) = 0;
  /// Segments the map (cached until the map changes) and checks the coverage criterion.
  virtual Coverage coverage() = 0;
  /// The zone the next align() holds its hypotheses to (kept until replaced).
  virtual void set_zone(const AlignZone& zone) = 0;
  virtual AlignmentResult align() = 0;
  /// Registers the static scan to the site map from T_bim_map_prior * scan.T_map_base.
  virtual RelocResult relocalize(const StaticScan& scan, const double T_bim_map_prior[16]) = 0;
  /// Forget the local map (site changed, odometry reset).
  virtual void reset() = 0;
};

std::unique_ptr<Localizer> make_localizer(const Config& config);

}  // namespace bimprojd

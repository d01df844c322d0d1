// SPDX-License-Identifier: Apache-2.0
// The alignment's first stage (DESIGN.md §4.3): the site map's surfaces and the map's planes
// indexed for matching, and the plane correspondences of one pose with their score S (eq. 5)
// and their Gauss-Newton refinement. Internal to perception/alignment*.cpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "perception/alignment.hpp"

namespace bimproj::align {

constexpr double kPi = 3.14159265358979323846;
constexpr int kBins = 72;  // azimuth bins of the BIM wall index (5 degrees)

inline double wrap(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a < -kPi) a += 2 * kPi;
  return a;
}
inline double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }
inline Eigen::Vector2d rot(double th, const Eigen::Vector2d& v) {
  const double c = std::cos(th), s = std::sin(th);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}
inline double interval_overlap(double lo, double hi, double blo, double bhi) {
  return std::min(hi, bhi) - std::max(lo, blo);
}

struct BimWall {
  size_t idx;
  Eigen::Vector2d n, t;
  double d, tmin, tmax, zmin, zmax;
  uint32_t sem;
};
struct BimFlat {
  size_t idx;
  bool up;
  double height;
  bool sem_ok;             // its label says floor (up) / ceiling (down)
  Eigen::Vector2d lo, hi;  // xy bounds of the polygon, a cheap reject before the exact test
};
struct MapWall {
  size_t idx;
  Eigen::Vector2d n, t, c, emin, emax;
  double d, zmin, zmax, area, az;  // az: azimuth of n [rad]
  uint32_t sem;
};
struct MapFlat {
  size_t idx;
  bool up;
  double h;
  Eigen::Vector2d c;
};

/// A hypothesis of T_bim_map: yaw about z and a translation.
struct Pose {
  double th = 0;
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Isometry3d iso() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(th, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = t;
    return T;
  }
};

/// The correspondences of one pose and their score S.
struct Eval {
  double score = 0;
  size_t n_geom = 0, n_sem = 0, walls_matched = 0;
  double wall_area = 0;  // area of the matched map walls [m^2]
  std::vector<PlaneMatch> matches;
};

/// The map's planes and the site map's surfaces as the matching sees them.
class Scene {
 public:
  Scene(const std::vector<DetectedPlane>& planes, const SiteMap& site, const AlignmentSettings& s);

  /// The correspondences of `p`: each map wall to its best BIM wall of compatible normal within
  /// max_distance whose extent it overlaps; with `use_z` also the floors and ceilings (and the
  /// walls' heights). The first `n_walls` map walls only; `collect`: the matches too.
  Eval evaluate(const Pose& p, bool use_z, size_t n_walls, bool collect) const;
  /// Gauss-Newton over (yaw, t) on the point-to-plane residuals of `matches`.
  void refine(Pose* p, const std::vector<PlaneMatch>& matches, double robust_scale) const;
  /// Every vertical offset a map floor/ceiling can take against a BIM floor/ceiling, sorted,
  /// those within 2 cm merged.
  std::vector<double> vertical_offsets() const;
  bool distinct(const Pose& a, const Pose& b) const {
    return std::abs(wrap(a.th - b.th)) > s.distinct_yaw || (a.t - b.t).head<2>().norm() > s.distinct_translation ||
           std::abs(a.t.z() - b.t.z()) > s.distinct_translation;
  }

  const std::vector<DetectedPlane>& planes;
  const SiteMap& site;
  const AlignmentSettings& s;
  std::vector<BimWall> bw;
  std::vector<BimFlat> bf;
  std::vector<MapWall> mw;  // sorted by area, largest first (see prepare_map)
  std::vector<MapFlat> mf;

 private:
  void prepare_site();
  void prepare_map();

  // The BIM walls by azimuth bin, and inside a bin by exactly equal normal (BIM walls share a
  // few directions), each group sorted by offset: a map wall's distance gate becomes a binary
  // search instead of a scan of every wall facing its way.
  struct WallGroup {
    Eigen::Vector2d n;
    std::vector<std::pair<double, uint32_t>> by_d;  // (offset, index into bw), ascending
  };
  std::vector<std::vector<WallGroup>> bins_;
};

}  // namespace bimproj::align

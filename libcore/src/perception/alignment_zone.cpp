// SPDX-License-Identifier: Apache-2.0
#include "perception/alignment_zone.hpp"

#include <algorithm>
#include <cmath>

namespace bimproj::align {

ZonePrior::ZonePrior(const Scene& scene, const AlignmentZone* zone)
    : scene_(scene), zone_(zone && zone->active() ? zone : nullptr) {
  find_robot_floor();
}

bool in_polygon(const std::vector<Eigen::Vector2d>& r, const Eigen::Vector2d& p) {
  bool in = false;
  for (size_t i = 0, j = r.size() - 1; i < r.size(); j = i++) {
    const Eigen::Vector2d &a = r[i], &b = r[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      in = !in;
  }
  return in;
}

namespace {
// Whether `p` (robot position in bim) lies in one of `regions`; `floor_ok` judges a region's floor.
template <class F>
bool in_regions(const std::vector<ZoneRegion>& regions, const Eigen::Vector2d& p, F floor_ok) {
  for (const ZoneRegion& r : regions)
    if ((r.any_floor || floor_ok(r.floor_z)) && in_polygon(r.polygon, p)) return true;
  return false;
}
}  // namespace

bool ZonePrior::xy_ok(const Pose& p) const {
  if (!zone_) return true;
  const Eigen::Vector2d xy = rot(p.th, zone_->robot_map.head<2>()) + p.t.head<2>();
  auto any = [](double) { return true; };
  if (!zone_->work.empty() && !in_regions(zone_->work, xy, any)) return false;
  if (!zone_->hint.empty() && !in_regions(zone_->hint, xy, any)) return false;
  if (zone_->has_yaw && std::abs(wrap(p.th + zone_->robot_yaw_map - zone_->yaw)) > zone_->yaw_tolerance) return false;
  return true;
}

bool ZonePrior::ok(const Pose& p) const {
  if (!zone_) return true;
  if (!xy_ok(p)) return false;
  const Eigen::Vector2d xy = rot(p.th, zone_->robot_map.head<2>()) + p.t.head<2>();
  // The map's floor under the robot lands at robot_floor_map_ + tz in bim (the rotation is about z).
  const double base_z = zone_->robot_map.z() + p.t.z();
  const bool have_floor = std::isfinite(robot_floor_map_);
  const double floor_bim = robot_floor_map_ + p.t.z();
  auto floor_ok = [&](double fz) {
    if (have_floor) return std::abs(floor_bim - fz) <= scene_.s.zone_floor_tolerance;
    return base_z >= fz - scene_.s.zone_floor_tolerance && base_z <= fz + scene_.s.zone_max_base_height;
  };
  if (!zone_->work.empty() && !in_regions(zone_->work, xy, floor_ok)) return false;
  if (!zone_->hint.empty() && !in_regions(zone_->hint, xy, floor_ok)) return false;
  return true;
}

void ZonePrior::find_robot_floor() {
  if (!zone_) return;
  // The robot's floor: the highest map floor plane below its base whose extent is around it
  // (the floor it stands on, not a landing beside it), else the highest below it at all.
  const Eigen::Vector3d& r = zone_->robot_map;
  double best_near = -std::numeric_limits<double>::infinity(), best_any = best_near;
  for (const MapFlat& f : scene_.mf) {
    if (!f.up || f.h > r.z() + 0.05) continue;
    best_any = std::max(best_any, f.h);
    const DetectedPlane& dp = scene_.planes[f.idx];
    std::vector<Eigen::Vector2d> hull;
    for (const auto& h : dp.hull) hull.push_back(h.head<2>());
    if (hull.size() >= 3 && in_polygon(hull, r.head<2>())) best_near = std::max(best_near, f.h);
  }
  const double h = std::isfinite(best_near) ? best_near : best_any;
  if (std::isfinite(h)) robot_floor_map_ = h;
}

}  // namespace bimproj::align

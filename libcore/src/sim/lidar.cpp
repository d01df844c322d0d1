// SPDX-License-Identifier: Apache-2.0
#include "sim/lidar.hpp"

#include <cmath>
#include <random>

namespace bimproj::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;
// Vertical field of view of the built-in Ouster OS1 profiles, beams spread uniformly over it [deg].
constexpr double kOs1VerticalFovDeg = 45.0;
// Input limits of a profile (the messages spell the values).
constexpr size_t kMaxBeams = 1024;
constexpr int kMinColumns = 16, kMaxColumns = 16384;
constexpr double kMaxRateHz = 100.0;
// Start and end poses of a scan this close (Eigen isApprox, relative) are one: no motion interpolation.
constexpr double kSamePoseTol = 1e-15;
// Intensity of a return: this times |cos incidence| (a 0..100 scale, no range falloff).
constexpr double kIntensityScale = 100.0;

std::vector<double> uniform_beams(int n, double fov_deg) {
  std::vector<double> e(n);
  const double fov = fov_deg * kPi / 180.0;
  for (int i = 0; i < n; ++i) e[i] = -0.5 * fov + fov * i / (n - 1);
  return e;
}
}  // namespace

Error lidar_builtin_profile(const std::string& name, LidarProfile* out) {
  int beams = 0;
  if (name == "os1-32") beams = 32;
  else if (name == "os1-64") beams = 64;
  else if (name == "os1-128") beams = 128;
  else return make_error(BIMPROJ_E_NOT_FOUND, "unknown LiDAR profile '" + name + "' (known: os1-32, os1-64, os1-128)");
  LidarProfile p;
  p.name = name;
  p.elevation_rad = uniform_beams(beams, kOs1VerticalFovDeg);
  *out = std::move(p);
  return Error::ok();
}

Error lidar_validate(const LidarProfile& p) {
  if (p.elevation_rad.empty() || p.elevation_rad.size() > kMaxBeams)
    return make_error(BIMPROJ_E_INVALID_ARGUMENT, "a LiDAR needs 1..1024 beams");
  for (size_t i = 0; i < p.elevation_rad.size(); ++i) {
    const double e = p.elevation_rad[i];
    if (!std::isfinite(e)) return make_error(BIMPROJ_E_NOT_FINITE, "beam elevation is NaN or infinite");
    if (std::abs(e) > kPi / 2) return make_error(BIMPROJ_E_OUT_OF_RANGE, "beam elevation beyond +-90 degrees");
    if (i > 0 && !(e > p.elevation_rad[i - 1]))
      return make_error(BIMPROJ_E_INVALID_ARGUMENT, "beam elevations must increase strictly (beam 0 = lowest)");
  }
  if (!std::isfinite(p.rate_hz) || !std::isfinite(p.range_min) || !std::isfinite(p.range_max) ||
      !std::isfinite(p.range_noise_sigma) || !std::isfinite(p.dropout))
    return make_error(BIMPROJ_E_NOT_FINITE, "LiDAR settings must be finite numbers");
  if (p.columns < kMinColumns || p.columns > kMaxColumns)
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "columns must be in [16, 16384]");
  if (!std::isfinite(p.rate_hz) || !(p.rate_hz > 0.0) || p.rate_hz > kMaxRateHz)
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "rate must be in (0, 100] Hz");
  if (!std::isfinite(p.range_min) || !std::isfinite(p.range_max) || !(p.range_min >= 0.0) ||
      !(p.range_max > p.range_min))
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "ranges need 0 <= range_min < range_max (finite)");
  if (!std::isfinite(p.range_noise_sigma) || !(p.range_noise_sigma >= 0.0))
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "range noise sigma must be finite and >= 0");
  if (!std::isfinite(p.dropout) || !(p.dropout >= 0.0 && p.dropout <= 1.0))
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "dropout must be in [0, 1]");
  return Error::ok();
}

void lidar_directions(const LidarProfile& p, std::vector<Eigen::Vector3d>* dirs) {
  const size_t nb = p.elevation_rad.size();
  dirs->resize(nb * p.columns);
  for (int c = 0; c < p.columns; ++c) {
    const double az = -2.0 * kPi * c / p.columns;
    const double ca = std::cos(az), sa = std::sin(az);
    for (size_t b = 0; b < nb; ++b) {
      const double ce = std::cos(p.elevation_rad[b]), se = std::sin(p.elevation_rad[b]);
      (*dirs)[c * nb + b] = Eigen::Vector3d(ce * ca, ce * sa, se);
    }
  }
}

Eigen::Isometry3d interpolate_pose(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B, double s) {
  const Eigen::Quaterniond qa(A.linear()), qb(B.linear());
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = qa.slerp(s, qb).toRotationMatrix();
  T.translation() = (1.0 - s) * A.translation() + s * B.translation();
  return T;
}

Error lidar_scan(const TriangleBvh& bvh, const LidarProfile& p, const Eigen::Isometry3d& T0,
                 const Eigen::Isometry3d& T1, uint64_t seed, LidarScan* out) {
  if (auto e = lidar_validate(p)) return e;
  std::vector<Eigen::Vector3d> dirs;
  lidar_directions(p, &dirs);
  const size_t nb = p.elevation_rad.size();
  LidarScan s;
  const size_t cap = dirs.size();
  s.points.reserve(3 * cap);
  s.ring.reserve(cap);
  s.time_offset_us.reserve(cap);
  s.range.reserve(cap);
  s.intensity.reserve(cap);
  s.element.reserve(cap);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const bool moving = !T0.isApprox(T1, kSamePoseTol);
  const double period = 1.0 / p.rate_hz;
  RayHit hit;
  for (int c = 0; c < p.columns; ++c) {
    const double frac = static_cast<double>(c) / p.columns;
    const Eigen::Isometry3d T = moving ? interpolate_pose(T0, T1, frac) : T0;
    const Eigen::Vector3d o = T.translation();
    const int32_t dt_us = static_cast<int32_t>(std::llround(frac * period * 1e6));
    for (size_t b = 0; b < nb; ++b) {
      const Eigen::Vector3d& d_l = dirs[c * nb + b];
      const Eigen::Vector3d d = T.linear() * d_l;
      // Every ray draws its noise and dropout numbers, hit or not, so one surface changing does
      // not reshuffle the noise of all other points of the same seed.
      const double n = noise(rng), u = uni(rng);
      if (!bvh.intersect(o, d, 0.0, p.range_max, &hit)) continue;
      if (u < p.dropout) continue;
      const double r = hit.t + p.range_noise_sigma * n;
      if (r < p.range_min || r > p.range_max) continue;
      const Eigen::Vector3d q = d_l * r;
      s.points.push_back(static_cast<float>(q.x()));
      s.points.push_back(static_cast<float>(q.y()));
      s.points.push_back(static_cast<float>(q.z()));
      s.ring.push_back(static_cast<int16_t>(b));
      s.time_offset_us.push_back(dt_us);
      s.range.push_back(static_cast<float>(r));
      s.intensity.push_back(static_cast<float>(kIntensityScale * std::abs(hit.normal.dot(d))));
      s.element.push_back(hit.element);
    }
  }
  *out = std::move(s);
  return Error::ok();
}

}  // namespace bimproj::sim

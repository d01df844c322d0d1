// SPDX-License-Identifier: Apache-2.0
#include "perception/local_map.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include <Eigen/Eigenvalues>

namespace bimproj {

// Where bimprojd's map.* keys had narrower ranges, those won here (issue #15): the daemon's keys
// take their range from this table.
std::vector<SettingEntry> LocalMapSettings::table() {
  return {
      {"voxel_size", &voxel_size, 0.01, 1.0, false, "m", "voxel edge; one averaged point per voxel"},
      {"max_points", &max_points, 10000, 2e7, true, "",
       "memory cap in voxels; oldest (then furthest) dropped beyond it"},
      {"keep_radius", &keep_radius, 0.0, 1000.0, false, "m",
       "voxels farther than this from the robot are dropped (0 = keep all)"},
      {"min_range", &min_range, 0.0, 10.0, false, "m", "closer returns are the robot itself"},
      {"max_range", &max_range, 0.5, 300.0, false, "m", "farther returns are dropped"},
      {"max_linear_speed", &max_linear_speed, 0.1, 20.0, false, "m/s",
       "odometry faster than this between two poses is a jump: the map restarts"},
      {"max_angular_speed", &max_angular_speed, 0.1, 20.0, false, "rad/s", "likewise for rotation"},
      {"max_pose_gap", &max_pose_gap, 0.001, 10.0, false, "s", "poses farther apart in time are not interpolated"},
      {"max_extrapolation", &max_extrapolation, 0.0, 1.0, false, "s",
       "scan time may exceed the newest pose by this much"},
      {"max_time_offset", &max_time_offset, 0.0, 10.0, false, "s", "|per-point time offset| limit"},
      {"max_voxel_samples", &max_voxel_samples, 1, 1e6, true, "",
       "a voxel's mean stops updating after this many points"},
      {"icp_enable", &icp_enable, 0, 1, true, "", "1 = refine each scan scan-to-map (point-to-plane ICP)"},
      {"icp_max_iterations", &icp_max_iterations, 1, 100, true, "", "ICP iterations per scan"},
      {"icp_max_correspondence", &icp_max_correspondence, 0.01, 5.0, false, "m", "ICP correspondence gate"},
      {"icp_min_map_points", &icp_min_map_points, 0, 1e8, true, "", "ICP runs only once the map has this many voxels"},
      {"icp_max_correction", &icp_max_correction, 0.0, 10.0, false, "m",
       "a per-scan ICP correction larger than this is refused"},
      {"icp_max_correction_angle", &icp_max_correction_angle, 0.0, 3.2, false, "rad", "likewise for rotation"},
  };
}

namespace {

double rotation_angle(const Eigen::Matrix3d& R) { return std::acos(std::clamp((R.trace() - 1.0) * 0.5, -1.0, 1.0)); }

Eigen::Isometry3d interpolate(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B, double s) {
  Eigen::Quaterniond qa(A.linear()), qb(B.linear());
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = qa.slerp(s, qb).toRotationMatrix();
  T.translation() = (1.0 - s) * A.translation() + s * B.translation();
  return T;
}

}  // namespace

void LocalMap::clear() {
  poses_.clear();
  hash_.clear();
  pos_.clear();
  view_.clear();
  count_.clear();
  last_seen_.clear();
  keys_.clear();
  T_corr_ = Eigen::Isometry3d::Identity();
  stats_ = LocalMapStats{};
  scan_index_ = 0;
}

Error LocalMap::add_odometry(int64_t utime, const Eigen::Isometry3d& T_map_base) {
  if (!poses_.empty()) {
    const StampedPose& last = poses_.back();
    if (utime <= last.utime) {
      ++stats_.odometry_rejected;
      return make_error(BIMPROJ_E_OUT_OF_RANGE, "odometry utime " + std::to_string(utime) +
                                                    " is not newer than the previous pose (" +
                                                    std::to_string(last.utime) + ")");
    }
    const double dt = double(utime - last.utime) * 1e-6;
    const double dp = (T_map_base.translation() - last.T_map_base.translation()).norm();
    const double da = rotation_angle(last.T_map_base.linear().transpose() * T_map_base.linear());
    // A small allowance so timestamp jitter on closely spaced poses is not read as a jump.
    if (dp > settings.max_linear_speed * dt + 0.01 || da > settings.max_angular_speed * dt + 0.01) {
      ++stats_.odometry_rejected;
      return make_error(BIMPROJ_E_OUT_OF_RANGE, "odometry jump: " + std::to_string(dp) + " m / " + std::to_string(da) +
                                                    " rad in " + std::to_string(dt) + " s exceeds the speed limits");
    }
  }
  poses_.push_back({utime, T_map_base});
  ++stats_.odometry_accepted;
  // Scans older than a few seconds are not expected; keep the buffer small.
  while (poses_.size() > 4096 || (poses_.size() > 2 && poses_.back().utime - poses_.front().utime > 20000000))
    poses_.pop_front();
  return Error::ok();
}

bool LocalMap::pose_at(int64_t utime, Eigen::Isometry3d* T) const {
  if (poses_.empty()) return false;
  const int64_t gap = static_cast<int64_t>(settings.max_pose_gap * 1e6);
  const int64_t extra = static_cast<int64_t>(settings.max_extrapolation * 1e6);
  if (utime >= poses_.back().utime) {
    if (utime - poses_.back().utime > extra) return false;
    *T = poses_.back().T_map_base;
    return true;
  }
  if (utime <= poses_.front().utime) {
    if (poses_.front().utime - utime > extra) return false;
    *T = poses_.front().T_map_base;
    return true;
  }
  auto it = std::upper_bound(poses_.begin(), poses_.end(), utime,
                             [](int64_t t, const StampedPose& p) { return t < p.utime; });
  const StampedPose& b = *it;
  const StampedPose& a = *(it - 1);
  if (b.utime - a.utime > gap) return false;
  *T = interpolate(a.T_map_base, b.T_map_base, double(utime - a.utime) / double(b.utime - a.utime));
  return true;
}

void LocalMap::insert_point(const Eigen::Vector3f& p, const Eigen::Vector3f& sensor) {
  const double inv = 1.0 / settings.voxel_size;
  const int64_t x = voxel_coord(p.x(), inv), y = voxel_coord(p.y(), inv), z = voxel_coord(p.z(), inv);
  if (std::abs(x) > kMaxVoxelCoord || std::abs(y) > kMaxVoxelCoord || std::abs(z) > kMaxVoxelCoord) {
    ++stats_.points_out_of_range;
    return;
  }
  const uint64_t key = voxel_key(x, y, z);
  const uint32_t idx = hash_.insert(key, static_cast<uint32_t>(count_.size()));
  Eigen::Vector3f view = sensor - p;
  const float vn = view.norm();
  if (vn > 0) view /= vn;
  if (idx == count_.size()) {
    pos_.insert(pos_.end(), {p.x(), p.y(), p.z()});
    view_.insert(view_.end(), {view.x(), view.y(), view.z()});
    count_.push_back(1);
    last_seen_.push_back(scan_index_);
    keys_.push_back(key);
    return;
  }
  uint32_t& c = count_[idx];
  if (c < settings.max_voxel_samples) {
    ++c;
    for (int k = 0; k < 3; ++k) pos_[3 * idx + k] += (p[k] - pos_[3 * idx + k]) / float(c);
  }
  for (int k = 0; k < 3; ++k) view_[3 * idx + k] += view[k];
  last_seen_[idx] = scan_index_;
}

void LocalMap::rebuild_hash() {
  hash_.clear();
  hash_.reserve(keys_.size());
  for (size_t i = 0; i < keys_.size(); ++i) hash_.insert(keys_[i], static_cast<uint32_t>(i));
}

void LocalMap::prune(const Eigen::Vector3d& robot) {
  const size_t n = count_.size();
  std::vector<uint8_t> drop(n, 0);
  size_t dropped = 0;
  if (settings.keep_radius > 0) {
    const double r2 = settings.keep_radius * settings.keep_radius;
    for (size_t i = 0; i < n; ++i) {
      const double dx = pos_[3 * i] - robot.x(), dy = pos_[3 * i + 1] - robot.y(), dz = pos_[3 * i + 2] - robot.z();
      if (dx * dx + dy * dy + dz * dz > r2) {
        drop[i] = 1;
        ++dropped;
      }
    }
    stats_.points_dropped_radius += dropped;
  }
  const size_t cap = static_cast<size_t>(settings.max_points);
  if (n - dropped > cap) {
    // Drop down to 90 % of the cap so pruning is not repeated on every scan.
    const size_t target = cap - cap / 10;
    std::vector<uint32_t> order;
    order.reserve(n - dropped);
    for (size_t i = 0; i < n; ++i)
      if (!drop[i]) order.push_back(static_cast<uint32_t>(i));
    auto dist2 = [&](uint32_t i) {
      const double dx = pos_[3 * i] - robot.x(), dy = pos_[3 * i + 1] - robot.y(), dz = pos_[3 * i + 2] - robot.z();
      return dx * dx + dy * dy + dz * dz;
    };
    const size_t remove = order.size() - target;
    std::nth_element(order.begin(), order.begin() + remove, order.end(), [&](uint32_t a, uint32_t b) {
      if (last_seen_[a] != last_seen_[b]) return last_seen_[a] < last_seen_[b];  // oldest first
      return dist2(a) > dist2(b);                                                // then furthest
    });
    for (size_t k = 0; k < remove; ++k) drop[order[k]] = 1;
    stats_.points_dropped_cap += remove;
    dropped += remove;
  }
  if (dropped == 0) return;
  size_t w = 0;
  for (size_t i = 0; i < n; ++i) {
    if (drop[i]) continue;
    for (int k = 0; k < 3; ++k) {
      pos_[3 * w + k] = pos_[3 * i + k];
      view_[3 * w + k] = view_[3 * i + k];
    }
    count_[w] = count_[i];
    last_seen_[w] = last_seen_[i];
    keys_[w] = keys_[i];
    ++w;
  }
  pos_.resize(3 * w);
  view_.resize(3 * w);
  count_.resize(w);
  last_seen_.resize(w);
  keys_.resize(w);
  rebuild_hash();
}

bool LocalMap::icp_refine(const std::vector<Eigen::Vector3f>& pts, const std::vector<Eigen::Vector3f>& sensors,
                          Eigen::Isometry3d* delta) {
  // Planes of coarse cells (edge = correspondence gate) built from the current map; a scan
  // point is pulled onto the plane of the cell it falls in (point-to-plane, Huber weights).
  const double cell = settings.icp_max_correspondence;
  const double inv = 1.0 / cell;
  struct Cell {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d sq = Eigen::Matrix3d::Zero();
    int n = 0;
    Eigen::Vector3d mean, normal;
    bool planar = false;
  };
  VoxelHash h;
  h.reserve(size() / 8 + 16);
  std::vector<Cell> cells;
  for (size_t i = 0; i < size(); ++i) {
    const Eigen::Vector3d p(pos_[3 * i], pos_[3 * i + 1], pos_[3 * i + 2]);
    const uint64_t key = voxel_key(voxel_coord(p.x(), inv), voxel_coord(p.y(), inv), voxel_coord(p.z(), inv));
    const uint32_t idx = h.insert(key, static_cast<uint32_t>(cells.size()));
    if (idx == cells.size()) cells.emplace_back();
    Cell& c = cells[idx];
    c.sum += p;
    c.sq += p * p.transpose();
    ++c.n;
  }
  for (Cell& c : cells) {
    if (c.n < 6) continue;
    c.mean = c.sum / c.n;
    const Eigen::Matrix3d cov = c.sq / c.n - c.mean * c.mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(cov);
    const Eigen::Vector3d ev = es.eigenvalues();
    if (ev(0) < 0.05 * ev(1)) {
      c.planar = true;
      c.normal = es.eigenvectors().col(0);
    }
  }
  Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
  const double huber = 0.05;
  double rmse = 0;
  size_t used = 0;
  for (int it = 0; it < settings.icp_max_iterations; ++it) {
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    double sse = 0;
    used = 0;
    for (const auto& pf : pts) {
      const Eigen::Vector3d p = D * pf.cast<double>();
      const uint32_t idx = h.find(voxel_key(voxel_coord(p.x(), inv), voxel_coord(p.y(), inv), voxel_coord(p.z(), inv)));
      if (idx == VoxelHash::kNone || !cells[idx].planar) continue;
      const Cell& c = cells[idx];
      const double r = c.normal.dot(p - c.mean);
      if (std::abs(r) > cell) continue;
      const double w = std::abs(r) <= huber ? 1.0 : huber / std::abs(r);
      Eigen::Matrix<double, 6, 1> J;
      J.head<3>() = p.cross(c.normal);
      J.tail<3>() = c.normal;
      H += w * J * J.transpose();
      g += w * J * r;
      sse += r * r;
      ++used;
    }
    if (used < 50) return false;
    rmse = std::sqrt(sse / used);
    // Degenerate geometry (a single wall) leaves directions unconstrained: damp them.
    H.diagonal().array() += 1e-3 * double(used);
    const Eigen::Matrix<double, 6, 1> x = H.ldlt().solve(-g);
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    step.linear() = Eigen::AngleAxisd(x.head<3>().norm(),
                                      x.head<3>().norm() > 1e-12 ? x.head<3>().normalized() : Eigen::Vector3d::UnitZ())
                        .toRotationMatrix();
    step.translation() = x.tail<3>();
    D = step * D;
    if (x.norm() < 1e-5) break;
  }
  stats_.last_icp_rmse = rmse;
  if (D.translation().norm() > settings.icp_max_correction ||
      rotation_angle(D.linear()) > settings.icp_max_correction_angle)
    return false;
  (void)sensors;
  *delta = D;
  return true;
}

Error LocalMap::add_scan(int64_t utime, const float* points_lidar, size_t n, const float* time_offsets) {
  if (n == 0) {
    ++stats_.scans_rejected;
    return make_error(BIMPROJ_E_INVALID_ARGUMENT, "empty scan (0 points)");
  }
  stats_.points_in += n;
  // Time range of the sweep and per-point validity, before touching the map.
  std::vector<uint8_t> ok(n, 0);
  size_t n_nonfinite = 0, n_range = 0, n_ok = 0;
  float tmin = 0.f, tmax = 0.f;
  bool first = true;
  const double rmin2 = settings.min_range * settings.min_range, rmax2 = settings.max_range * settings.max_range;
  for (size_t i = 0; i < n; ++i) {
    const float x = points_lidar[3 * i], y = points_lidar[3 * i + 1], z = points_lidar[3 * i + 2];
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) ||
        (time_offsets && !std::isfinite(time_offsets[i]))) {
      ++n_nonfinite;
      continue;
    }
    const double r2 = double(x) * x + double(y) * y + double(z) * z;
    if (r2 < rmin2 || r2 > rmax2) {
      ++n_range;
      continue;
    }
    if (time_offsets) {
      const float t = time_offsets[i];
      if (std::abs(t) > settings.max_time_offset) {
        ++stats_.scans_rejected;
        stats_.points_non_finite += n_nonfinite;
        return make_error(BIMPROJ_E_OUT_OF_RANGE,
                          "point time offset " + std::to_string(t) + " s exceeds max_time_offset");
      }
      if (first) tmin = tmax = t;
      tmin = std::min(tmin, t);
      tmax = std::max(tmax, t);
      first = false;
    }
    ok[i] = 1;
    ++n_ok;
  }
  stats_.points_non_finite += n_nonfinite;
  stats_.points_out_of_range += n_range;
  if (n_ok == 0) {
    ++stats_.scans_rejected;
    if (n_nonfinite == n) return make_error(BIMPROJ_E_NOT_FINITE, "all " + std::to_string(n) + " points are NaN/Inf");
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "no point of the scan within [min_range, max_range]");
  }
  // Poses over the sweep: a fixed number of time bins, each bin with its interpolated pose
  // (a 0.1 s sweep in 64 bins is 1.6 ms per bin, a few mm at walking speed).
  const int bins = time_offsets && tmax > tmin ? 64 : 1;
  std::vector<Eigen::Isometry3d> T_map_lidar(bins);
  for (int b = 0; b < bins; ++b) {
    const double tb = bins == 1 ? (time_offsets ? tmin : 0.0) : tmin + (tmax - tmin) * (b + 0.5) / bins;
    Eigen::Isometry3d T;
    if (!pose_at(utime + static_cast<int64_t>(std::llround(tb * 1e6)), &T)) {
      ++stats_.scans_rejected;
      return make_error(BIMPROJ_E_STATE, "no odometry covers scan time " + std::to_string(utime) +
                                             " (poses missing, too far apart, or rejected as a jump)");
    }
    T_map_lidar[b] = T_corr_ * T * T_base_lidar_;
  }
  std::vector<Eigen::Vector3f> pts, sensors;
  pts.reserve(n_ok);
  sensors.reserve(n_ok);
  const double binw = bins > 1 ? (tmax - tmin) / bins : 1.0;
  for (size_t i = 0; i < n; ++i) {
    if (!ok[i]) continue;
    int b = 0;
    if (bins > 1) b = std::clamp(static_cast<int>((time_offsets[i] - tmin) / binw), 0, bins - 1);
    const Eigen::Vector3d p =
        T_map_lidar[b] * Eigen::Vector3d(points_lidar[3 * i], points_lidar[3 * i + 1], points_lidar[3 * i + 2]);
    pts.push_back(p.cast<float>());
    sensors.push_back(T_map_lidar[b].translation().cast<float>());
  }
  if (settings.icp_enable > 0 && size() >= settings.icp_min_map_points) {
    std::vector<Eigen::Vector3f> sub;
    const size_t stride = std::max<size_t>(1, pts.size() / 4000);
    for (size_t i = 0; i < pts.size(); i += stride) sub.push_back(pts[i]);
    Eigen::Isometry3d D;
    if (icp_refine(sub, sensors, &D)) {
      for (size_t i = 0; i < pts.size(); ++i) {
        pts[i] = (D * pts[i].cast<double>()).cast<float>();
        sensors[i] = (D * sensors[i].cast<double>()).cast<float>();
      }
      T_corr_ = D * T_corr_;
      ++stats_.icp_applied;
    } else {
      ++stats_.icp_refused;
    }
  }
  ++scan_index_;
  hash_.reserve(size() + pts.size());
  for (size_t i = 0; i < pts.size(); ++i) insert_point(pts[i], sensors[i]);
  ++stats_.scans_added;
  Eigen::Isometry3d T_now;
  if (pose_at(utime, &T_now)) prune((T_corr_ * T_now).translation());
  return Error::ok();
}

}  // namespace bimproj

// SPDX-License-Identifier: Apache-2.0
// BIM-SLAM alignment of 50 map planes against a 300-surface site map (50 rooms), from a
// random start: ours (pair RANSAC with extent invariants and extent-overlap scoring, decided
// on verified area evidence) against the same pair RANSAC on infinite planes (the paper's
// plain test) and against ours decided on the S margin alone (verify = 0), same run.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "bench_perception_common.hpp"
#include "geometry/transform.hpp"
#include "perception/alignment.hpp"

namespace {

// Map planes observed from the surfaces of rooms in [i0, i1) x [j0, j1): partial extents,
// 2 cm offset noise, 0.5 degree normal noise, in the map frame.
std::vector<bimproj::DetectedPlane> observe(const bimproj::SiteMap& site, const Eigen::Isometry3d& T_map_bim,
                                            size_t want, std::mt19937* rng) {
  std::normal_distribution<double> off(0, 0.02), ang(0, 0.5 * M_PI / 180);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<bimproj::DetectedPlane> out;
  for (const auto& s : site.surfaces()) {
    if (out.size() >= want) break;
    if (s.guid[1] > '3' || s.guid[3] > '1') continue;  // rooms r0..3_0..1: a 4 x 2 block
    const Eigen::Vector3d n = s.plane.normal;
    Eigen::Vector3d u_ax, v_ax;
    bimproj::plane_basis(n, &u_ax, &v_ax);
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    const Eigen::Vector3d o = s.polygon.vertices[0];
    for (size_t k = 0; k < s.polygon.ring_end(0); ++k) {
      const Eigen::Vector3d d = s.polygon.vertices[k] - o;
      umin = std::min(umin, u_ax.dot(d)), umax = std::max(umax, u_ax.dot(d));
      vmin = std::min(vmin, v_ax.dot(d)), vmax = std::max(vmax, v_ax.dot(d));
    }
    const double a = umin + 0.2 * u(rng[0]) * (umax - umin), b = umax - 0.2 * u(rng[0]) * (umax - umin);
    const double c = vmin + 0.05 * (vmax - vmin), e = vmax - 0.05 * (vmax - vmin);
    const Eigen::Vector3d noisy_n =
        (Eigen::AngleAxisd(ang(*rng), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(ang(*rng), u_ax) * n).normalized();
    const double dn = off(*rng);
    bimproj::DetectedPlane p;
    std::vector<Eigen::Vector3d> hull = {o + a * u_ax + c * v_ax, o + b * u_ax + c * v_ax, o + b * u_ax + e * v_ax,
                                         o + a * u_ax + e * v_ax};
    Eigen::Vector3d cen = Eigen::Vector3d::Zero();
    for (auto& h : hull) {
      h += dn * n;
      cen += h / 4.0;
    }
    p.centroid = T_map_bim * cen;
    p.normal = T_map_bim.linear() * noisy_n;
    p.offset = p.normal.dot(p.centroid);
    for (const auto& h : hull) p.hull.push_back(T_map_bim * h);
    p.area = (b - a) * (e - c);
    p.num_inliers = static_cast<size_t>(p.area * 300);
    const bool vertical = std::abs(n.z()) < 0.1;
    p.orientation = vertical ? bimproj::kPlaneVertical : bimproj::kPlaneHorizontal;
    p.label = vertical ? BIMPROJ_LABEL_WALL : s.label;
    for (size_t r = 1; r < s.polygon.ring_count(); ++r)
      p.opening_mask |= bimproj::opening_bit(
          s.polygon.vertices[s.polygon.ring_begin(r)].z() < 0.2 ? bimproj::kOpeningDoor : bimproj::kOpeningWindow);
    out.push_back(p);
  }
  // Clutter: two furniture-like vertical planes that are in no BIM surface.
  for (int k = 0; k < 2 && out.size() < want + 2; ++k) {
    bimproj::DetectedPlane p = out[k];
    const Eigen::Vector3d shift = p.normal * (1.3 + k);
    p.centroid += shift;
    for (auto& h : p.hull) h += shift;
    p.offset = p.normal.dot(p.centroid);
    out.push_back(p);
  }
  return out;
}

struct Run {
  double median_s = 0;
  int outcome = -1;
  double err_m = 0, err_deg = 0;
  bimproj::AlignmentResult res;
};

Run run(const std::vector<bimproj::DetectedPlane>& planes, const bimproj::SiteMap& site,
        const bimproj::AlignmentSettings& s, const Eigen::Isometry3d& T_bim_map, int reps) {
  Run r;
  std::vector<double> t;
  for (int k = 0; k < reps; ++k) {
    auto t0 = std::chrono::steady_clock::now();
    bimproj::align_planes(planes, site, s, &r.res);
    t.push_back(benchsynth::seconds_since(t0));
  }
  r.median_s = benchsynth::median(t);
  r.outcome = r.res.outcome;
  if (r.res.best.valid) {
    double a, d;
    bimproj::transform_distance(r.res.best.T_bim_map, T_bim_map, &a, &d);
    r.err_m = d, r.err_deg = a * 180 / M_PI;
  }
  return r;
}

void print(const char* name, const Run& r, bool comma) {
  const auto& M = r.res.metrics;
  std::printf(
      " \"%s\": {\"median_ms\": %.3f, \"outcome\": %d, \"pose_error_m\": %.4f, \"pose_error_deg\": %.4f, \"score\": "
      "%.2f, "
      "\"runner_up_score\": %.2f, \"hypotheses\": %zu, \"detected\": %zu, \"matched\": %zu, \"ratio\": %.3f, "
      "\"distance_mean_m\": %.4f, \"distance_rmse_m\": %.4f, \"distance_max_m\": %.4f, \"normal_mean_deg\": %.3f, "
      "\"normal_rmse_deg\": %.3f, \"normal_max_deg\": %.3f}%s\n",
      name, r.median_s * 1e3, r.outcome, r.err_m, r.err_deg, r.res.best.score,
      r.res.second.valid ? r.res.second.score : 0.0, r.res.hypotheses, M.detected, M.matched, M.ratio, M.dist_mean,
      M.dist_rmse, M.dist_max, M.normal_mean * 180 / M_PI, M.normal_rmse * 180 / M_PI, M.normal_max * 180 / M_PI,
      comma ? "," : "");
}

}  // namespace

int main() {
  bimproj::SiteMap site;
  benchsynth::building(&site, 10, 5);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI), off(-20, 20);
  Eigen::Isometry3d T_bim_map = synth::pose_xyz_yaw(2012 + off(rng), 3005 + off(rng), 0.1, yaw(rng));
  const auto planes = observe(site, T_bim_map.inverse(), 48, &rng);
  bimproj::AlignmentSettings ours;
  bimproj::AlignmentSettings infinite = ours;
  infinite.extent_tolerance = 1e4;  // overlap tests always pass: infinite planes
  infinite.min_overlap = 0.0;
  const Run a = run(planes, site, ours, T_bim_map, 21);
  const Run b = run(planes, site, infinite, T_bim_map, 3);
  bimproj::AlignmentSettings unverified = ours;
  unverified.verify = 0;  // decided on the S margin alone: what the point-level verification costs
  const Run c = run(planes, site, unverified, T_bim_map, 21);
  if (a.outcome != bimproj::kAligned) std::fprintf(stderr, "bench_alignment: %s\n", a.res.reason.c_str());
  std::printf("{\"map_planes\": %zu, \"site_surfaces\": %zu, \"target_ms\": 20,\n", planes.size(),
              site.surfaces().size());
  print("bimproj", a, true);
  print("pair_ransac_infinite_planes", b, true);
  print("bimproj_unverified", c, false);
  std::printf("}\n");
  return 0;
}

// SPDX-License-Identifier: Apache-2.0
// Plane segmentation of a 1M-point map (3 x 3 rooms, sigma = 2 cm): ours against PCL's plain
// SACSegmentation loop, same cloud, same run, one core. Prints one JSON object.
// `--write-cloud PATH` writes the same cloud and its ground truth instead (for the Open3D peer
// in bench_plane_open3d.py, which has no C++ package on Debian 12).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "bench_perception_common.hpp"
#include "perception/plane_segmentation.hpp"

struct PclPlane {
  double n[3];
  double d;
  size_t inliers;
};
std::vector<PclPlane> pcl_sac_loop(const std::vector<float>& xyz, double threshold, int max_iterations, size_t min_inliers,
                                   size_t max_planes, double stop_fraction);

namespace {

struct Acc {
  int recovered = 0;  // GT surfaces with a plane within 2 cm / 2 degrees
  double dist_sum = 0, ang_sum = 0;
};

// For each ground-truth surface: the plane (n, d with n.p = d) nearest to it among those
// whose normal is within 2 degrees (sign ignored: PCL normals are unoriented).
template <class Planes>
Acc accuracy(const bimproj::SiteMap& site, const Planes& planes) {
  Acc a;
  for (const auto& s : site.surfaces()) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < s.polygon.ring_end(0); ++k) c += s.polygon.vertices[k];
    c /= double(s.polygon.ring_end(0));
    c -= Eigen::Vector3d(2000, 3000, 0);  // the cloud is in a local frame
    double bd = 1e9, ba = 0;
    for (const auto& [n, d] : planes) {
      const double cosang = std::abs(n.dot(s.plane.normal));
      if (cosang < std::cos(2.0 * M_PI / 180)) continue;
      const double dist = std::abs(n.dot(c) - d);
      if (dist < bd) bd = dist, ba = std::acos(std::min(1.0, cosang));
    }
    if (bd <= 0.02) {
      ++a.recovered;
      a.dist_sum += bd;
      a.ang_sum += ba;
    }
  }
  return a;
}

// Layout (little endian): "BPCLOUD1", u64 points, u64 surfaces, f64 distance_threshold,
// f64 min_inliers, f32 xyz[points][3], then per surface f64 normal[3], f64 centroid[3] in the
// cloud's local frame.
int write_cloud(const char* path, const std::vector<float>& pts, const bimproj::SiteMap& site,
                const bimproj::PlaneSegmentationSettings& s) {
  FILE* f = std::fopen(path, "wb");
  if (!f) {
    std::perror(path);
    return 1;
  }
  const uint64_t n = pts.size() / 3, m = site.surfaces().size();
  std::fwrite("BPCLOUD1", 1, 8, f);
  std::fwrite(&n, 8, 1, f);
  std::fwrite(&m, 8, 1, f);
  std::fwrite(&s.distance_threshold, 8, 1, f);
  std::fwrite(&s.min_inliers, 8, 1, f);
  std::fwrite(pts.data(), sizeof(float), pts.size(), f);
  for (const auto& sf : site.surfaces()) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < sf.polygon.ring_end(0); ++k) c += sf.polygon.vertices[k];
    c /= double(sf.polygon.ring_end(0));
    c -= Eigen::Vector3d(2000, 3000, 0);
    const double rec[6] = {sf.plane.normal.x(), sf.plane.normal.y(), sf.plane.normal.z(), c.x(), c.y(), c.z()};
    std::fwrite(rec, 8, 6, f);
  }
  return std::fclose(f) == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  // --ours-only: skip the (slow) PCL peer, for profiling; `make bench` runs both.
  const bool ours_only = argc > 1 && std::string(argv[1]) == "--ours-only";
  bimproj::SiteMap site;
  benchsynth::building(&site, 3, 3);
  Eigen::Isometry3d T_local_bim = Eigen::Isometry3d::Identity();
  T_local_bim.translation() = Eigen::Vector3d(-2000, -3000, 0);
  std::vector<float> pts = synth::sample(site, T_local_bim, 1.0, 0.02, 1);
  // Scale the density so the map has 1M points.
  const double density = 1e6 / (pts.size() / 3.0);
  pts = synth::sample(site, T_local_bim, density, 0.02, 1);
  const size_t n = pts.size() / 3;

  bimproj::PlaneSegmentationSettings s;
  if (argc > 2 && std::string(argv[1]) == "--write-cloud") return write_cloud(argv[2], pts, site, s);
  std::vector<double> ours_t;
  std::vector<bimproj::DetectedPlane> planes;
  for (int r = 0; r < 5; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    bimproj::Error e = bimproj::segment_planes(pts.data(), nullptr, n, s, &planes, nullptr, nullptr);
    ours_t.push_back(benchsynth::seconds_since(t0));
    if (e) {
      std::fprintf(stderr, "segmentation failed: %s\n", e.message.c_str());
      return 1;
    }
  }
  std::vector<std::pair<Eigen::Vector3d, double>> ours_nd;
  for (const auto& p : planes) ours_nd.push_back({p.normal, p.offset});
  const Acc ours_acc = accuracy(site, ours_nd);

  std::vector<double> pcl_t;
  std::vector<PclPlane> pp;
  for (int r = 0; r < (ours_only ? 0 : 2); ++r) {
    auto t0 = std::chrono::steady_clock::now();
    pp = pcl_sac_loop(pts, s.distance_threshold, 200, static_cast<size_t>(s.min_inliers), 80, 0.03);
    pcl_t.push_back(benchsynth::seconds_since(t0));
  }
  std::vector<std::pair<Eigen::Vector3d, double>> pcl_nd;
  for (const auto& p : pp) pcl_nd.push_back({Eigen::Vector3d(p.n[0], p.n[1], p.n[2]), -p.d});
  const Acc pcl_acc = accuracy(site, pcl_nd);
  const size_t gt = site.surfaces().size();
  std::printf(
      "{\"points\": %zu, \"ground_truth_surfaces\": %zu, \"noise_sigma_m\": 0.02, \"target_s\": 0.5,\n"
      " \"bimproj\": {\"median_s\": %.4f, \"runs\": %zu, \"planes\": %zu, \"recovered\": %d, \"recall\": %.3f, "
      "\"mean_offset_error_m\": %.5f, \"mean_normal_error_deg\": %.4f},\n"
      " \"pcl_sac_loop\": {\"median_s\": %.4f, \"runs\": %zu, \"planes\": %zu, \"recovered\": %d, \"recall\": %.3f, "
      "\"mean_offset_error_m\": %.5f, \"mean_normal_error_deg\": %.4f, \"max_iterations\": 200, \"note\": "
      "\"plain loop: coplanar surfaces of different rooms come out as one plane\"}}\n",
      n, gt, benchsynth::median(ours_t), ours_t.size(), planes.size(), ours_acc.recovered, double(ours_acc.recovered) / gt,
      ours_acc.recovered ? ours_acc.dist_sum / ours_acc.recovered : 0.0,
      ours_acc.recovered ? ours_acc.ang_sum / ours_acc.recovered * 180 / M_PI : 0.0, benchsynth::median(pcl_t), pcl_t.size(),
      pp.size(), pcl_acc.recovered, double(pcl_acc.recovered) / gt,
      pcl_acc.recovered ? pcl_acc.dist_sum / pcl_acc.recovered : 0.0,
      pcl_acc.recovered ? pcl_acc.ang_sum / pcl_acc.recovered * 180 / M_PI : 0.0);
  return 0;
}

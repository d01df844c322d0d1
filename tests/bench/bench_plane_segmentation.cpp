// SPDX-License-Identifier: Apache-2.0
// Plane segmentation of a 1M-point map (3 x 3 rooms, sigma = 2 cm): ours against PCL's plain
// SACSegmentation loop and PCL's RegionGrowing (normals, growing, one plane fit per region), same
// cloud, same run, one core. Prints one JSON object.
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
std::vector<PclPlane> pcl_sac_loop(const std::vector<float>& xyz, double threshold, int max_iterations,
                                   size_t min_inliers, size_t max_planes, double stop_fraction);
std::vector<PclPlane> pcl_region_growing(const std::vector<float>& xyz, int k_normals, int k_growing, double angle_rad,
                                         double curvature, size_t min_inliers);

namespace {

struct Acc {
  int recovered = 0;  // GT surfaces with a plane within 2 cm / 2 degrees
  double dist_sum = 0, ang_sum = 0;
  int matched = 0;  // planes within 2 degrees and 2 cm (at its centroid) of some GT surface
  size_t planes = 0;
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
  // Precision: a plane that explains no GT surface is a false detection.
  for (const auto& [n, d] : planes) {
    ++a.planes;
    for (const auto& s : site.surfaces()) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (size_t k = 0; k < s.polygon.ring_end(0); ++k) c += s.polygon.vertices[k];
      c /= double(s.polygon.ring_end(0));
      c -= Eigen::Vector3d(2000, 3000, 0);
      if (std::abs(n.dot(s.plane.normal)) >= std::cos(2.0 * M_PI / 180) && std::abs(n.dot(c) - d) <= 0.02) {
        ++a.matched;
        break;
      }
    }
  }
  return a;
}

// One method's JSON fields: timing and quality against the ground truth.
std::string method_json(const std::vector<double>& t, const Acc& a, size_t gt) {
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "\"median_s\": %.4f, \"runs\": %zu, \"planes\": %zu, \"recovered\": %d, \"recall\": %.3f, "
                "\"precision\": %.3f, \"mean_offset_error_m\": %.5f, \"mean_normal_error_deg\": %.4f",
                benchsynth::median(t), t.size(), a.planes, a.recovered, double(a.recovered) / gt,
                a.planes ? double(a.matched) / a.planes : 0.0, a.recovered ? a.dist_sum / a.recovered : 0.0,
                a.recovered ? a.ang_sum / a.recovered * 180 / M_PI : 0.0);
  return buf;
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

  // Region growing with our thresholds: smoothness = our normal angle, curvature = our
  // max_curvature, smallest region = our min_inliers. k = 30 neighbours for the normals (at
  // ~3 cm spacing a ~10 cm patch, our normal-field voxel) and for the growing.
  const int k_normals = 30, k_growing = 30;
  std::vector<double> rg_t;
  std::vector<PclPlane> rp;
  for (int r = 0; r < (ours_only ? 0 : 2); ++r) {
    auto t0 = std::chrono::steady_clock::now();
    rp = pcl_region_growing(pts, k_normals, k_growing, s.normal_angle, s.max_curvature,
                            static_cast<size_t>(s.min_inliers));
    rg_t.push_back(benchsynth::seconds_since(t0));
  }
  std::vector<std::pair<Eigen::Vector3d, double>> rg_nd;
  for (const auto& p : rp) rg_nd.push_back({Eigen::Vector3d(p.n[0], p.n[1], p.n[2]), -p.d});
  const Acc rg_acc = accuracy(site, rg_nd);

  const size_t gt = site.surfaces().size();
  const double ours_med = std::max(benchsynth::median(ours_t), 1e-9);
  std::printf(
      "{\"points\": %zu, \"ground_truth_surfaces\": %zu, \"noise_sigma_m\": 0.02, \"target_s\": 0.5,\n"
      " \"quality_note\": \"recall: share of GT surfaces with a plane within 2 deg and 2 cm at the surface centroid; "
      "precision: share of planes within 2 deg and 2 cm of some GT surface\",\n"
      " \"bimproj\": {%s},\n"
      " \"pcl_sac_loop\": {%s, \"max_iterations\": 200, \"note\": "
      "\"plain loop: coplanar surfaces of different rooms come out as one plane\"},\n"
      " \"pcl_region_growing\": {%s, \"k_normals\": %d, \"k_growing\": %d, \"smoothness_rad\": %.3f, "
      "\"curvature_threshold\": %.3f, \"min_cluster_size\": %d, \"note\": \"NormalEstimation + RegionGrowing + one "
      "least-squares plane per region (computePointNormal)\"},\n"
      " \"ratio_pcl_sac_loop_over_bimproj\": %.2f, \"ratio_pcl_region_growing_over_bimproj\": %.2f}\n",
      n, gt, method_json(ours_t, ours_acc, gt).c_str(), method_json(pcl_t, pcl_acc, gt).c_str(),
      method_json(rg_t, rg_acc, gt).c_str(), k_normals, k_growing, s.normal_angle, s.max_curvature,
      static_cast<int>(s.min_inliers), benchsynth::median(pcl_t) / ours_med, benchsynth::median(rg_t) / ours_med);
  return 0;
}

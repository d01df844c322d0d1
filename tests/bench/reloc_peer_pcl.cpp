// SPDX-License-Identifier: Apache-2.0
// PCL peers of the re-localisation benchmark (tests/bench/bench_relocalization.py drives it):
// GICP (pcl::GeneralizedIterativeClosestPoint) and point-to-plane ICP
// (pcl::IterativeClosestPointWithNormals, the target's normals being the BIM surfaces' own),
// each registering a static scan (base frame) to the dense point sampling of the BIM surfaces,
// from the same priors as bimproj. Not a bench_* program: it needs the driver's files.
//
//   reloc_peer_pcl [--gicp-voxel M] [--gicp-max-corr M] [--icp-voxel M] [--icp-max-corr M]
//                  [--iterations N] TARGET CASE... > lines
//
// TARGET: "BPRLTGT1", uint64 N, float32 N x (xyz, normal). CASE: "BPRLCAS1", uint64 N,
// uint64 K, float32 N x xyz, float64 K x 16 (row-major T_bim_base priors). Prints one JSON
// object per line per case, method and prior: the registration time (source voxel filter +
// align; the target's search tree and covariances are built once, before any timed run, by an
// untimed warm-up) and the estimate. One thread (OMP_NUM_THREADS=1 from the driver).
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>

namespace {

// Source voxel filter and correspondence gate per method [m]: the fastest setting that kept
// every run converged (GICP), the most accurate (point-to-plane ICP), of voxel 0.1 / 0.2 x gate
// 0.2 / 0.3 / 0.5 / 1.0 tried on the lab and the cluttered lab (1024 columns, 1.5 cm).
struct Params {
  double gicp_voxel = 0.2;
  double gicp_max_corr = 0.3;
  double icp_voxel = 0.1;
  double icp_max_corr = 0.2;
  int iterations = 50;
  double transformation_eps = 1e-8;
};

std::vector<char> slurp(const char* path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(std::string("cannot open ") + path);
  return std::vector<char>(std::istreambuf_iterator<char>(f), {});
}

template <class T>
T at(const std::vector<char>& b, size_t off) {
  if (off + sizeof(T) > b.size()) throw std::runtime_error("file too short");
  T v;
  std::memcpy(&v, b.data() + off, sizeof(T));
  return v;
}

struct Case {
  std::vector<float> xyz;
  std::vector<Eigen::Matrix4f> priors;
};

Case read_case(const char* path) {
  auto b = slurp(path);
  if (b.size() < 24 || std::memcmp(b.data(), "BPRLCAS1", 8) != 0) throw std::runtime_error("not a BPRLCAS1 file");
  const auto n = at<uint64_t>(b, 8), k = at<uint64_t>(b, 16);
  Case c;
  if (b.size() != 24 + n * 12 + k * 128) throw std::runtime_error("BPRLCAS1 size mismatch");
  c.xyz.resize(n * 3);
  std::memcpy(c.xyz.data(), b.data() + 24, n * 12);
  for (uint64_t i = 0; i < k; ++i) {
    Eigen::Matrix4f T;
    for (int r = 0; r < 4; ++r)
      for (int q = 0; q < 4; ++q) T(r, q) = static_cast<float>(at<double>(b, 24 + n * 12 + i * 128 + (r * 4 + q) * 8));
    c.priors.push_back(T);
  }
  return c;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void emit(size_t case_i, const char* method, size_t trial, double ms, bool converged, double fitness,
          const Eigen::Matrix4f& T, size_t points) {
  std::printf(
      "{\"case\": %zu, \"method\": \"%s\", \"trial\": %zu, \"ms\": %.4f, \"converged\": %s, \"fitness\": %.6g, "
      "\"source_points\": %zu, \"T\": [",
      case_i, method, trial, ms, converged ? "true" : "false", fitness, points);
  for (int r = 0; r < 4; ++r)
    for (int q = 0; q < 4; ++q) std::printf("%s%.9g", (r || q) ? ", " : "", static_cast<double>(T(r, q)));
  std::printf("]}\n");
  std::fflush(stdout);
}

template <class P>
typename pcl::PointCloud<P>::Ptr to_cloud(const std::vector<float>& xyz) {
  typename pcl::PointCloud<P>::Ptr raw(new pcl::PointCloud<P>);
  raw->resize(xyz.size() / 3);
  for (size_t i = 0; i < raw->size(); ++i) {
    P p{};
    p.x = xyz[3 * i];
    p.y = xyz[3 * i + 1];
    p.z = xyz[3 * i + 2];
    (*raw)[i] = p;
  }
  return raw;
}

template <class P>
typename pcl::PointCloud<P>::Ptr downsample(const typename pcl::PointCloud<P>::Ptr& raw, double voxel) {
  typename pcl::PointCloud<P>::Ptr out(new pcl::PointCloud<P>);
  pcl::VoxelGrid<P> vg;
  vg.setLeafSize(voxel, voxel, voxel);
  vg.setInputCloud(raw);
  vg.filter(*out);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  Params prm;
  int first = 1;
  for (; first + 1 < argc && std::strncmp(argv[first], "--", 2) == 0; first += 2) {
    const std::string opt = argv[first];
    if (opt == "--gicp-voxel") prm.gicp_voxel = std::stod(argv[first + 1]);
    else if (opt == "--gicp-max-corr") prm.gicp_max_corr = std::stod(argv[first + 1]);
    else if (opt == "--icp-voxel") prm.icp_voxel = std::stod(argv[first + 1]);
    else if (opt == "--icp-max-corr") prm.icp_max_corr = std::stod(argv[first + 1]);
    else if (opt == "--iterations") prm.iterations = std::stoi(argv[first + 1]);
    else break;
  }
  if (argc - first < 2 || std::strncmp(argv[first], "--", 2) == 0) {
    std::fprintf(stderr,
                 "usage: %s [--gicp-voxel M] [--gicp-max-corr M] [--icp-voxel M] [--icp-max-corr M] [--iterations N] "
                 "TARGET CASE...\n",
                 argv[0]);
    return 2;
  }
  try {
    auto tb = slurp(argv[first]);
    if (tb.size() < 16 || std::memcmp(tb.data(), "BPRLTGT1", 8) != 0) throw std::runtime_error("not a BPRLTGT1 file");
    const auto nt = at<uint64_t>(tb, 8);
    if (tb.size() != 16 + nt * 24) throw std::runtime_error("BPRLTGT1 size mismatch");
    std::vector<float> t6(nt * 6);
    std::memcpy(t6.data(), tb.data() + 16, nt * 24);
    pcl::PointCloud<pcl::PointXYZ>::Ptr tgt(new pcl::PointCloud<pcl::PointXYZ>);
    pcl::PointCloud<pcl::PointNormal>::Ptr tgtn(new pcl::PointCloud<pcl::PointNormal>);
    tgt->resize(nt);
    tgtn->resize(nt);
    for (size_t i = 0; i < nt; ++i) {
      const float* r = &t6[6 * i];
      (*tgt)[i] = pcl::PointXYZ(r[0], r[1], r[2]);
      pcl::PointNormal pn;
      pn.x = r[0], pn.y = r[1], pn.z = r[2];
      pn.normal_x = r[3], pn.normal_y = r[4], pn.normal_z = r[5];
      pn.curvature = 0;
      (*tgtn)[i] = pn;
    }
    pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
    gicp.setInputTarget(tgt);
    gicp.setMaxCorrespondenceDistance(prm.gicp_max_corr);
    gicp.setMaximumIterations(prm.iterations);
    gicp.setTransformationEpsilon(prm.transformation_eps);
    pcl::IterativeClosestPointWithNormals<pcl::PointNormal, pcl::PointNormal> icp;
    icp.setInputTarget(tgtn);
    icp.setMaxCorrespondenceDistance(prm.icp_max_corr);
    icp.setMaximumIterations(prm.iterations);
    icp.setTransformationEpsilon(prm.transformation_eps);
    bool warm = false;
    for (int a = first + 1; a < argc; ++a) {
      const size_t ci = static_cast<size_t>(a - first - 1);
      const Case c = read_case(argv[a]);
      const auto raw = to_cloud<pcl::PointXYZ>(c.xyz);  // input handling, untimed
      const auto rawn = to_cloud<pcl::PointNormal>(c.xyz);
      if (!warm && !c.priors.empty()) {  // target kd-trees and GICP target covariances, untimed
        pcl::PointCloud<pcl::PointXYZ> o1;
        gicp.setInputSource(downsample<pcl::PointXYZ>(raw, prm.gicp_voxel));
        gicp.align(o1, c.priors[0]);
        pcl::PointCloud<pcl::PointNormal> o2;
        icp.setInputSource(downsample<pcl::PointNormal>(rawn, prm.icp_voxel));
        icp.align(o2, c.priors[0]);
        warm = true;
      }
      for (size_t k = 0; k < c.priors.size(); ++k) {
        pcl::PointCloud<pcl::PointXYZ> out;
        auto t0 = std::chrono::steady_clock::now();
        auto src = downsample<pcl::PointXYZ>(raw, prm.gicp_voxel);
        gicp.setInputSource(src);
        gicp.align(out, c.priors[k]);
        const double ms = ms_since(t0);
        emit(ci, "pcl_gicp", k, ms, gicp.hasConverged(), gicp.getFitnessScore(prm.gicp_max_corr),
             gicp.getFinalTransformation(), src->size());
      }
      for (size_t k = 0; k < c.priors.size(); ++k) {
        pcl::PointCloud<pcl::PointNormal> out;
        auto t0 = std::chrono::steady_clock::now();
        auto src = downsample<pcl::PointNormal>(rawn, prm.icp_voxel);
        icp.setInputSource(src);
        icp.align(out, c.priors[k]);
        const double ms = ms_since(t0);
        emit(ci, "pcl_icp_point_to_plane", k, ms, icp.hasConverged(), icp.getFitnessScore(prm.icp_max_corr),
             icp.getFinalTransformation(), src->size());
      }
    }
    for (int m = 0; m < 2; ++m)
      std::printf(
          "{\"params\": {\"%s\": {\"source_voxel_m\": %g, \"max_correspondence_m\": %g, \"max_iterations\": %d, "
          "\"transformation_epsilon\": %g, \"target_points\": %zu, \"version\": \"%s\"}}}\n",
          m ? "pcl_icp_point_to_plane" : "pcl_gicp", m ? prm.icp_voxel : prm.gicp_voxel,
          m ? prm.icp_max_corr : prm.gicp_max_corr, prm.iterations, prm.transformation_eps, static_cast<size_t>(nt),
          PCL_VERSION_PRETTY);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "reloc_peer_pcl: %s\n", e.what());
    return 1;
  }
  return 0;
}

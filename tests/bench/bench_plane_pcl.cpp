// SPDX-License-Identifier: Apache-2.0
// PCL's plain SACSegmentation loop (the peer of bench_plane_segmentation): segment the
// largest plane, remove its inliers, repeat. Kept in its own TU: PCL headers compile slowly.
#include <cstdint>
#include <vector>

#include <pcl/ModelCoefficients.h>
#include <pcl/filters/extract_indices.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/sac_segmentation.h>

struct PclPlane {
  double n[3];
  double d;  // n . p + d = 0 (PCL convention)
  size_t inliers;
};

std::vector<PclPlane> pcl_sac_loop(const std::vector<float>& xyz, double threshold, int max_iterations,
                                   size_t min_inliers, size_t max_planes, double stop_fraction) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->resize(xyz.size() / 3);
  for (size_t i = 0; i < cloud->size(); ++i) (*cloud)[i] = pcl::PointXYZ(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  const size_t n0 = cloud->size();
  pcl::SACSegmentation<pcl::PointXYZ> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_PLANE);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(threshold);
  seg.setMaxIterations(max_iterations);
  std::vector<PclPlane> out;
  pcl::ExtractIndices<pcl::PointXYZ> extract;
  while (cloud->size() > stop_fraction * n0 && out.size() < max_planes) {
    pcl::ModelCoefficients coef;
    pcl::PointIndices::Ptr inl(new pcl::PointIndices);
    seg.setInputCloud(cloud);
    seg.segment(*inl, coef);
    if (inl->indices.size() < min_inliers || coef.values.size() != 4) break;
    out.push_back({{coef.values[0], coef.values[1], coef.values[2]}, coef.values[3], inl->indices.size()});
    pcl::PointCloud<pcl::PointXYZ>::Ptr rest(new pcl::PointCloud<pcl::PointXYZ>);
    extract.setInputCloud(cloud);
    extract.setIndices(inl);
    extract.setNegative(true);
    extract.filter(*rest);
    cloud.swap(rest);
  }
  return out;
}

// PCL's region growing (the strongest PCL peer: it separates coplanar surfaces of different
// rooms, as ours does): normals from pcl::NormalEstimation over the k nearest neighbours,
// pcl::RegionGrowing with our normal-angle and curvature thresholds and smallest plane, then one
// least-squares plane per region (pcl::computePointNormal, the PCA fit PCL itself uses).
#include <pcl/features/normal_3d.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/region_growing.h>

std::vector<PclPlane> pcl_region_growing(const std::vector<float>& xyz, int k_normals, int k_growing, double angle_rad,
                                         double curvature, size_t min_inliers) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->resize(xyz.size() / 3);
  for (size_t i = 0; i < cloud->size(); ++i) (*cloud)[i] = pcl::PointXYZ(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  pcl::search::Search<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setSearchMethod(tree);
  ne.setInputCloud(cloud);
  ne.setKSearch(k_normals);
  ne.compute(*normals);
  pcl::RegionGrowing<pcl::PointXYZ, pcl::Normal> rg;
  rg.setMinClusterSize(static_cast<pcl::uindex_t>(min_inliers));
  rg.setMaxClusterSize(static_cast<pcl::uindex_t>(cloud->size()));
  rg.setSearchMethod(tree);
  rg.setNumberOfNeighbours(k_growing);
  rg.setInputCloud(cloud);
  rg.setInputNormals(normals);
  rg.setSmoothnessThreshold(static_cast<float>(angle_rad));
  rg.setCurvatureThreshold(static_cast<float>(curvature));
  std::vector<pcl::PointIndices> clusters;
  rg.extract(clusters);
  std::vector<PclPlane> out;
  for (const auto& c : clusters) {
    Eigen::Vector4f plane;
    float curv = 0;
    if (!pcl::computePointNormal(*cloud, c.indices, plane, curv)) continue;
    out.push_back({{plane[0], plane[1], plane[2]}, plane[3], c.indices.size()});
  }
  return out;
}

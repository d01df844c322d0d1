// SPDX-License-Identifier: Apache-2.0
// The plane arithmetic every segmentation stage shares (DESIGN.md §4): first and second
// moments of a point set, and the PCA plane they give. Kept as sums, not means, so voxels and
// regions merge by adding, and every stage accumulates in the same order and type (double):
// the segmenter's output is reproducible to the bit.
#pragma once

#include <algorithm>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

namespace bimproj::segmentation {

struct Moments {
  double n = 0;
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  Eigen::Matrix3d q = Eigen::Matrix3d::Zero();
  void add(const Eigen::Vector3d& p) {
    n += 1;
    s += p;
    q += p * p.transpose();
  }
  void add(const Moments& o) {
    n += o.n;
    s += o.s;
    q += o.q;
  }
  Eigen::Vector3d mean() const { return s / n; }
  /// Plane fit: normal = smallest eigenvector; returns surface variation l0 / sum.
  double fit(Eigen::Vector3d* normal, Eigen::Vector3d* mean_out, Eigen::Vector3d* ev = nullptr) const {
    const Eigen::Vector3d m = s / n;
    const Eigen::Matrix3d cov = q / n - m * m.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(cov);
    *normal = es.eigenvectors().col(0).normalized();
    *mean_out = m;
    if (ev) *ev = es.eigenvalues();
    const double tot = es.eigenvalues().sum();
    return tot > 0 ? std::max(0.0, es.eigenvalues()(0)) / tot : 1.0;
  }
};

/// A plane n . p = d through c, in the voxel grid's origin-relative coordinates.
struct PlaneFit {
  Eigen::Vector3d n, c;
  double d;
};

}  // namespace bimproj::segmentation

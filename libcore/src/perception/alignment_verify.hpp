// SPDX-License-Identifier: Apache-2.0
// The alignment's verification (DESIGN.md §4.3; decides, S stays the reported score): every
// hypothesis is checked by where the map's observed plane area lands in the BIM, on a surface
// of compatible normal (support) or not (contradiction: free space, behind a wall, in a door or
// window opening); then the hypotheses are ranked by that net evidence, S breaking ties.
// Internal to perception/alignment*.cpp.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "perception/alignment_heights.hpp"
#include "perception/alignment_scene.hpp"

namespace bimproj::align {

/// Even-odd over the first `nrings` of `rings` (outer first, then holes): inside the outer ring
/// and outside every hole; else within `tol` of an edge.
bool in_rings(const std::vector<std::vector<Eigen::Vector2d>>& rings, size_t nrings, const Eigen::Vector2d& p,
              double tol);

class Verifier {
 public:
  /// Samples the observed area of the scene's map walls, floors and ceilings.
  explicit Verifier(const Scene& scene);

  /// The evidence of `p` from at most `max_per_plane` samples per plane (the rest weighed alike).
  Evidence verify(const Pose& p, size_t max_per_plane) const;
  /// The map wall/floor/ceiling area the samples stand for [m^2].
  double observed_area() const { return observed_area_; }

 private:
  // A BIM surface as the verification sees it: its plane and its rings in the plane's 2-D basis.
  struct BimPatch {
    Eigen::Vector3d n, o, u, v;
    double d;
    Eigen::Vector2d lo, hi;                           // 2-D bounds of the outer ring
    std::vector<std::vector<Eigen::Vector2d>> rings;  // outer first, then holes
  };
  // Observed area of one map plane: samples in the map frame, each standing for `w` m^2.
  struct MapSamples {
    size_t idx;
    Eigen::Vector3d n, c;
    double w;
    double reach;      // largest sample distance from c [m]
    bool extent_only;  // a hull given by hand: where its points were is unknown, so it cannot contradict an opening
    std::vector<Eigen::Vector3d> pts;
  };

  const Scene& scene_;
  std::vector<BimPatch> patches_;
  // Patches by normal: kBins azimuth bins of the (near-)vertical ones, then up, down, other.
  std::vector<std::vector<uint32_t>> patch_bins_;
  std::vector<MapSamples> samples_;
  double observed_area_ = 0;
};

/// verify = 1: the evidence of every hypothesis (a coarse pass over all, every sample on the
/// strongest verify_full, and inside a zone on its strongest verify_full too), plus semantic_area
/// against each hand-given wall whose opening mask disagrees; `observed_area` set. Then (either
/// way) sorts `full` best first: by net evidence when verified, by S otherwise or on a tie.
void verify_and_rank(const Scene& scene, std::vector<Hypothesis>* full, double* observed_area);

}  // namespace bimproj::align

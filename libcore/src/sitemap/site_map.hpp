// SPDX-License-Identifier: Apache-2.0
// The site map: BIM surfaces (planar polygons with labels and GUIDs) and the triangle
// mesh, in the bim frame. See DESIGN.md §3.5 and docs in bimproj.h.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/error.hpp"
#include "geometry/polygon.hpp"

namespace bimproj {

struct Surface {
  std::string guid;
  std::string ifc_class;
  int label = BIMPROJ_LABEL_OTHER;
  Polygon3 polygon;
  Plane plane;
  double area = 0.0;  ///< outer ring area [m^2]
};

struct Mesh {
  std::vector<double> vertices;            ///< xyz interleaved, bim [m]
  std::vector<uint32_t> triangles;         ///< 3 per triangle
  std::vector<uint32_t> triangle_element;  ///< empty or one per triangle
  std::vector<std::string> element_guids;
};

class SiteMap {
 public:
  /// Adds a surface after validating it; `plane_tol` is the planarity gate [m].
  Error add_surface(Surface s, double plane_tol, size_t* index);
  Error set_mesh(Mesh m);

  const std::vector<Surface>& surfaces() const { return surfaces_; }
  const Mesh& mesh() const { return mesh_; }
  const std::string& source() const { return source_; }
  void set_source(std::string s) { source_ = std::move(s); }

  /// Nearest surface among labels in `label_mask` (0 = all).
  bool nearest_surface(const Eigen::Vector3d& p, uint32_t label_mask, size_t* index, double* distance) const;

  /// 64-bit content hash (FNV-1a over the serialised payload).
  uint64_t content_hash() const;

  /// Serialisation (format described in site_map_io.cpp).
  std::vector<uint8_t> serialize() const;
  static Error deserialize(const uint8_t* data, size_t size, SiteMap* out);

  Error save(const std::string& path) const;
  static Error load(const std::string& path, SiteMap* out);

 private:
  std::string payload() const;

  std::string source_;
  std::vector<Surface> surfaces_;
  Mesh mesh_;
};

/// Planarity tolerance used when re-validating surfaces read from a file [m]. Loose,
/// because the writer already applied its own (tighter) gate.
constexpr double kLoadPlaneTol = 0.05;

}  // namespace bimproj

// SPDX-License-Identifier: Apache-2.0
// Base objects and layout geometry (paper §3.1.1 and eq. 2): for each projection object,
// the candidate elements it touches or intersects, the face of each that carries it, the
// object's outline projected onto that face, and the marks drawn on site.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/error.hpp"
#include "planning/planar.hpp"
#include "planning/scene.hpp"
#include "planning/settings.hpp"

namespace bimproj::planning {

/// Status of one projection object after the base search. Values equal BIMPROJ_OBJECT_*.
enum ObjectStatus : int { kObjectOk = 0, kObjectNoBase = 1 };

/// Marks people use on site, bim frame.
struct Marks {
  Eigen::Vector3d centre;        ///< centre cross: area centroid of the outline [m]
  Eigen::Vector3d text_dir;      ///< in-plane reading direction (unit)
  Eigen::Vector3d text_up;       ///< in-plane "up" of the text, normal x text_dir (unit)
  Eigen::Vector3d label_anchor;  ///< above the outline along text_up [m]
  Eigen::Vector3d id_anchor;     ///< below the outline [m]
};

struct Base {
  size_t element = 0;         ///< scene index of the base element
  Face face;                  ///< the contact face, oriented away from the element (scene-local)
  double distance = 0.0;      ///< FCL mesh distance object-base (0 when they intersect) [m]
  double overlap_area = 0.0;  ///< area of the outline inside the face [m^2]
  Region2 outline;            ///< eq. 2 projection, union of the projected triangles, face 2-D frame
  bool opening = false;       ///< the face around the opening the object fills (bases.cpp)
  Marks marks;
  // bim-frame copies for the C API (xyz interleaved)
  std::vector<double> outline_bim, face_bim;
  std::vector<uint32_t> outline_rings, face_rings;
  Eigen::Vector3d normal_bim;  ///< unit
  double offset_bim = 0.0;     ///< normal . p = offset, p in bim [m]
};

struct ObjectBases {
  size_t element = 0;  ///< scene index of the projection object
  int status = kObjectNoBase;
  std::vector<size_t> contacts;  ///< candidates within tolerance (some may carry no base face)
  std::vector<Base> bases;
};

/// Eq. 2 for every vertex of `object` onto `face`, merged into one region (face 2-D frame).
Region2 project_onto_face(const Element& object, const Face& face);

/// Runs the search for every projection element of `scene`, in scene order.
Error find_bases(const Scene& scene, const ContactSettings& settings, std::vector<ObjectBases>* out);

}  // namespace bimproj::planning

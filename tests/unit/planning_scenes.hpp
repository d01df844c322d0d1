// SPDX-License-Identifier: Apache-2.0
// Analytic test scenes for the planning tests (unit and C API): boxes as closed,
// outward-wound triangle meshes, and the paper's lab room.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace planning_test {

struct MeshData {
  std::string guid, label;
  uint32_t role = 0;
  std::vector<double> v;    // xyz interleaved, bim [m]
  std::vector<uint32_t> t;  // 3 per triangle
};

/// Axis-aligned box [lo, hi], 12 outward-wound triangles, shifted by `shift`.
inline MeshData box(const std::string& guid, const std::string& label, uint32_t role, std::array<double, 3> lo,
                    std::array<double, 3> hi, std::array<double, 3> shift = {0, 0, 0}) {
  MeshData m{guid, label, role, {}, {}};
  for (int i = 0; i < 8; ++i) {
    m.v.push_back(((i & 1) ? hi[0] : lo[0]) + shift[0]);
    m.v.push_back(((i & 2) ? hi[1] : lo[1]) + shift[1]);
    m.v.push_back(((i & 4) ? hi[2] : lo[2]) + shift[2]);
  }
  // Faces as quads (a, b, c, d) counter-clockwise seen from outside.
  const uint32_t q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) m.t.insert(m.t.end(), {f[0], f[1], f[2], f[0], f[2], f[3]});
  return m;
}

constexpr uint32_t kCand = 1, kObst = 2, kProj = 4;

/// The paper's lab: a 4 x 3 x 2.7 m room (interior x [0,4], y [0,3], z [0,2.7]) with 0.2 m
/// walls, floor and ceiling slabs; two socket boxes (80 x 80 x 50 mm) on the south wall
/// (y = 0) and a grille (600 x 200 x 30 mm) on the west wall (x = 0).
inline std::vector<MeshData> lab_room(std::array<double, 3> s = {0, 0, 0}) {
  const uint32_t wall = kCand | kObst;
  return {
      box("wall-S", "IfcWall", wall, {-0.2, -0.2, 0.0}, {4.2, 0.0, 2.7}, s),
      box("wall-N", "IfcWall", wall, {-0.2, 3.0, 0.0}, {4.2, 3.2, 2.7}, s),
      box("wall-W", "IfcWall", wall, {-0.2, 0.0, 0.0}, {0.0, 3.0, 2.7}, s),
      box("wall-E", "IfcWall", wall, {4.0, 0.0, 0.0}, {4.2, 3.0, 2.7}, s),
      box("floor", "IfcSlab", kCand, {-0.2, -0.2, -0.2}, {4.2, 3.2, 0.0}, s),
      box("ceiling", "IfcSlab", kCand, {-0.2, -0.2, 2.7}, {4.2, 3.2, 2.9}, s),
      box("socket-1", "IfcOutlet", kProj, {1.00, 0.0, 0.30}, {1.08, 0.05, 0.38}, s),
      box("socket-2", "IfcOutlet", kProj, {1.50, 0.0, 0.30}, {1.58, 0.05, 0.38}, s),
      box("grille", "IfcAirTerminal", kProj, {0.0, 1.0, 2.2}, {0.03, 1.6, 2.4}, s),
  };
}

}  // namespace planning_test

// SPDX-License-Identifier: Apache-2.0
// Writes seed site-map files for the fuzz corpus (a small valid map and an empty one).
#include <cstdio>
#include <string>

#include "sitemap/site_map.hpp"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  bimproj::SiteMap m;
  bimproj::Surface s;
  s.guid = "W1";
  s.ifc_class = "IfcWall";
  s.label = BIMPROJ_LABEL_WALL;
  s.polygon.vertices = {{0, 0, 0}, {0, 5, 0}, {0, 5, 3}, {0, 0, 3}, {0, 1, 1}, {0, 1, 2}, {0, 2, 2}, {0, 2, 1}};
  s.polygon.ring_start = {0, 4};
  if (m.add_surface(s, 1e-6, nullptr)) return 1;
  bimproj::Mesh mesh;
  mesh.vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  mesh.triangles = {0, 1, 2};
  mesh.triangle_element = {0};
  mesh.element_guids = {"W1"};
  if (m.set_mesh(mesh)) return 1;
  if (m.save(std::string(argv[1]) + "/small.bpmap")) return 1;
  if (bimproj::SiteMap().save(std::string(argv[1]) + "/empty.bpmap")) return 1;
  return 0;
}

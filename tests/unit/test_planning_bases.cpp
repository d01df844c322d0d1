// SPDX-License-Identifier: Apache-2.0
// Base objects and layout geometry on analytic scenes (paper §3.1.1, eq. 2).
#include <gtest/gtest.h>

#include <cmath>

#include "planning/bases.hpp"
#include "planning/scene.hpp"
#include "planning_scenes.hpp"

namespace pl = bimproj::planning;
using planning_test::box;
using planning_test::MeshData;

namespace {

void add_all(pl::Scene* scene, const std::vector<MeshData>& meshes) {
  for (const auto& m : meshes) {
    const auto e =
        scene->add_element(m.guid, m.label, m.role, m.v.data(), m.v.size() / 3, m.t.data(), m.t.size() / 3, nullptr);
    ASSERT_FALSE(e) << e.message;
  }
}

const pl::ObjectBases& object(const pl::Scene& s, const std::vector<pl::ObjectBases>& objs, const std::string& guid) {
  for (const auto& o : objs)
    if (s.element(o.element).guid == guid) return o;
  throw std::runtime_error("no object " + guid);
}

std::vector<Eigen::Vector3d> outline_points(const pl::Base& b) {
  std::vector<Eigen::Vector3d> pts;
  for (size_t i = 0; i + 2 < b.outline_bim.size(); i += 3)
    pts.emplace_back(b.outline_bim[i], b.outline_bim[i + 1], b.outline_bim[i + 2]);
  return pts;
}

// Same corner set within tol, in both directions.
void expect_outline(const pl::Base& b, const std::vector<Eigen::Vector3d>& corners, double tol) {
  const auto pts = outline_points(b);
  ASSERT_EQ(b.outline_rings.size(), 1u);
  ASSERT_EQ(pts.size(), corners.size());
  for (const auto& c : corners) {
    double best = 1e9;
    for (const auto& p : pts) best = std::min(best, (p - c).norm());
    EXPECT_LT(best, tol) << "corner " << c.transpose() << " missing";
  }
  for (const auto& p : pts) {
    double best = 1e9;
    for (const auto& c : corners) best = std::min(best, (p - c).norm());
    EXPECT_LT(best, tol) << "extra outline point " << p.transpose();
  }
}

void check_lab(const Eigen::Vector3d& s) {
  pl::Scene scene;
  add_all(&scene, planning_test::lab_room({s.x(), s.y(), s.z()}));
  std::vector<pl::ObjectBases> objs;
  ASSERT_FALSE(pl::find_bases(scene, pl::ContactSettings{}, &objs));
  ASSERT_EQ(objs.size(), 3u);
  for (const char* g : {"socket-1", "socket-2"}) {
    const auto& o = object(scene, objs, g);
    EXPECT_EQ(o.status, pl::kObjectOk);
    ASSERT_EQ(o.bases.size(), 1u) << g;
    const auto& b = o.bases[0];
    EXPECT_EQ(scene.element(b.element).guid, "wall-S");
    EXPECT_NEAR((b.normal_bim - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-9);
    EXPECT_NEAR(b.offset_bim, s.y(), 1e-6);
    const double x0 = std::string(g) == "socket-1" ? 1.0 : 1.5;
    expect_outline(b,
                   {s + Eigen::Vector3d(x0, 0, 0.30), s + Eigen::Vector3d(x0 + 0.08, 0, 0.30),
                    s + Eigen::Vector3d(x0 + 0.08, 0, 0.38), s + Eigen::Vector3d(x0, 0, 0.38)},
                   1e-3);
    EXPECT_NEAR(b.overlap_area, 0.08 * 0.08, 1e-8);
    EXPECT_NEAR((b.marks.centre - (s + Eigen::Vector3d(x0 + 0.04, 0, 0.34))).norm(), 0.0, 1e-6);
    // Facing the wall from the room (looking -y), the reader's right and so the text run towards -x; up is +z.
    EXPECT_NEAR((b.marks.text_dir + Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-9);
    EXPECT_NEAR((b.marks.text_up - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-9);
    EXPECT_NEAR(b.marks.label_anchor.z() - s.z(), 0.38 + 0.03, 1e-6);
    EXPECT_NEAR(b.marks.id_anchor.z() - s.z(), 0.30 - 0.03, 1e-6);
  }
  const auto& g = object(scene, objs, "grille");
  ASSERT_EQ(g.bases.size(), 1u);
  EXPECT_EQ(scene.element(g.bases[0].element).guid, "wall-W");
  EXPECT_NEAR((g.bases[0].normal_bim - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-9);
  expect_outline(g.bases[0],
                 {s + Eigen::Vector3d(0, 1.0, 2.2), s + Eigen::Vector3d(0, 1.6, 2.2), s + Eigen::Vector3d(0, 1.6, 2.4),
                  s + Eigen::Vector3d(0, 1.0, 2.4)},
                 1e-3);
  // The contact face is the wall's room side: 3 x 2.7 m.
  EXPECT_NEAR(g.bases[0].face.area, 3.0 * 2.7, 1e-6);
}

}  // namespace

TEST(PlanningBases, LabRoomSocketsAndGrille) { check_lab(Eigen::Vector3d::Zero()); }

TEST(PlanningBases, LabRoomFarFromTheOrigin) { check_lab(Eigen::Vector3d(5e5, -3e5, 100)); }

TEST(PlanningBases, ObjectOnFloorAgainstWallHasTwoBases) {
  pl::Scene scene;
  auto meshes = planning_test::lab_room();
  meshes.resize(6);  // room only
  meshes.push_back(box("cabinet", "IfcFurniture", planning_test::kProj, {2.0, 0.0, 0.0}, {2.6, 0.4, 0.9}));
  add_all(&scene, meshes);
  std::vector<pl::ObjectBases> objs;
  ASSERT_FALSE(pl::find_bases(scene, pl::ContactSettings{}, &objs));
  ASSERT_EQ(objs.size(), 1u);
  ASSERT_EQ(objs[0].bases.size(), 2u);
  bool floor = false, wall = false;
  for (const auto& b : objs[0].bases) {
    const std::string g = scene.element(b.element).guid;
    if (g == "floor") {
      floor = true;
      EXPECT_NEAR((b.normal_bim - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-9);
      EXPECT_NEAR(b.overlap_area, 0.6 * 0.4, 1e-8);
      // On the floor the text runs along the nearest slab edge (the south wall): +x.
      EXPECT_NEAR(std::abs(b.marks.text_dir.x()), 1.0, 1e-9);
    }
    if (g == "wall-S") {
      wall = true;
      EXPECT_NEAR(b.overlap_area, 0.6 * 0.9, 1e-8);
    }
  }
  EXPECT_TRUE(floor && wall);
}

TEST(PlanningBases, FloatingObjectHasNoBase) {
  pl::Scene scene;
  auto meshes = planning_test::lab_room();
  meshes.resize(6);
  meshes.push_back(box("lamp", "IfcLamp", planning_test::kProj, {2.0, 1.5, 1.5}, {2.2, 1.7, 1.6}));
  add_all(&scene, meshes);
  std::vector<pl::ObjectBases> objs;
  ASSERT_FALSE(pl::find_bases(scene, pl::ContactSettings{}, &objs));
  ASSERT_EQ(objs.size(), 1u);
  EXPECT_EQ(objs[0].status, pl::kObjectNoBase);
  EXPECT_TRUE(objs[0].bases.empty());
}

TEST(PlanningBases, ToleranceDecidesANearMiss) {
  pl::Scene scene;
  auto meshes = planning_test::lab_room();
  meshes.resize(6);
  // 2 mm in front of the south wall.
  meshes.push_back(box("socket", "IfcOutlet", planning_test::kProj, {1.0, 0.002, 0.3}, {1.08, 0.052, 0.38}));
  add_all(&scene, meshes);
  std::vector<pl::ObjectBases> objs;
  pl::ContactSettings s;
  ASSERT_FALSE(pl::find_bases(scene, s, &objs));
  ASSERT_EQ(objs[0].bases.size(), 1u);
  EXPECT_NEAR(objs[0].bases[0].distance, 0.002, 1e-6);
  s.contact_tolerance = 0.001;
  ASSERT_FALSE(pl::find_bases(scene, s, &objs));
  EXPECT_EQ(objs[0].status, pl::kObjectNoBase);
}

TEST(PlanningBases, RecessedBoxIntersectingTheWall) {
  pl::Scene scene;
  auto meshes = planning_test::lab_room();
  meshes.resize(6);
  // Flush-mounted: 40 mm into the wall, 10 mm proud.
  meshes.push_back(box("socket", "IfcOutlet", planning_test::kProj, {1.0, -0.04, 0.3}, {1.08, 0.01, 0.38}));
  add_all(&scene, meshes);
  std::vector<pl::ObjectBases> objs;
  ASSERT_FALSE(pl::find_bases(scene, pl::ContactSettings{}, &objs));
  ASSERT_EQ(objs[0].bases.size(), 1u);
  EXPECT_EQ(scene.element(objs[0].bases[0].element).guid, "wall-S");
  EXPECT_EQ(objs[0].bases[0].distance, 0.0);
  EXPECT_NEAR(objs[0].bases[0].normal_bim.y(), 1.0, 1e-9);
}

TEST(PlanningBases, InwardWoundSolidStillFacesOut) {
  pl::Scene scene;
  MeshData wall = box("wall", "IfcWall", planning_test::kCand, {0, -0.2, 0}, {4, 0, 2.7});
  for (size_t i = 0; i < wall.t.size(); i += 3) std::swap(wall.t[i + 1], wall.t[i + 2]);
  add_all(&scene, {wall, box("socket", "IfcOutlet", planning_test::kProj, {1.0, 0.0, 0.3}, {1.08, 0.05, 0.38})});
  std::vector<pl::ObjectBases> objs;
  ASSERT_FALSE(pl::find_bases(scene, pl::ContactSettings{}, &objs));
  ASSERT_EQ(objs[0].bases.size(), 1u);
  EXPECT_NEAR(objs[0].bases[0].normal_bim.y(), 1.0, 1e-9);
}

TEST(PlanningBases, OpenSheetFacesTheObject) {
  pl::Scene scene;
  // A single quad (no volume), wound so that its normal points away from the object.
  MeshData sheet{
      "sheet", "IfcCovering", planning_test::kCand, {0, 0, 0, 0, 0, 2, 4, 0, 2, 4, 0, 0}, {0, 1, 2, 0, 2, 3}};
  add_all(&scene, {sheet, box("socket", "IfcOutlet", planning_test::kProj, {1.0, 0.0, 0.3}, {1.08, 0.05, 0.38})});
  std::vector<pl::ObjectBases> objs;
  ASSERT_FALSE(pl::find_bases(scene, pl::ContactSettings{}, &objs));
  ASSERT_EQ(objs[0].bases.size(), 1u);
  EXPECT_NEAR(objs[0].bases[0].normal_bim.y(), 1.0, 1e-9);
  EXPECT_NEAR(objs[0].bases[0].overlap_area, 0.0064, 1e-8);
}

TEST(PlanningBases, LShapedObjectOutlineIsTheUnion) {
  pl::Scene scene;
  auto meshes = planning_test::lab_room();
  meshes.resize(6);
  // Two overlapping boxes as one mesh: the outline is the L, not two rectangles.
  MeshData a = box("x", "", 0, {1.0, 0.0, 0.3}, {1.3, 0.05, 0.4});
  MeshData b = box("x", "", 0, {1.0, 0.0, 0.3}, {1.1, 0.03, 0.7});
  MeshData l{"l-shape", "IfcBuildingElementProxy", planning_test::kProj, a.v, a.t};
  for (double x : b.v) l.v.push_back(x);
  for (uint32_t i : b.t) l.t.push_back(i + 8);
  meshes.push_back(l);
  add_all(&scene, meshes);
  std::vector<pl::ObjectBases> objs;
  ASSERT_FALSE(pl::find_bases(scene, pl::ContactSettings{}, &objs));
  ASSERT_EQ(objs[0].bases.size(), 1u);
  const auto& base = objs[0].bases[0];
  expect_outline(base, {{1.0, 0, 0.3}, {1.3, 0, 0.3}, {1.3, 0, 0.4}, {1.1, 0, 0.4}, {1.1, 0, 0.7}, {1.0, 0, 0.7}},
                 1e-3);
  EXPECT_NEAR(base.outline.area(), 0.3 * 0.1 + 0.1 * 0.3, 1e-8);
}

TEST(PlanningScene, RejectsBadInputAndChangesNothing) {
  pl::Scene scene;
  const auto ok = box("a", "IfcWall", planning_test::kCand, {0, 0, 0}, {1, 1, 1});
  ASSERT_FALSE(scene.add_element(ok.guid, ok.label, ok.role, ok.v.data(), 8, ok.t.data(), 12, nullptr));
  auto v = ok.v;
  v[4] = NAN;
  EXPECT_EQ(scene.add_element("b", "", 1, v.data(), 8, ok.t.data(), 12, nullptr).status, BIMPROJ_E_NOT_FINITE);
  auto t = ok.t;
  t[5] = 8;
  EXPECT_EQ(scene.add_element("b", "", 1, ok.v.data(), 8, t.data(), 12, nullptr).status, BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(scene.add_element("b", "", 1, ok.v.data(), 0, ok.t.data(), 0, nullptr).status, BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(scene.add_element("a", "", 1, ok.v.data(), 8, ok.t.data(), 12, nullptr).status, BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(scene.add_element("b", "", 5, ok.v.data(), 8, ok.t.data(), 12, nullptr).status, BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(scene.add_element("b", "", 0, ok.v.data(), 8, ok.t.data(), 12, nullptr).status, BIMPROJ_E_INVALID_ARGUMENT);
  const std::vector<double> line{0, 0, 0, 1, 0, 0, 2, 0, 0};
  const std::vector<uint32_t> tri{0, 1, 2};
  EXPECT_EQ(scene.add_element("b", "", 1, line.data(), 3, tri.data(), 1, nullptr).status, BIMPROJ_E_GEOMETRY);
  EXPECT_EQ(scene.size(), 1u);
  EXPECT_EQ(scene.revision(), 1u);
}

TEST(PlanningBases, FrameObjectOutlineKeepsItsHole) {
  pl::Scene scene;
  auto meshes = planning_test::lab_room();
  meshes.resize(6);
  // A 0.4 x 0.4 m frame of 0.1 m bars on the south wall: outline = outer square minus hole.
  MeshData frame{"frame", "IfcBuildingElementProxy", planning_test::kProj, {}, {}};
  const std::array<std::array<double, 4>, 4> bars = {
      {{1.0, 1.4, 1.0, 1.1}, {1.0, 1.4, 1.3, 1.4}, {1.0, 1.1, 1.0, 1.4}, {1.3, 1.4, 1.0, 1.4}}};
  for (const auto& b : bars) {
    const MeshData m = box("bar", "", 0, {b[0], 0.0, b[2]}, {b[1], 0.02, b[3]});
    const uint32_t off = uint32_t(frame.v.size() / 3);
    frame.v.insert(frame.v.end(), m.v.begin(), m.v.end());
    for (uint32_t i : m.t) frame.t.push_back(i + off);
  }
  meshes.push_back(frame);
  add_all(&scene, meshes);
  std::vector<pl::ObjectBases> objs;
  ASSERT_FALSE(pl::find_bases(scene, pl::ContactSettings{}, &objs));
  ASSERT_EQ(objs[0].bases.size(), 1u);
  const auto& base = objs[0].bases[0];
  ASSERT_EQ(base.outline.ring_count(), 2u);
  EXPECT_FALSE(base.outline.is_hole[0]);
  EXPECT_TRUE(base.outline.is_hole[1]);
  EXPECT_EQ(base.outline_rings, (std::vector<uint32_t>{0, 4}));
  EXPECT_NEAR(base.outline.area(), 0.16 - 0.04, 1e-9);
  EXPECT_NEAR((base.marks.centre - Eigen::Vector3d(1.2, 0, 1.2)).norm(), 0.0, 1e-6);
}

// SPDX-License-Identifier: Apache-2.0
// The planning C API as an outside user links it (shared library only).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

#include "../unit/planning_scenes.hpp"
#include "bimproj/bimproj.h"

using planning_test::MeshData;

namespace {

struct SceneFixture : ::testing::Test {
  bimproj_scene* sc = nullptr;
  bimproj_plan_settings* st = nullptr;
  void SetUp() override {
    ASSERT_EQ(bimproj_scene_new(&sc), BIMPROJ_OK);
    ASSERT_EQ(bimproj_plan_settings_new(&st), BIMPROJ_OK);
    ASSERT_EQ(bimproj_plan_settings_set_fov(st, 1.6, 1.2), BIMPROJ_OK);
  }
  void TearDown() override {
    bimproj_scene_free(sc);
    bimproj_plan_settings_free(st);
  }
  void add(const std::vector<MeshData>& meshes) {
    for (const auto& m : meshes)
      ASSERT_EQ(bimproj_scene_add_element(sc, m.guid.c_str(), m.label.c_str(), m.role, m.v.data(), m.v.size() / 3,
                                          m.t.data(), m.t.size() / 3, nullptr),
                BIMPROJ_OK)
          << bimproj_scene_last_error(sc);
  }
};

}  // namespace

TEST_F(SceneFixture, LabRoomEndToEnd) {
  const double sx = 5e5, sy = -3e5, sz = 100;
  add(planning_test::lab_room({sx, sy, sz}));
  size_t n = 0;
  ASSERT_EQ(bimproj_scene_element_count(sc, &n), BIMPROJ_OK);
  EXPECT_EQ(n, 9u);
  ASSERT_EQ(bimproj_scene_find_bases(sc, st), BIMPROJ_OK) << bimproj_scene_last_error(sc);
  ASSERT_EQ(bimproj_scene_object_count(sc, &n), BIMPROJ_OK);
  ASSERT_EQ(n, 3u);
  size_t k = 0;
  ASSERT_EQ(bimproj_scene_find_object(sc, "socket-2", &k), BIMPROJ_OK);
  size_t element = 0, nb = 0, nc = 0;
  int status = -1;
  ASSERT_EQ(bimproj_scene_object_get(sc, k, &element, &status, &nb, &nc), BIMPROJ_OK);
  EXPECT_EQ(status, BIMPROJ_OBJECT_OK);
  ASSERT_EQ(nb, 1u);
  const char* guid = nullptr;
  size_t base_el = 0;
  double normal[3], offset, dist, area;
  ASSERT_EQ(bimproj_scene_base_get(sc, k, 0, &base_el, normal, &offset, &dist, &area), BIMPROJ_OK);
  ASSERT_EQ(bimproj_scene_element_get(sc, base_el, &guid, nullptr, nullptr), BIMPROJ_OK);
  EXPECT_STREQ(guid, "wall-S");
  EXPECT_NEAR(normal[1], 1.0, 1e-12);
  EXPECT_NEAR(offset, sy, 1e-6);
  const double* v = nullptr;
  const uint32_t* rings = nullptr;
  size_t nv = 0, nr = 0;
  ASSERT_EQ(bimproj_scene_base_outline(sc, k, 0, &v, &nv, &rings, &nr), BIMPROJ_OK);
  ASSERT_EQ(nv, 4u);
  ASSERT_EQ(nr, 1u);
  for (size_t i = 0; i < nv; ++i) {
    const double x = v[3 * i] - sx, y = v[3 * i + 1] - sy, z = v[3 * i + 2] - sz;
    EXPECT_LT(std::min(std::abs(x - 1.5), std::abs(x - 1.58)), 1e-3);
    EXPECT_NEAR(y, 0.0, 1e-6);
    EXPECT_LT(std::min(std::abs(z - 0.30), std::abs(z - 0.38)), 1e-3);
  }
  double centre[3], dir[3], up[3], la[3], ia[3];
  ASSERT_EQ(bimproj_scene_base_marks(sc, k, 0, centre, dir, up, la, ia), BIMPROJ_OK);
  EXPECT_NEAR(centre[0] - sx, 1.54, 1e-6);
  EXPECT_NEAR(up[2], 1.0, 1e-12);
  ASSERT_EQ(bimproj_scene_base_face(sc, k, 0, &v, &nv, &rings, &nr), BIMPROJ_OK);
  EXPECT_EQ(nv, 4u);

  ASSERT_EQ(bimproj_scene_plan_goals(sc, st), BIMPROJ_OK) << bimproj_scene_last_error(sc);
  int outcome = -1;
  const char* msg = nullptr;
  double floor_z = 0;
  ASSERT_EQ(bimproj_scene_goals_outcome(sc, &outcome, &msg, &floor_z), BIMPROJ_OK);
  EXPECT_EQ(outcome, BIMPROJ_GOALS_COMPLETE) << msg;
  EXPECT_NEAR(floor_z, sz, 1e-9);
  ASSERT_EQ(bimproj_scene_goal_count(sc, &n), BIMPROJ_OK);
  ASSERT_EQ(n, 1u);
  double gx, gy, gyaw, score;
  const uint32_t* objs = nullptr;
  size_t nobj = 0;
  ASSERT_EQ(bimproj_scene_goal_get(sc, 0, &gx, &gy, &gyaw, &score, &objs, &nobj), BIMPROJ_OK);
  EXPECT_EQ(nobj, 3u);
  EXPECT_GT(gx - sx, 0.0);
  EXPECT_LT(gx - sx, 4.0);
  EXPECT_GT(gy - sy, 0.0);
  EXPECT_LT(gy - sy, 3.0);
  // Default settings plan a level body; the pitch getter checks its index like goal_get.
  double pitch = -1;
  ASSERT_EQ(bimproj_scene_goal_pitch(sc, 0, &pitch), BIMPROJ_OK);
  EXPECT_EQ(pitch, 0.0);
  EXPECT_EQ(bimproj_scene_goal_pitch(sc, 1, &pitch), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_scene_goal_pitch(sc, 0, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  const double* xyy = nullptr;
  const int32_t *sstat = nullptr, *sgoal = nullptr, *sobj = nullptr;
  size_t ns = 0, no = 0;
  ASSERT_EQ(bimproj_scene_samples(sc, &xyy, &sstat, &sgoal, &sobj, &ns, &no), BIMPROJ_OK);
  EXPECT_GT(ns, 10u);
  EXPECT_EQ(no, 3u);
  size_t goals_marked = 0;
  for (size_t i = 0; i < ns; ++i) goals_marked += sgoal[i] == 0;
  EXPECT_EQ(goals_marked, 1u);
  int reason = -1, goal = -2;
  ASSERT_EQ(bimproj_scene_goal_object(sc, 2, &reason, &goal), BIMPROJ_OK);
  EXPECT_EQ(reason, BIMPROJ_REASON_OK);
  EXPECT_EQ(goal, 0);
  int at_edge = -1;
  ASSERT_EQ(bimproj_scene_goal_object_at_edge(sc, 2, &at_edge), BIMPROJ_OK);
  EXPECT_EQ(at_edge, 0);  // a socket seen from metres away keeps the stopping margin easily
  EXPECT_EQ(bimproj_scene_goal_object_at_edge(sc, 3, &at_edge), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_scene_goal_object_at_edge(sc, 2, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_scene_goal_object_at_edge(nullptr, 2, &at_edge), BIMPROJ_E_INVALID_ARGUMENT);
  const double* rxy = nullptr;
  ASSERT_EQ(bimproj_scene_region(sc, &rxy, &nv, &rings, &nr), BIMPROJ_OK);
  EXPECT_GE(nv, 4u);
  EXPECT_STREQ(bimproj_reason_str(BIMPROJ_REASON_OCCLUDED), "occluded");
  EXPECT_EQ(bimproj_reason_str(99), nullptr);
}

TEST_F(SceneFixture, FootprintThatFitsNowhere) {
  add(planning_test::lab_room());
  const double big[] = {3, 2, -3, 2, -3, -2, 3, -2};
  ASSERT_EQ(bimproj_plan_settings_set_footprint(st, big, 4), BIMPROJ_OK);
  ASSERT_EQ(bimproj_scene_plan_goals(sc, st), BIMPROJ_OK);  // runs find_bases itself
  int outcome = -1;
  const char* msg = nullptr;
  ASSERT_EQ(bimproj_scene_goals_outcome(sc, &outcome, &msg, nullptr), BIMPROJ_OK);
  EXPECT_EQ(outcome, BIMPROJ_GOALS_NO_FREE_SAMPLE);
  EXPECT_NE(std::strstr(msg, "collides"), nullptr) << msg;
  size_t n = 1;
  ASSERT_EQ(bimproj_scene_goal_count(sc, &n), BIMPROJ_OK);
  EXPECT_EQ(n, 0u);
}

TEST_F(SceneFixture, FloatingObjectReportedWithoutBase) {
  auto m = planning_test::lab_room();
  m.resize(6);
  m.push_back(planning_test::box("lamp", "IfcLamp", BIMPROJ_ROLE_PROJECTION, {2, 1.5, 1.5}, {2.2, 1.7, 1.6}));
  add(m);
  ASSERT_EQ(bimproj_scene_find_bases(sc, nullptr), BIMPROJ_OK);
  int status = -1;
  size_t nb = 9;
  ASSERT_EQ(bimproj_scene_object_get(sc, 0, nullptr, &status, &nb, nullptr), BIMPROJ_OK);
  EXPECT_EQ(status, BIMPROJ_OBJECT_NO_BASE);
  EXPECT_EQ(nb, 0u);
  EXPECT_EQ(bimproj_scene_base_get(sc, 0, 0, nullptr, nullptr, nullptr, nullptr, nullptr), BIMPROJ_E_OUT_OF_RANGE);
  ASSERT_EQ(bimproj_scene_plan_goals(sc, nullptr), BIMPROJ_OK);
  int outcome = -1, reason = -1;
  ASSERT_EQ(bimproj_scene_goals_outcome(sc, &outcome, nullptr, nullptr), BIMPROJ_OK);
  EXPECT_EQ(outcome, BIMPROJ_GOALS_NO_TARGETS);
  ASSERT_EQ(bimproj_scene_goal_object(sc, 0, &reason, nullptr), BIMPROJ_OK);
  EXPECT_EQ(reason, BIMPROJ_REASON_NO_BASE);
}

TEST_F(SceneFixture, BadInputGetsExactStatusAndChangesNothing) {
  const MeshData b = planning_test::box("a", "IfcWall", 3, {0, 0, 0}, {1, 1, 1});
  EXPECT_EQ(bimproj_scene_add_element(nullptr, "a", "", 3, b.v.data(), 8, b.t.data(), 12, nullptr),
            BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_scene_add_element(sc, nullptr, "", 3, b.v.data(), 8, b.t.data(), 12, nullptr),
            BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_scene_add_element(sc, "a", nullptr, 3, b.v.data(), 8, b.t.data(), 12, nullptr),
            BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_scene_add_element(sc, "a", "", 3, nullptr, 8, b.t.data(), 12, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_scene_add_element(sc, "a", "", 3, b.v.data(), 8, nullptr, 12, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_scene_add_element(sc, "a", "", 3, b.v.data(), 0, b.t.data(), 0, nullptr),
            BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_NE(std::string(bimproj_scene_last_error(sc)).find("empty mesh"), std::string::npos);
  auto v = b.v;
  v[7] = NAN;
  EXPECT_EQ(bimproj_scene_add_element(sc, "a", "", 3, v.data(), 8, b.t.data(), 12, nullptr), BIMPROJ_E_NOT_FINITE);
  v[7] = INFINITY;
  EXPECT_EQ(bimproj_scene_add_element(sc, "a", "", 3, v.data(), 8, b.t.data(), 12, nullptr), BIMPROJ_E_NOT_FINITE);
  v[7] = 1e300;  // finite but absurd: it crashed the base search (issue 13, a damaged IFC)
  EXPECT_EQ(bimproj_scene_add_element(sc, "a", "", 3, v.data(), 8, b.t.data(), 12, nullptr), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_NE(std::string(bimproj_scene_last_error(sc)).find("beyond 1e9 m"), std::string::npos);
  auto t = b.t;
  t[0] = 8;
  EXPECT_EQ(bimproj_scene_add_element(sc, "a", "", 3, b.v.data(), 8, t.data(), 12, nullptr), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_scene_add_element(sc, "a", "", 6, b.v.data(), 8, b.t.data(), 12, nullptr),
            BIMPROJ_E_INVALID_ARGUMENT);
  size_t n = 99;
  ASSERT_EQ(bimproj_scene_element_count(sc, &n), BIMPROJ_OK);
  EXPECT_EQ(n, 0u);
  double o[3];
  EXPECT_EQ(bimproj_scene_origin(sc, o), BIMPROJ_E_STATE);
  EXPECT_EQ(bimproj_scene_find_bases(sc, st), BIMPROJ_E_STATE);
  EXPECT_EQ(bimproj_scene_object_count(sc, &n), BIMPROJ_E_STATE);
  EXPECT_EQ(bimproj_scene_goal_count(sc, &n), BIMPROJ_E_STATE);

  ASSERT_EQ(bimproj_scene_add_element(sc, "a", "IfcWall", 3, b.v.data(), 8, b.t.data(), 12, nullptr), BIMPROJ_OK);
  EXPECT_EQ(bimproj_scene_add_element(sc, "a", "", 3, b.v.data(), 8, b.t.data(), 12, nullptr),
            BIMPROJ_E_INVALID_ARGUMENT);
  size_t idx = 0;
  EXPECT_EQ(bimproj_scene_find_element(sc, "nope", &idx), BIMPROJ_E_NOT_FOUND);
  EXPECT_NE(std::string(bimproj_scene_last_error(sc)).find("nope"), std::string::npos);
  EXPECT_EQ(bimproj_scene_find_element(sc, "a", &idx), BIMPROJ_OK);
  EXPECT_EQ(bimproj_scene_element_get(sc, 5, nullptr, nullptr, nullptr), BIMPROJ_E_OUT_OF_RANGE);
  ASSERT_EQ(bimproj_scene_origin(sc, o), BIMPROJ_OK);
  EXPECT_DOUBLE_EQ(o[0], 0.5);
  ASSERT_EQ(bimproj_scene_find_bases(sc, st), BIMPROJ_OK);
  EXPECT_EQ(bimproj_scene_find_object(sc, "a", &idx), BIMPROJ_E_NOT_FOUND);  // not a projection object
  EXPECT_EQ(bimproj_scene_object_get(sc, 0, nullptr, nullptr, nullptr, nullptr), BIMPROJ_E_OUT_OF_RANGE);

  // NULL handles and outputs.
  EXPECT_EQ(bimproj_scene_new(nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_scene_find_bases(nullptr, st), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_scene_plan_goals(nullptr, st), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_scene_element_count(sc, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_STREQ(bimproj_scene_last_error(nullptr), "invalid handle (NULL)");
  bimproj_scene_free(nullptr);
  bimproj_plan_settings_free(nullptr);
}

TEST_F(SceneFixture, SettingsByName) {
  double v = 0;
  ASSERT_EQ(bimproj_plan_settings_get(st, "contact_tolerance", &v), BIMPROJ_OK);
  EXPECT_EQ(v, 0.003);
  EXPECT_EQ(bimproj_plan_settings_set(st, "contact_tolerance", 0.005), BIMPROJ_OK);
  ASSERT_EQ(bimproj_plan_settings_get(st, "contact_tolerance", &v), BIMPROJ_OK);
  EXPECT_EQ(v, 0.005);
  EXPECT_EQ(bimproj_plan_settings_set(st, "no_such", 1), BIMPROJ_E_NOT_FOUND);
  EXPECT_EQ(bimproj_plan_settings_get(st, "no_such", &v), BIMPROJ_E_NOT_FOUND);
  EXPECT_EQ(bimproj_plan_settings_set(st, "contact_tolerance", NAN), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_plan_settings_set(st, "contact_tolerance", -1), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_plan_settings_set(st, nullptr, 1), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_plan_settings_set(nullptr, "contact_tolerance", 1), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_NE(std::string(bimproj_plan_settings_last_error(st)).size(), 0u);
  const size_t count = bimproj_plan_settings_count();
  EXPECT_GT(count, 10u);
  for (size_t i = 0; i < count; ++i) {
    ASSERT_NE(bimproj_plan_settings_name(i), nullptr);
    EXPECT_EQ(bimproj_plan_settings_get(st, bimproj_plan_settings_name(i), &v), BIMPROJ_OK);
  }
  EXPECT_EQ(bimproj_plan_settings_name(count), nullptr);

  const double tri[] = {0, 0, 1, 0};
  EXPECT_EQ(bimproj_plan_settings_set_footprint(st, tri, 2), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_plan_settings_set_footprint(st, nullptr, 4), BIMPROJ_E_INVALID_ARGUMENT);
  const double nan_fp[] = {0, 0, 1, 0, NAN, 1};
  EXPECT_EQ(bimproj_plan_settings_set_footprint(st, nan_fp, 3), BIMPROJ_E_NOT_FINITE);
  const double* fp = nullptr;
  size_t nfp = 0;
  ASSERT_EQ(bimproj_plan_settings_get_footprint(st, &fp, &nfp), BIMPROJ_OK);
  EXPECT_EQ(nfp, 4u);
  EXPECT_EQ(fp[0], 0.35);

  double T[16];
  ASSERT_EQ(bimproj_plan_settings_get_T_base_projector(st, T), BIMPROJ_OK);
  EXPECT_NEAR(T[11], 0.55, 1e-12);
  T[0] = 2.0;  // not rigid
  EXPECT_EQ(bimproj_plan_settings_set_T_base_projector(st, T), BIMPROJ_E_GEOMETRY);
  T[0] = NAN;
  EXPECT_EQ(bimproj_plan_settings_set_T_base_projector(st, T), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_plan_settings_set_fov(st, 0.0, 1.0), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_plan_settings_set_fov(st, NAN, 1.0), BIMPROJ_E_NOT_FINITE);
  ASSERT_EQ(bimproj_plan_settings_set_intrinsics(st, 1000, 1000, 960, 540, 1920, 1080), BIMPROJ_OK);
  double b[4];
  ASSERT_EQ(bimproj_plan_settings_get_fov_bounds(st, b), BIMPROJ_OK);
  EXPECT_NEAR(b[1], 0.96, 1e-12);
  EXPECT_EQ(bimproj_plan_settings_set_intrinsics(st, -1, 1000, 960, 540, 1920, 1080), BIMPROJ_E_OUT_OF_RANGE);
}

// SPDX-License-Identifier: Apache-2.0
// The C API as an outside user sees it: every function, its documented error codes and
// messages for bad input, never a crash.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "bimproj/bimproj.h"

namespace {

std::string tmp_path(const std::string& name) {
  std::filesystem::create_directories(BIMPROJ_TEST_TMPDIR);
  return std::string(BIMPROJ_TEST_TMPDIR) + "/" + name;
}

struct MapPtr {
  bimproj_site_map* m = nullptr;
  MapPtr() { EXPECT_EQ(bimproj_site_map_new(&m), BIMPROJ_OK); }
  ~MapPtr() { bimproj_site_map_free(m); }
};

const double kWall[] = {0, 0, 0, 0, 5, 0, 0, 5, 3, 0, 0, 3};  // x = 0 plane, normal -x (CCW seen from -x)

void expect_rigid_near(const double* A, const double* B, double tol) {
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(A[i], B[i], tol) << "element " << i;
}

}  // namespace

TEST(CApiCore, VersionAndStatusStrings) {
  EXPECT_STREQ(bimproj_version(), BIMPROJ_VERSION_STRING);
  EXPECT_EQ(bimproj_version_number(),
            (uint32_t(BIMPROJ_VERSION_MAJOR) << 16) | (BIMPROJ_VERSION_MINOR << 8) | BIMPROJ_VERSION_PATCH);
  for (int s = BIMPROJ_OK; s <= BIMPROJ_E_INTERNAL; ++s) EXPECT_STRNE(bimproj_status_str(s), "unknown status") << s;
  EXPECT_STREQ(bimproj_status_str(999), "unknown status");
  EXPECT_STREQ(bimproj_status_str(-1), "unknown status");
  // Pinned values: part of the ABI.
  EXPECT_EQ(BIMPROJ_E_FORMAT, 5);
  EXPECT_EQ(BIMPROJ_E_INTERNAL, 12);
}

TEST(CApiTransform, ComposeInverseApply) {
  double A[16], B[16], AB[16], Ai[16], I[16], back[16];
  const double xyz[3] = {1e5, -2e5, 3.0}, rpy[3] = {0.1, -0.2, 2.5};
  ASSERT_EQ(bimproj_transform_from_xyz_rpy(xyz, rpy, A), BIMPROJ_OK);
  const double t[3] = {0.5, 0.0, 1.2}, q[4] = {0.9, 0.1, 0.3, -0.2};
  ASSERT_EQ(bimproj_transform_from_quaternion(t, q, B), BIMPROJ_OK);
  ASSERT_EQ(bimproj_transform_compose(A, B, AB), BIMPROJ_OK);
  ASSERT_EQ(bimproj_transform_inverse(A, Ai), BIMPROJ_OK);
  ASSERT_EQ(bimproj_transform_compose(Ai, A, I), BIMPROJ_OK);
  double Id[16];
  bimproj_transform_identity(Id);
  expect_rigid_near(I, Id, 1e-9);
  // Apply composes like matrices: (A B) p == A (B p)
  double p[6] = {1, 2, 3, -4, 5, 6}, pb[6], pab[6], pab2[6];
  ASSERT_EQ(bimproj_transform_apply(B, p, 2, pb), BIMPROJ_OK);
  ASSERT_EQ(bimproj_transform_apply(A, pb, 2, pab), BIMPROJ_OK);
  ASSERT_EQ(bimproj_transform_apply(AB, p, 2, pab2), BIMPROJ_OK);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(pab[i], pab2[i], 1e-9);
  // quaternion round trip with canonical sign
  double t2[3], q2[4];
  ASSERT_EQ(bimproj_transform_to_quaternion(B, t2, q2), BIMPROJ_OK);
  ASSERT_EQ(bimproj_transform_from_quaternion(t2, q2, back), BIMPROJ_OK);
  expect_rigid_near(back, B, 1e-12);
  EXPECT_GE(q2[0], 0.0);
  double ang, dist;
  ASSERT_EQ(bimproj_transform_distance(A, A, &ang, &dist), BIMPROJ_OK);
  EXPECT_NEAR(ang, 0.0, 1e-7);
  EXPECT_NEAR(dist, 0.0, 1e-9);
}

TEST(CApiTransform, BadInput) {
  double T[16], out[16];
  bimproj_transform_identity(T);
  EXPECT_EQ(bimproj_transform_identity(nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_transform_compose(nullptr, T, out), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_transform_compose(T, T, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_transform_inverse(T, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  const double zero_q[4] = {0, 0, 0, 0}, t[3] = {0, 0, 0}, nan_t[3] = {NAN, 0, 0};
  EXPECT_EQ(bimproj_transform_from_quaternion(t, zero_q, out), BIMPROJ_E_GEOMETRY);
  const double q[4] = {1, 0, 0, 0};
  EXPECT_EQ(bimproj_transform_from_quaternion(nan_t, q, out), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_transform_from_xyz_rpy(nan_t, t, out), BIMPROJ_E_NOT_FINITE);
  double S[16];
  std::memcpy(S, T, sizeof S);
  S[0] = 3.0;
  EXPECT_EQ(bimproj_transform_validate(S, 1e-6), BIMPROJ_E_GEOMETRY);
  EXPECT_EQ(bimproj_transform_compose(S, T, out), BIMPROJ_E_GEOMETRY);
  EXPECT_EQ(bimproj_transform_inverse(S, out), BIMPROJ_E_GEOMETRY);
  EXPECT_EQ(bimproj_transform_validate(T, -1.0), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_transform_validate(T, NAN), BIMPROJ_E_INVALID_ARGUMENT);
  double pts[3] = {0, NAN, 0}, res[3] = {7, 7, 7};
  EXPECT_EQ(bimproj_transform_apply(T, pts, 1, res), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(res[0], 7.0) << "nothing written on failure";
  EXPECT_EQ(bimproj_transform_apply(T, nullptr, 1, res), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_transform_apply(T, nullptr, 0, nullptr), BIMPROJ_OK);
  double ang, dist;
  EXPECT_EQ(bimproj_transform_distance(T, T, nullptr, &dist), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_transform_distance(S, T, &ang, &dist), BIMPROJ_E_GEOMETRY);
  EXPECT_EQ(bimproj_transform_to_quaternion(S, res, out), BIMPROJ_E_GEOMETRY);
}

TEST(CApiSiteMap, BuildQuerySaveLoad) {
  MapPtr m;
  ASSERT_EQ(bimproj_site_map_set_source(m.m, "lab.ifc"), BIMPROJ_OK);
  size_t idx = 99;
  ASSERT_EQ(bimproj_site_map_add_surface(m.m, "W1", "IfcWall", BIMPROJ_LABEL_WALL, kWall, 4, nullptr, 0, 1e-6, &idx),
            BIMPROJ_OK)
      << bimproj_site_map_last_error(m.m);
  EXPECT_EQ(idx, 0u);
  const double floor[] = {0, 0, 0, 4, 0, 0, 4, 5, 0, 0, 5, 0, 1, 1, 0, 1, 2, 0, 2, 2, 0, 2, 1, 0};
  const uint32_t rings[] = {0, 4};
  ASSERT_EQ(bimproj_site_map_add_surface(m.m, "F1", "IfcSlab", BIMPROJ_LABEL_FLOOR, floor, 8, rings, 2, 1e-6, &idx),
            BIMPROJ_OK);
  size_t count = 0;
  ASSERT_EQ(bimproj_site_map_surface_count(m.m, &count), BIMPROJ_OK);
  EXPECT_EQ(count, 2u);
  const char *guid, *cls;
  int label;
  double n[3], off, area;
  ASSERT_EQ(bimproj_site_map_surface_get(m.m, 1, &guid, &cls, &label, n, &off, &area), BIMPROJ_OK);
  EXPECT_STREQ(guid, "F1");
  EXPECT_STREQ(cls, "IfcSlab");
  EXPECT_EQ(label, BIMPROJ_LABEL_FLOOR);
  EXPECT_NEAR(n[2], 1.0, 1e-12);
  EXPECT_NEAR(area, 20.0, 1e-12);
  const double* v;
  const uint32_t* rs;
  size_t nv, nr;
  ASSERT_EQ(bimproj_site_map_surface_polygon(m.m, 1, &v, &nv, &rs, &nr), BIMPROJ_OK);
  EXPECT_EQ(nv, 8u);
  EXPECT_EQ(nr, 2u);
  EXPECT_EQ(rs[1], 4u);
  EXPECT_EQ(v[3 * 5 + 1], 2.0);
  ASSERT_EQ(bimproj_site_map_find_surface(m.m, "W1", &idx), BIMPROJ_OK);
  EXPECT_EQ(idx, 0u);
  const double p[3] = {1.5, 1.5, 0.25};  // above the floor's hole: nearest is the wall at 1.5 m or floor edge
  double d;
  ASSERT_EQ(bimproj_site_map_nearest_surface(m.m, p, 1u << BIMPROJ_LABEL_FLOOR, &idx, &d), BIMPROJ_OK);
  EXPECT_NEAR(d, std::sqrt(0.25 * 0.25 + 0.5 * 0.5), 1e-12);

  const double mv[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  const uint32_t tris[] = {0, 1, 2, 1, 3, 2};
  const uint32_t te[] = {0, 1};
  const char* guids[] = {"W1", "F1"};
  ASSERT_EQ(bimproj_site_map_set_mesh(m.m, mv, 4, tris, 2, te, guids, 2), BIMPROJ_OK);
  char id1[17], id2[17];
  ASSERT_EQ(bimproj_site_map_id(m.m, id1, sizeof id1), BIMPROJ_OK);
  EXPECT_EQ(std::strlen(id1), 16u);

  const std::string path = tmp_path("capi.bpmap");
  ASSERT_EQ(bimproj_site_map_save(m.m, path.c_str()), BIMPROJ_OK) << bimproj_site_map_last_error(m.m);
  MapPtr back;
  ASSERT_EQ(bimproj_site_map_load(back.m, path.c_str()), BIMPROJ_OK) << bimproj_site_map_last_error(back.m);
  ASSERT_EQ(bimproj_site_map_id(back.m, id2, sizeof id2), BIMPROJ_OK);
  EXPECT_STREQ(id1, id2);
  EXPECT_STREQ(bimproj_site_map_source(back.m), "lab.ifc");
  const double* bv;
  const uint32_t *bt, *bte;
  size_t bnv, bnt;
  ASSERT_EQ(bimproj_site_map_mesh(back.m, &bv, &bnv, &bt, &bnt, &bte), BIMPROJ_OK);
  EXPECT_EQ(bnv, 4u);
  EXPECT_EQ(bnt, 2u);
  ASSERT_NE(bte, nullptr);
  EXPECT_EQ(bte[1], 1u);
  size_t ne;
  ASSERT_EQ(bimproj_site_map_element_count(back.m, &ne), BIMPROJ_OK);
  EXPECT_EQ(ne, 2u);
  ASSERT_EQ(bimproj_site_map_element_guid(back.m, 1, &guid), BIMPROJ_OK);
  EXPECT_STREQ(guid, "F1");
  double lo[3], hi[3];
  ASSERT_EQ(bimproj_site_map_bounds(back.m, lo, hi), BIMPROJ_OK);
  EXPECT_EQ(hi[1], 5.0);
  EXPECT_EQ(hi[2], 3.0);
}

TEST(CApiSiteMap, BadInputGivesStatusAndMessage) {
  MapPtr m;
  size_t idx;
  EXPECT_EQ(bimproj_site_map_new(nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  bimproj_site_map_free(nullptr);  // no-op
  EXPECT_STREQ(bimproj_site_map_last_error(nullptr), "invalid handle (NULL)");
  EXPECT_EQ(bimproj_site_map_add_surface(nullptr, "W", "", 1, kWall, 4, nullptr, 0, 0.01, &idx),
            BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_add_surface(m.m, nullptr, "", 1, kWall, 4, nullptr, 0, 0.01, &idx),
            BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_NE(std::string(bimproj_site_map_last_error(m.m)).find("guid"), std::string::npos);
  EXPECT_EQ(bimproj_site_map_add_surface(m.m, "W", "", 1, kWall, 2, nullptr, 0, 0.01, &idx),
            BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_add_surface(m.m, "W", "", 42, kWall, 4, nullptr, 0, 0.01, &idx), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_site_map_add_surface(m.m, "W", "", 1, kWall, 4, nullptr, 0, -1.0, &idx),
            BIMPROJ_E_INVALID_ARGUMENT);
  double nanwall[12];
  std::memcpy(nanwall, kWall, sizeof nanwall);
  nanwall[4] = NAN;
  EXPECT_EQ(bimproj_site_map_add_surface(m.m, "W", "", 1, nanwall, 4, nullptr, 0, 0.01, &idx), BIMPROJ_E_NOT_FINITE);
  const double line[] = {0, 0, 0, 1, 0, 0, 2, 0, 0};
  EXPECT_EQ(bimproj_site_map_add_surface(m.m, "W", "", 1, line, 3, nullptr, 0, 0.01, &idx), BIMPROJ_E_GEOMETRY);
  EXPECT_NE(std::string(bimproj_site_map_last_error(m.m)).find("zero area"), std::string::npos);
  const uint32_t bad_rings[] = {0, 3};  // second ring would have 1 vertex
  EXPECT_EQ(bimproj_site_map_add_surface(m.m, "W", "", 1, kWall, 4, bad_rings, 2, 0.01, &idx),
            BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_add_surface(m.m, "W", "", 1, kWall, 4, bad_rings, 0, 0.01, &idx),
            BIMPROJ_E_INVALID_ARGUMENT);
  size_t count;
  ASSERT_EQ(bimproj_site_map_surface_count(m.m, &count), BIMPROJ_OK);
  EXPECT_EQ(count, 0u) << "failed adds change nothing";

  EXPECT_EQ(bimproj_site_map_surface_get(m.m, 0, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr),
            BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_site_map_surface_count(m.m, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_find_surface(m.m, "nope", &idx), BIMPROJ_E_NOT_FOUND);
  const double p[3] = {0, 0, 0}, pn[3] = {0, INFINITY, 0};
  double d;
  EXPECT_EQ(bimproj_site_map_nearest_surface(m.m, p, 0, &idx, &d), BIMPROJ_E_NOT_FOUND);
  EXPECT_EQ(bimproj_site_map_nearest_surface(m.m, pn, 0, &idx, &d), BIMPROJ_E_NOT_FINITE);
  EXPECT_EQ(bimproj_site_map_nearest_surface(m.m, p, 1u << 20, &idx, &d), BIMPROJ_E_OUT_OF_RANGE);
  double lo[3], hi[3];
  EXPECT_EQ(bimproj_site_map_bounds(m.m, lo, hi), BIMPROJ_E_STATE);
  char small[8];
  EXPECT_EQ(bimproj_site_map_id(m.m, small, sizeof small), BIMPROJ_E_BUFFER_TOO_SMALL);

  const double mv[] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint32_t tris_bad[] = {0, 1, 5};
  EXPECT_EQ(bimproj_site_map_set_mesh(m.m, mv, 3, tris_bad, 1, nullptr, nullptr, 0), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_site_map_set_mesh(m.m, nullptr, 3, tris_bad, 1, nullptr, nullptr, 0), BIMPROJ_E_INVALID_ARGUMENT);
  const uint32_t tris[] = {0, 1, 2}, te_bad[] = {3};
  const char* guids[] = {"A"};
  EXPECT_EQ(bimproj_site_map_set_mesh(m.m, mv, 3, tris, 1, te_bad, guids, 1), BIMPROJ_E_OUT_OF_RANGE);
  const char* null_guid[] = {nullptr};
  EXPECT_EQ(bimproj_site_map_set_mesh(m.m, mv, 3, tris, 1, nullptr, null_guid, 1), BIMPROJ_E_INVALID_ARGUMENT);
  const char* g;
  EXPECT_EQ(bimproj_site_map_element_guid(m.m, 0, &g), BIMPROJ_E_OUT_OF_RANGE);

  int lab;
  ASSERT_EQ(bimproj_label_parse("ceiling", &lab), BIMPROJ_OK);
  EXPECT_EQ(lab, BIMPROJ_LABEL_CEILING);
  EXPECT_EQ(bimproj_label_parse(nullptr, &lab), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_label_parse("roof", &lab), BIMPROJ_E_NOT_FOUND);
  EXPECT_EQ(bimproj_label_str(99), nullptr);
  EXPECT_STREQ(bimproj_label_str(BIMPROJ_LABEL_WINDOW), "window");
}

TEST(CApiSiteMap, FailedLoadChangesNothing) {
  MapPtr m;
  size_t idx;
  ASSERT_EQ(bimproj_site_map_add_surface(m.m, "KEEP", "", 1, kWall, 4, nullptr, 0, 1e-6, &idx), BIMPROJ_OK);
  const std::string good = tmp_path("good.bpmap");
  ASSERT_EQ(bimproj_site_map_save(m.m, good.c_str()), BIMPROJ_OK);
  // Truncated copy of a real file.
  std::ifstream in(good, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string trunc = tmp_path("truncated.bpmap");
  std::ofstream(trunc, std::ios::binary) << bytes.substr(0, bytes.size() - 7);

  MapPtr other;
  ASSERT_EQ(bimproj_site_map_add_surface(other.m, "OTHER", "", 1, kWall, 4, nullptr, 0, 1e-6, &idx), BIMPROJ_OK);
  EXPECT_EQ(bimproj_site_map_load(other.m, trunc.c_str()), BIMPROJ_E_FORMAT);
  EXPECT_NE(std::string(bimproj_site_map_last_error(other.m)).find("truncated"), std::string::npos)
      << bimproj_site_map_last_error(other.m);
  EXPECT_EQ(bimproj_site_map_load(other.m, tmp_path("missing.bpmap").c_str()), BIMPROJ_E_IO);
  EXPECT_EQ(bimproj_site_map_load(other.m, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_load(other.m, ""), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_save(other.m, "/nonexistent-dir/x.bpmap"), BIMPROJ_E_IO);
  size_t count;
  bimproj_site_map_surface_count(other.m, &count);
  ASSERT_EQ(count, 1u);
  const char* guid;
  bimproj_site_map_surface_get(other.m, 0, &guid, nullptr, nullptr, nullptr, nullptr, nullptr);
  EXPECT_STREQ(guid, "OTHER");
}

TEST(CApiContract, EveryFunctionRejectsNullArguments) {
  double T[16], t[3] = {0, 0, 0}, q[4] = {1, 0, 0, 0}, d;
  bimproj_transform_identity(T);
  EXPECT_EQ(bimproj_transform_from_quaternion(nullptr, q, T), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_transform_from_quaternion(t, nullptr, T), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_transform_from_quaternion(t, q, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_transform_to_quaternion(nullptr, t, q), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_transform_to_quaternion(T, nullptr, q), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_transform_from_xyz_rpy(nullptr, t, T), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_transform_from_xyz_rpy(t, t, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_transform_validate(nullptr, 1e-6), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_transform_inverse(nullptr, T), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_transform_apply(nullptr, t, 1, t), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_transform_distance(nullptr, T, &d, &d), BIMPROJ_E_INVALID_ARGUMENT);

  MapPtr m;
  const char* s;
  const double* v;
  const uint32_t* u;
  size_t n, n2;
  char buf[17];
  EXPECT_EQ(bimproj_site_map_load(nullptr, "x"), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_save(nullptr, "x"), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_save(m.m, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_set_source(nullptr, "x"), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_set_source(m.m, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_STREQ(bimproj_site_map_source(nullptr), "");
  EXPECT_EQ(bimproj_site_map_id(nullptr, buf, sizeof buf), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_id(m.m, nullptr, 17), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_surface_count(nullptr, &n), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_surface_get(nullptr, 0, &s, &s, nullptr, nullptr, nullptr, nullptr),
            BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_surface_polygon(nullptr, 0, &v, &n, &u, &n2), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_surface_polygon(m.m, 0, nullptr, &n, &u, &n2), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_surface_polygon(m.m, 0, &v, &n, &u, &n2), BIMPROJ_E_OUT_OF_RANGE);
  EXPECT_EQ(bimproj_site_map_find_surface(nullptr, "x", &n), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_find_surface(m.m, nullptr, &n), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_nearest_surface(nullptr, t, 0, &n, &d), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_nearest_surface(m.m, nullptr, 0, &n, &d), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_set_mesh(nullptr, nullptr, 0, nullptr, 0, nullptr, nullptr, 0),
            BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_set_mesh(m.m, nullptr, 0, nullptr, 0, nullptr, nullptr, 0),
            BIMPROJ_OK);  // empty mesh is valid
  EXPECT_EQ(bimproj_site_map_mesh(nullptr, &v, &n, &u, &n2, &u), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_mesh(m.m, &v, &n, &u, &n2, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  ASSERT_EQ(bimproj_site_map_mesh(m.m, &v, &n, &u, &n2, &u), BIMPROJ_OK);
  EXPECT_EQ(v, nullptr);
  EXPECT_EQ(n, 0u);
  EXPECT_EQ(bimproj_site_map_element_count(nullptr, &n), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_element_count(m.m, nullptr), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_element_guid(nullptr, 0, &s), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_bounds(nullptr, T, T), BIMPROJ_E_INVALID_ARGUMENT);
  EXPECT_EQ(bimproj_site_map_bounds(m.m, nullptr, T), BIMPROJ_E_INVALID_ARGUMENT);
}
